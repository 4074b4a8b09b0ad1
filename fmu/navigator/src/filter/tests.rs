use super::*;
use crate::geometry::Point2;

#[test]
fn safety_coefficient_positions_match_the_matrix() {
    let cbf: [(f64, f64); K] = std::array::from_fn(|k| (10.0 + k as f64, 20.0 + k as f64));
    let a = matrix(0.5 * kobuki::base::WHEEL_SEPARATION_M, &cbf);
    for k in 0..K {
        assert_eq!(a.nzval[CBF_NZ[k]], cbf[k].0);
        assert_eq!(a.nzval[CBF_NZ[K + k]], cbf[k].1);
        assert_eq!(a.rowval[CBF_NZ[k]], 12 + k);
    }
}

#[test]
fn feasible_commands_pass_through_without_a_solve() {
    let mut f = SafetyFilter::default();
    let r = f.filter(
        &Robot::default(),
        &Limits::default(),
        &FilterParams::default(),
        Request {
            desired: Twist::new(0.2, 0.1),
            previous: Twist::new(0.19, 0.1),
            h_s: 0.05,
            pose: Pose2::default(),
        },
        &[],
    );
    assert_eq!(r.status, FilterStatus::PassThrough);
    assert_eq!(r.command, Twist::new(0.2, 0.1));
    assert!(f.solver.is_none());
}

#[test]
fn the_solve_respects_the_limits_and_keeps_curvature() {
    let mut f = SafetyFilter::default();
    let (robot, limits) = (Robot::default(), Limits::default());
    let prev = Twist::new(0.5, 1.0);
    // A strong curvature weight (the default, 10, trades some curvature for speed).
    let fp = FilterParams {
        weight_curvature: 100.0,
        ..FilterParams::default()
    };
    let r = f.filter(
        &robot,
        &limits,
        &fp,
        Request {
            desired: Twist::new(2.0, 4.0),
            previous: prev,
            h_s: 1.0,
            pose: Pose2::default(),
        },
        &[],
    );
    assert_eq!(r.status, FilterStatus::Solved);
    let w = crate::kinematics::wheel_speeds(&robot, r.command);
    assert!(w.left_rad_s.abs() <= 20.0 + 1e-12 && w.right_rad_s.abs() <= 20.0 + 1e-12);
    assert!(r.command.v_m_s <= 0.7 + 1e-12);
    assert!(
        (r.command.omega_rad_s / r.command.v_m_s - 2.0).abs() < 0.02,
        "{:?}",
        r.command
    );
}

#[test]
fn a_robot_blocked_ahead_turns_toward_its_goal() {
    // At rest, a post 0.4 m ahead: the look-ahead point is 0.3 m = d_safe from it, so
    // the safety row allows no approach. The polar law wants (0.5 m/s, 0.5 rad/s).
    let (robot, limits, fp) = (Robot::default(), Limits::default(), FilterParams::default());
    let o = Obstacle::at(Point2::new(0.4, 0.0), Pose2::default(), fp.lookahead_m);
    let r = SafetyFilter::default().filter(
        &robot,
        &limits,
        &fp,
        Request {
            desired: Twist::new(0.5, 0.5),
            previous: Twist::new(0.0, 0.0),
            h_s: 0.05,
            pose: Pose2::default(),
        },
        &[o],
    );
    assert_eq!(r.status, FilterStatus::Solved, "{r:?}");
    // It turns as fast as the acceleration limit allows (3.5 rad/s² · 0.05 s), without
    // moving toward the post. With the curvature term ω would stay near 0 (the term keeps
    // ω/v near the desired ratio, and v is held at 0): the robot would wait.
    assert!(r.command.v_m_s.abs() < 1e-6, "{r:?}");
    assert!((r.command.omega_rad_s - 0.175).abs() < 1e-9, "{r:?}");
}

#[test]
fn an_obstacle_ahead_brakes_the_robot() {
    let mut f = SafetyFilter::default();
    let robot = Robot::default();
    let limits = Limits::default();
    let fp = FilterParams {
        d_safe_m: 0.3,
        ..FilterParams::default()
    };
    let run = |f: &mut SafetyFilter, x: f64, v_prev: f64| {
        let o = Obstacle::at(Point2::new(x, 0.0), Pose2::default(), fp.lookahead_m);
        f.filter(
            &robot,
            &limits,
            &fp,
            Request {
                desired: Twist::new(0.5, 0.0),
                previous: Twist::new(v_prev, 0.0),
                h_s: 0.05,
                pose: Pose2::default(),
            },
            &[o],
        )
    };
    // Post 1.0 m ahead: look-ahead point 0.9 m from it, h = 0.9² − 0.3² = 0.72, and
    // ḣ = −2·0.9·v ≥ −γh allows v ≤ 2·0.72/1.8 = 0.8: the command passes.
    assert_eq!(run(&mut f, 1.0, 0.5).status, FilterStatus::PassThrough);
    // Post 0.5 m ahead: h = 0.4² − 0.09 = 0.07, v ≤ 2·0.07/0.8 = 0.175; from 0.2 m/s the
    // acceleration limit allows 0.175, so the safety row binds exactly.
    let r = run(&mut f, 0.5, 0.2);
    assert_eq!(r.status, FilterStatus::Solved, "{r:?}");
    assert!((r.command.v_m_s - 0.175).abs() < 1e-9, "{r:?}");
    // Post 0.45 m ahead at 0.5 m/s: the safety row wants v ≤ 0.093, the acceleration
    // limit allows no less than 0.475. The limits hold; the relaxed safety row is reported.
    let r = run(&mut f, 0.45, 0.5);
    assert_eq!(r.status, FilterStatus::Relaxed, "{r:?}");
    assert!(
        (r.command.v_m_s - 0.475).abs() < 1e-9 && r.slack > 0.0,
        "{r:?}"
    );
}
