//! The navigator in a closed loop with a unicycle and an analytic lidar: a symmetric trap
//! is reported as stuck (never as arrival) by the plain method and escaped with the escape
//! on.

use std::f64::consts::PI;

use navigator::geometry::{Planar, Pose2, pose2, wrap_angle};
use navigator::polar::Twist;
use navigator::{Navigator, Params, Status};

/// Ranges of `n` beams from `pose` to circles `(x, y, r)`; inf where nothing is hit.
fn scan(pose: Pose2, circles: &[(f64, f64, f64)], n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let a = pose.theta() - PI + i as f64 * 2.0 * PI / n as f64;
            let (dx, dy) = (a.cos(), a.sin());
            circles
                .iter()
                .filter_map(|&(cx, cy, r)| {
                    let (ox, oy) = (pose.x() - cx, pose.y() - cy);
                    let b = ox * dx + oy * dy;
                    let c = ox * ox + oy * oy - r * r;
                    let disc = b * b - c;
                    (disc >= 0.0).then(|| -b - disc.sqrt()).filter(|t| *t > 0.0)
                })
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

fn advance(p: &mut Pose2, t: Twist, h: f64) {
    let th = p.theta() + 0.5 * t.omega_rad_s * h;
    *p = pose2(
        p.x() + t.v_m_s * h * th.cos(),
        p.y() + t.v_m_s * h * th.sin(),
        wrap_angle(p.theta() + t.omega_rad_s * h),
    );
}

/// A U-shaped cup of posts opening toward a robot at the origin, the goal (5, 0) behind its
/// bottom: the field is symmetric about the x axis, and inside the cup repulsion balances
/// attraction.
fn cup() -> Vec<(f64, f64, f64)> {
    let mut post = Vec::new();
    for k in 0..=20 {
        let y = -1.0 + 0.1 * k as f64;
        post.push((2.5, y, 0.06));
    }
    for k in 0..12 {
        let x = 1.3 + 0.1 * k as f64;
        post.push((x, -1.0, 0.06));
        post.push((x, 1.0, 0.06));
    }
    post
}

/// Runs the cup for `t_max` seconds; returns the status of every step and the final pose.
fn run_cup(params: Params, t_max: f64) -> (Vec<Status>, Pose2) {
    let post = cup();
    let goal = pose2(5.0, 0.0, 0.0);
    let mut nav = Navigator::new(params).unwrap();
    let mut pose = pose2(0.0, 0.0, 0.0);
    let h = 0.05;
    let mut statuses = Vec::new();
    for _ in 0..(t_max / h) as usize {
        let out = nav.step(pose, goal, &scan(pose, &post, 360), h);
        statuses.push(out.status);
        if out.status == Status::Arrived {
            break;
        }
        advance(&mut pose, out.command, h);
        let clearance = post
            .iter()
            .map(|&(x, y, r)| (pose.x() - x).hypot(pose.y() - y) - r)
            .fold(f64::INFINITY, f64::min)
            - kobuki::base::BODY_RADIUS_M;
        assert!(clearance > 0.0, "collision at {pose:?}");
    }
    (statuses, pose)
}

#[test]
fn with_the_escape_off_a_symmetric_trap_is_reported_stuck_never_arrived() {
    let mut p = Params::with_beams(360);
    p.escape.enabled = false;
    let (statuses, pose) = run_cup(p, 40.0);
    assert!(
        !statuses.contains(&Status::Arrived),
        "claimed arrival at {pose:?}"
    );
    assert!(!statuses.contains(&Status::Escaping));
    let first = statuses.iter().position(|s| *s == Status::Stuck);
    let t = first.expect("the trap is detected") as f64 * 0.05;
    assert!(t < 25.0, "detected late, at {t} s");
    assert!(navigator::distance(pose, pose2(5.0, 0.0, 0.0)) > 2.0);
}

#[test]
fn with_the_escape_on_the_robot_leaves_the_cup_and_arrives() {
    let (statuses, pose) = run_cup(Params::with_beams(360), 90.0);
    let first = statuses.iter().position(|s| *s == Status::Escaping);
    let t = first.expect("the escape engages") as f64 * 0.05;
    assert!(t < 15.0, "engaged late, at {t} s");
    assert!(!statuses.contains(&Status::Stuck));
    assert_eq!(statuses.last(), Some(&Status::Arrived), "ended at {pose:?}");
}

#[test]
fn progress_clears_stuck_and_an_open_goal_is_reached() {
    let goal = pose2(2.0, -1.0, -PI / 2.0);
    let mut nav = Navigator::new(Params::with_beams(360)).unwrap();
    let mut pose = pose2(0.0, 0.0, PI); // facing away: turns in place first
    let h = 0.05;
    let inf = vec![f64::INFINITY; 360];
    let mut arrived = false;
    for _ in 0..(40.0 / h) as usize {
        let out = nav.step(pose, goal, &inf, h);
        assert_ne!(out.status, Status::Stuck);
        if out.status == Status::Arrived {
            arrived = true;
            break;
        }
        advance(&mut pose, out.command, h);
    }
    assert!(arrived, "{pose:?}");
    assert!(
        navigator::distance(pose, goal) <= 0.03
            && wrap_angle(goal.theta() - pose.theta()).abs() <= 0.05
    );
}

#[test]
fn a_robot_that_stops_beyond_the_tolerance_in_the_final_rotation_arrives_once_turned() {
    // It came within `goal.tolerance` (0.03 m) of the goal, turned, and braked to a stop
    // 0.045 m from it: inside twice the tolerance, where the final rotation's latch holds.
    let goal = pose2(1.0, 1.0, PI / 2.0);
    let mut nav = Navigator::new(Params::with_beams(360)).unwrap();
    let inf = vec![f64::INFINITY; 360];
    let h = 0.05;
    let out = nav.step(pose2(1.02, 1.0, 0.0), goal, &inf, h);
    assert_eq!(out.status, Status::Driving, "the heading is still off");
    let stopped = pose2(1.045, 1.0, PI / 2.0);
    let mut statuses = Vec::new();
    for _ in 0..(5.0 / h) as usize {
        statuses.push(nav.step(stopped, goal, &inf, h).status);
    }
    assert_eq!(statuses.last(), Some(&Status::Arrived), "{statuses:?}");
    // Beyond twice the tolerance the latch releases: the robot drives to the goal again.
    let out = nav.step(pose2(1.07, 1.0, PI / 2.0), goal, &inf, h);
    assert_eq!(out.status, Status::Driving);
    assert!(out.polar_command.omega_rad_s != 0.0 || out.polar_command.v_m_s != 0.0);
}

/// Drives for 20 s from 2 m before `goal` straight at it with a high kρ and no obstacles;
/// returns the farthest the robot got from the goal after first coming within 5 cm of it
/// (m), and whether it ended arrived.
fn overshoot(goal_brake: f64) -> (f64, bool) {
    let goal = pose2(2.0, 0.0, 0.0);
    let mut p = Params::with_beams(360);
    p.gains.k_rho = 3.0;
    p.gains.k_alpha = 5.0;
    p.planner.goal_brake = goal_brake;
    let mut nav = Navigator::new(p).unwrap();
    let inf = vec![f64::INFINITY; 360];
    let h = 0.05;
    let mut pose = pose2(0.0, 0.0, 0.0);
    let (mut near, mut farthest, mut arrived) = (false, 0.0f64, false);
    for _ in 0..(20.0 / h) as usize {
        let out = nav.step(pose, goal, &inf, h);
        arrived = out.status == Status::Arrived;
        advance(&mut pose, out.command, h);
        let d = navigator::distance(pose, goal);
        near |= d <= 0.05;
        if near {
            farthest = farthest.max(d);
        }
    }
    (farthest, arrived)
}

#[test]
fn the_final_approach_brakes_so_that_the_robot_stops_at_the_goal() {
    // v = kρ·ρ with kρ = 3 asks for more deceleration than the base's 0.5 m/s² within
    // 0.5 m of the goal: without braking the filter carries the robot past it.
    let (past, _) = overshoot(0.0);
    assert!(
        past > 0.15,
        "without braking the robot got only {past} m from the goal"
    );
    let (past, arrived) = overshoot(0.8);
    assert!(arrived);
    assert!(
        past <= 0.05,
        "after coming within 5 cm the robot got {past} m from the goal"
    );
}
