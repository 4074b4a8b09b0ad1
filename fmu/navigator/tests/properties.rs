//! Laws that hold for every input, as properties: the parameter table's ranges and its
//! errors, the velocity filter's limits, and the navigator's saved memory.
//! Each property runs a fixed number of cases from a fixed seed, so a run is repeatable.

use std::f64::consts::PI;

use navigator::Navigator;
use navigator::filter::{Request, SafetyFilter};
use navigator::geometry::{Point2, pose2, wrap_angle};
use navigator::params::table::{Access, Range, TABLE};
use navigator::params::{DEFAULT_BEAMS, FilterParams, Limits, Params, Robot};
use navigator::polar::Twist;
use navigator::scan::Obstacle;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// `cases` cases from a fixed seed, with no failure files written.
fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x6b6f_6275_6b69),
        failure_persistence: None,
        ..Config::default()
    }
}

/// Finite values: mostly of a robot's scale, some of any size (every normal or subnormal
/// number, and zero), both signs.
fn finite() -> impl Strategy<Value = f64> {
    use prop::num::f64::{NEGATIVE, NORMAL, POSITIVE, SUBNORMAL, ZERO};
    prop_oneof![3 => -10.0..10.0, 1 => POSITIVE | NEGATIVE | NORMAL | SUBNORMAL | ZERO]
}

proptest! {
    #![proptest_config(config(64))]

    /// Every default, for any beam count, lies in its row's range, and the defaults pass
    /// the rules between parameters.
    #[test]
    fn every_default_is_in_its_range(beams in 1usize..=4096) {
        let p = Params::with_beams(beams);
        for row in TABLE {
            if let Access::Real { range, get, .. } = row.access {
                prop_assert!(range.accepts(get(&p)), "{} = {} outside {}", row.name, get(&p), range.describe());
            }
        }
        prop_assert!(p.validate().is_ok());
    }
}

/// Values that `range` does not hold: the non-finite ones, the bounds it leaves out, and
/// values past its bounds, just past and far.
fn outside(range: Range) -> BoxedStrategy<f64> {
    let below = |a: f64| {
        (1e-9..1e6f64)
            .prop_map(move |d| a - d * a.abs().max(1.0))
            .boxed()
    };
    let above = |b: f64| {
        (1e-9..1e6f64)
            .prop_map(move |d| b + d * b.abs().max(1.0))
            .boxed()
    };
    let finite_outside = match range {
        Range::Finite => {
            return prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)]
                .boxed();
        }
        Range::Positive => prop_oneof![Just(0.0), Just(-0.0), below(0.0)].boxed(),
        Range::NonNegative => below(0.0),
        Range::Negative => prop_oneof![Just(0.0), above(0.0)].boxed(),
        Range::Closed(a, b) => prop_oneof![below(a), above(b)].boxed(),
        Range::OpenClosed(a, b) => prop_oneof![Just(a), below(a), above(b)].boxed(),
    };
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        finite_outside
    ]
    .boxed()
}

proptest! {
    #![proptest_config(config(256))]

    /// A value outside a Real parameter's range is rejected with that parameter's name, the
    /// value and the range, from defaults that are otherwise valid.
    #[test]
    fn every_value_outside_its_range_is_rejected_by_name(
        (row, v) in (0..TABLE.len())
            .prop_filter("a Real row", |&i| matches!(TABLE[i].access, Access::Real { .. }))
            .prop_flat_map(|i| {
                let Access::Real { range, .. } = TABLE[i].access else { unreachable!() };
                (Just(i), outside(range))
            })
    ) {
        let spec = &TABLE[row];
        let Access::Real { range, get, set, .. } = spec.access else { unreachable!() };
        let mut p = Params::default();
        set(&mut p, v);
        let stored = get(&p);
        prop_assume!(!range.accepts(stored)); // a setter that folds v back into the range
        let e = p.validate().expect_err("an out-of-range value passes");
        prop_assert_eq!(e.name, spec.name);
        prop_assert_eq!(e.value.to_bits(), stored.to_bits());
        prop_assert_eq!(&e.range, &range.describe());
        let message = e.to_string();
        prop_assert!(message.contains(spec.name) && message.contains(&range.describe()), "{}", message);
    }
}

/// Limits of a plausible robot.
fn limits() -> impl Strategy<Value = Limits> {
    (
        0.1..1.5f64,
        0.5..6.0f64,
        5.0..30.0f64,
        0.1..3.0f64,
        0.5..8.0f64,
    )
        .prop_map(|(v, w, wheel, a, alpha)| Limits {
            v_max_m_s: v,
            omega_max_rad_s: w,
            wheel_max_rad_s: wheel,
            accel_m_s2: a,
            alpha_rad_s2: alpha,
        })
}

proptest! {
    #![proptest_config(config(2048))]

    /// Whatever the polar law asks for, with obstacles anywhere around the robot, the
    /// filtered command keeps the wheel-speed, speed and acceleration limits, from a
    /// previous command within them (as every filtered command is). A command the QP
    /// solver returns holds its rows to the solver's feasibility tolerance (1e-8, relative
    /// to the row's scale), so the limits are checked to 1e-7 of their size.
    #[test]
    fn the_filter_keeps_every_limit(
        limits in limits(),
        desired in (finite(), finite()),
        previous in (-1.0..=1.0f64, -1.0..=1.0f64),
        h_s in 0.005..0.25f64,
        pose in (-5.0..5.0f64, -5.0..5.0f64, -PI..PI),
        obstacles in prop::collection::vec((0.0..3.0f64, -PI..PI), 0..12),
        cbf in any::<bool>(),
    ) {
        let robot = Robot::default();
        let fp = FilterParams { cbf, ..FilterParams::default() };
        // A previous command inside the limits: scaled until its wheels are too.
        let mut prev = Twist::new(previous.0 * limits.v_max_m_s, previous.1 * limits.omega_max_rad_s);
        let scale = navigator::kinematics::speed_scale(&robot, &limits, prev).min(1.0);
        prev = Twist::new(prev.v_m_s * scale, prev.omega_rad_s * scale);
        let pose = pose2(pose.0, pose.1, pose.2);
        let obstacles: Vec<Obstacle> = obstacles
            .iter()
            .map(|&(r, a)| Obstacle::at(Point2::new(pose.translation.x + r * a.cos(), pose.translation.y + r * a.sin()), pose, fp.lookahead_m))
            .collect();
        let request = Request { desired: Twist::new(desired.0, desired.1), previous: prev, h_s, pose };
        let got = SafetyFilter::default().filter(&robot, &limits, &fp, request, &obstacles).command;
        let (v, w) = (got.v_m_s, got.omega_rad_s);
        let tol = 1e-7;
        let half = 0.5 * robot.wheel_separation_m;
        let wheel = robot.wheel_radius_m * limits.wheel_max_rad_s;
        prop_assert!(v.is_finite() && w.is_finite(), "{:?}", got);
        prop_assert!((v + w * half).abs() <= wheel * (1.0 + tol) + tol, "right wheel: {:?}", got);
        prop_assert!((v - w * half).abs() <= wheel * (1.0 + tol) + tol, "left wheel: {:?}", got);
        prop_assert!(v.abs() <= limits.v_max_m_s * (1.0 + tol) + tol, "speed: {:?}", got);
        prop_assert!(w.abs() <= limits.omega_max_rad_s * (1.0 + tol) + tol, "turn rate: {:?}", got);
        prop_assert!((v - prev.v_m_s).abs() <= limits.accel_m_s2 * h_s * (1.0 + tol) + tol, "acceleration: {:?} from {:?}", got, prev);
        prop_assert!((w - prev.omega_rad_s).abs() <= limits.alpha_rad_s2 * h_s * (1.0 + tol) + tol, "angular acceleration: {:?} from {:?}", got, prev);
    }
}

/// A scan of `DEFAULT_BEAMS` ranges: no return (0) at every `every`-th beam, a return at
/// `wall` (m) at the others.
fn scan(wall: f64, every: usize) -> Vec<f64> {
    (0..DEFAULT_BEAMS)
        .map(|i| if i % every == 0 { 0.0 } else { wall })
        .collect()
}

proptest! {
    #![proptest_config(config(24))]

    /// The memory a navigator saves after any run reads back into a fresh navigator, which
    /// then saves the same bytes and continues with the same outputs, bit for bit.
    #[test]
    fn saved_memory_restores_and_continues_bit_for_bit(
        goal in (-6.0..6.0f64, -6.0..6.0f64, -PI..PI),
        steps in prop::collection::vec((0.3..6.0f64, 1usize..8, -0.02..0.02f64), 1..40),
        more in prop::collection::vec((0.3..6.0f64, 1usize..8), 1..10),
    ) {
        let goal = pose2(goal.0, goal.1, goal.2);
        let mut nav = Navigator::new(Params::default()).unwrap();
        let (mut x, mut y, mut th) = (0.0, 0.0, 0.0);
        for &(wall, every, turn) in &steps {
            let out = nav.step(pose2(x, y, th), goal, &scan(wall, every), 0.05);
            x += 0.05 * out.command.v_m_s * th.cos();
            y += 0.05 * out.command.v_m_s * th.sin();
            th = wrap_angle(th + 0.05 * out.command.omega_rad_s + turn);
        }
        let mut saved = Vec::new();
        nav.save(&mut saved);
        let mut restored = Navigator::new(Params::default()).unwrap();
        restored.load(&saved).unwrap();
        let mut again = Vec::new();
        restored.save(&mut again);
        prop_assert_eq!(&again, &saved);
        for &(wall, every) in &more {
            let odom = pose2(x, y, th);
            let a = nav.step(odom, goal, &scan(wall, every), 0.05);
            let b = restored.step(odom, goal, &scan(wall, every), 0.05);
            prop_assert_eq!(format!("{a:?}"), format!("{b:?}"));
        }
    }
}
