//! The QP filter against an exact 2-variable reference written here: on seeded random
//! instances whose rows are jointly feasible, the filter's command equals the exact
//! answer, found by enumerating the active sets, to 1e-6, with and without safety rows.
//! The answer, from the filter's documentation: the minimiser of the objective with the
//! curvature term under the limit rows, when it satisfies the safety rows; otherwise the
//! minimiser of the objective without the curvature term under every row.

use navigator::filter::{FilterStatus, Request, SafetyFilter};
use navigator::geometry::{Planar, Point2, Pose2, pose2};
use navigator::params::{FilterParams, Limits, Robot};
use navigator::polar::Twist;
use navigator::scan::Obstacle;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Rows g·u ≤ c of one instance, written from the problem statement.
fn rows(
    robot: &Robot,
    l: &Limits,
    fp: &FilterParams,
    prev: Twist,
    h: f64,
    pose: Pose2,
    obs: &[Obstacle],
) -> Vec<([f64; 2], f64)> {
    let half = robot.wheel_separation_m / 2.0;
    let wheel = robot.wheel_radius_m * l.wheel_max_rad_s;
    let mut r = vec![
        ([1.0, half], wheel),
        ([-1.0, -half], wheel),
        ([1.0, -half], wheel),
        ([-1.0, half], wheel),
        ([1.0, 0.0], l.v_max_m_s),
        ([-1.0, 0.0], l.v_max_m_s),
        ([0.0, 1.0], l.omega_max_rad_s),
        ([0.0, -1.0], l.omega_max_rad_s),
        ([1.0, 0.0], prev.v_m_s + l.accel_m_s2 * h),
        ([-1.0, 0.0], -prev.v_m_s + l.accel_m_s2 * h),
        ([0.0, 1.0], prev.omega_rad_s + l.alpha_rad_s2 * h),
        ([0.0, -1.0], -prev.omega_rad_s + l.alpha_rad_s2 * h),
    ];
    if fp.cbf {
        let mut near: Vec<&Obstacle> = obs.iter().collect();
        near.sort_by(|a, b| a.safety_distance_m.total_cmp(&b.safety_distance_m));
        let (s, c) = pose.theta().sin_cos();
        let p = Point2::new(pose.x() + fp.lookahead_m * c, pose.y() + fp.lookahead_m * s);
        for o in near.into_iter().take(navigator::filter::MAX_SAFETY_ROWS) {
            let d = p - o.safety_point;
            let hval = d.norm_squared() - fp.d_safe_m * fp.d_safe_m;
            // ḣ = 2 d·ṗ, ṗ = v(c, s) + lω(−s, c); ḣ ≥ −γh, and the approach speed −d̂·ṗ
            // at most √(a·(‖d‖ − d_safe)).
            let gv = 2.0 * (d.x * c + d.y * s);
            let gw = 2.0 * fp.lookahead_m * (-d.x * s + d.y * c);
            let dist = d.norm();
            let braking = 2.0 * dist * (l.accel_m_s2 * (dist - fp.d_safe_m).max(0.0)).sqrt();
            r.push(([-gv, -gw], (fp.cbf_gamma * hval).min(braking)));
        }
    }
    r
}

/// True when u satisfies every row, to 1e-10 (relative).
fn satisfies(rows: &[([f64; 2], f64)], u: [f64; 2]) -> bool {
    rows.iter()
        .all(|(g, c)| g[0] * u[0] + g[1] * u[1] <= c + 1e-10 * (1.0 + c.abs()))
}

/// The exact minimiser of (u − u_d)ᵀ M (u − u_d) over the rows, by active-set enumeration;
/// `None` when the rows admit no point.
fn reference(m: [[f64; 2]; 2], ud: [f64; 2], rows: &[([f64; 2], f64)]) -> Option<[f64; 2]> {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let minv = [
        [m[1][1] / det, -m[0][1] / det],
        [-m[1][0] / det, m[0][0] / det],
    ];
    let cost = |u: [f64; 2]| {
        let d = [u[0] - ud[0], u[1] - ud[1]];
        d[0] * (m[0][0] * d[0] + m[0][1] * d[1]) + d[1] * (m[1][0] * d[0] + m[1][1] * d[1])
    };
    let feasible = |u: [f64; 2]| satisfies(rows, u);
    let mut cands = vec![ud];
    for (g, c) in rows {
        // Minimiser on the line g·u = c.
        let mg = [
            minv[0][0] * g[0] + minv[0][1] * g[1],
            minv[1][0] * g[0] + minv[1][1] * g[1],
        ];
        let den = g[0] * mg[0] + g[1] * mg[1];
        if den.abs() > 1e-15 {
            let lam = (g[0] * ud[0] + g[1] * ud[1] - c) / den;
            cands.push([ud[0] - lam * mg[0], ud[1] - lam * mg[1]]);
        }
    }
    for i in 0..rows.len() {
        for j in i + 1..rows.len() {
            let (a, b) = (rows[i], rows[j]);
            let d = a.0[0] * b.0[1] - a.0[1] * b.0[0];
            if d.abs() > 1e-12 {
                cands.push([
                    (a.1 * b.0[1] - a.0[1] * b.1) / d,
                    (a.0[0] * b.1 - a.1 * b.0[0]) / d,
                ]);
            }
        }
    }
    cands
        .into_iter()
        .filter(|u| feasible(*u))
        .min_by(|a, b| cost(*a).total_cmp(&cost(*b)))
}

fn run(cbf: bool, seed: u64) -> (usize, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let robot = Robot::default();
    let mut filter = SafetyFilter::default();
    let (mut compared, mut solved) = (0, 0);
    for case in 0..14_000 {
        let limits = Limits {
            v_max_m_s: rng.gen_range(0.2..1.0),
            omega_max_rad_s: rng.gen_range(1.0..4.0),
            wheel_max_rad_s: rng.gen_range(8.0..25.0),
            accel_m_s2: rng.gen_range(0.2..2.0),
            alpha_rad_s2: rng.gen_range(1.0..6.0),
        };
        let fp = FilterParams {
            weight_v: rng.gen_range(0.1..2.0),
            weight_omega: rng.gen_range(0.01..1.0),
            weight_curvature: if case % 3 == 0 {
                0.0
            } else {
                rng.gen_range(0.0..200.0)
            },
            cbf,
            cbf_gamma: rng.gen_range(0.5..5.0),
            lookahead_m: rng.gen_range(0.05..0.3),
            d_safe_m: rng.gen_range(0.2..0.4),
        };
        let h = rng.gen_range(0.01..0.2);
        // A previous command inside the speed limits (as every filtered command is).
        let prev = loop {
            let u = Twist::new(
                rng.gen_range(-1.0..1.0) * limits.v_max_m_s,
                rng.gen_range(-1.0..1.0) * limits.omega_max_rad_s,
            );
            if navigator::kinematics::speed_scale(&robot, &limits, u) >= 1.0 {
                break u;
            }
        };
        let desired = Twist::new(rng.gen_range(-1.5..1.5), rng.gen_range(-5.0..5.0));
        let pose = pose2(
            rng.gen_range(-2.0..2.0),
            rng.gen_range(-2.0..2.0),
            rng.gen_range(-3.1..3.1),
        );
        let obs: Vec<Obstacle> = (0..rng.gen_range(0..11))
            .map(|_| {
                let (r, a) = (rng.gen_range(0.45..1.5), rng.gen_range(-3.2..3.2));
                Obstacle::at(
                    Point2::new(pose.x() + r * f64::cos(a), pose.y() + r * f64::sin(a)),
                    pose,
                    fp.lookahead_m,
                )
            })
            .collect();
        let rs = rows(&robot, &limits, &fp, prev, h, pose, &obs);
        let norm = desired.v_m_s.hypot(desired.omega_rad_s);
        let n = [-desired.omega_rad_s / norm, desired.v_m_s / norm];
        let m = [
            [
                fp.weight_v + fp.weight_curvature * n[0] * n[0],
                fp.weight_curvature * n[0] * n[1],
            ],
            [
                fp.weight_curvature * n[0] * n[1],
                fp.weight_omega + fp.weight_curvature * n[1] * n[1],
            ],
        ];
        let plain = [[fp.weight_v, 0.0], [0.0, fp.weight_omega]];
        let ud = [desired.v_m_s, desired.omega_rad_s];
        let exact = match reference(m, ud, &rs[..12]) {
            Some(u) if satisfies(&rs, u) => u,
            _ => match reference(plain, ud, &rs) {
                Some(u) => u,
                None => continue,
            },
        };
        let request = Request {
            desired,
            previous: prev,
            h_s: h,
            pose,
        };
        let got = filter.filter(&robot, &limits, &fp, request, &obs);
        assert!(
            matches!(got.status, FilterStatus::PassThrough | FilterStatus::Solved),
            "case {case}: {got:?}"
        );
        let err = (got.command.v_m_s - exact[0])
            .abs()
            .max((got.command.omega_rad_s - exact[1]).abs());
        assert!(
            err < 1e-6,
            "case {case} (cbf {cbf}): filter {:?}, exact {exact:?}, error {err:e}",
            got.command
        );
        compared += 1;
        if got.status == FilterStatus::Solved {
            solved += 1;
        }
    }
    (compared, solved)
}

#[test]
fn filter_matches_the_exact_reference_without_safety_rows() {
    let (compared, solved) = run(false, 1);
    assert!(
        compared >= 10_000 && solved > 5_000,
        "{compared} compared, {solved} solved"
    );
}

#[test]
fn filter_matches_the_exact_reference_with_safety_rows() {
    let (compared, solved) = run(true, 2);
    assert!(
        compared >= 10_000 && solved > 5_000,
        "{compared} compared, {solved} solved"
    );
}

/// A robot driving at v_max straight at a post, with the polar law asking for full speed
/// all the way: the safety rows slow it within the acceleration limit, so that none of them
/// ever has to give way, and its look-ahead point stops outside `filter.d_safe`.
#[test]
fn a_robot_at_full_speed_brakes_in_time_for_a_post_ahead() {
    let (robot, limits, fp) = (Robot::default(), Limits::default(), FilterParams::default());
    let mut filter = SafetyFilter::default();
    let post = Point2::new(3.0, 0.0);
    let h = 0.05;
    let (mut x, mut previous) = (0.0, Twist::new(limits.v_max_m_s, 0.0));
    for step in 0..400 {
        let pose = pose2(x, 0.0, 0.0);
        let request = Request {
            desired: Twist::new(limits.v_max_m_s, 0.0),
            previous,
            h_s: h,
            pose,
        };
        let obstacles = [Obstacle::at(post, pose, fp.lookahead_m)];
        let got = filter.filter(&robot, &limits, &fp, request, &obstacles);
        assert!(
            matches!(got.status, FilterStatus::PassThrough | FilterStatus::Solved),
            "step {step}, x = {x:.3} m, v = {:.3} m/s: {got:?}",
            previous.v_m_s
        );
        x += got.command.v_m_s * h;
        previous = got.command;
    }
    let gap = post.x - (x + fp.lookahead_m);
    assert!(
        gap >= fp.d_safe_m - 1e-9 && gap < fp.d_safe_m + 0.02,
        "the look-ahead point stops {gap:.4} m from the post, d_safe {} m",
        fp.d_safe_m
    );
}
