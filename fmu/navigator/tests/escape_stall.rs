//! `escape.window` and `escape.stall` are two timers: a robot that makes no progress is
//! trapped after `escape.window`, and while escaping, one that neither moves nor turns has
//! the passage ahead closed after `escape.stall`.

use std::f64::consts::PI;

use navigator::escape::Mode;
use navigator::geometry::{Pose2, pose2, wrap_angle};
use navigator::{Navigator, Params};

/// The times (s) at which a robot whose odometry never moves (its wheels slip, say) beside
/// a wall behind it, within Q*, is first escaping and first has a passage closed.
fn trap_and_first_closure(window_s: f64, stall_s: f64) -> (f64, f64) {
    let mut p = Params::with_beams(360);
    p.escape.window_s = window_s;
    p.escape.stall_s = stall_s;
    let mut nav = Navigator::new(p).unwrap();
    // Beam i points at −π + i°: returns 0.8 m away behind the robot.
    let mut ranges = vec![f64::INFINITY; 360];
    for i in (0..20).chain(340..360) {
        ranges[i] = 0.8;
    }
    let goal = pose2(5.0, 0.0, 0.0);
    let h = 0.05;
    let (mut trapped, mut closed) = (None, None);
    for k in 1..=400 {
        let t = k as f64 * h;
        nav.step(Pose2::default(), goal, &ranges, h);
        if trapped.is_none() && nav.escape().mode() == Mode::Escaping {
            trapped = Some(t);
        }
        if closed.is_none() && nav.escape().closed() > 0 {
            closed = Some(t);
        }
    }
    (trapped.expect("trapped"), closed.expect("a passage closed"))
}

#[test]
fn no_progress_with_no_return_within_reach_is_no_trap() {
    // Turning from rest or a slow final approach in the open: the plain field has no
    // minimum but the goal there, so the escape leaves it in charge.
    let p = Params::with_beams(360);
    assert_eq!(navigator::escape::trap_reach_m(&p), p.gains.q_star_m);
    let mut nav = Navigator::new(p).unwrap();
    let mut ranges = vec![f64::INFINITY; 360];
    ranges[0] = p.gains.q_star_m + 0.05;
    for _ in 0..400 {
        nav.step(Pose2::default(), pose2(5.0, 0.0, 0.0), &ranges, 0.05);
        assert_eq!(nav.escape().mode(), Mode::Plain);
    }
}

#[test]
fn the_trap_window_and_the_stall_timer_are_separate() {
    for (window, stall) in [(2.0, 2.0), (2.0, 0.5), (1.0, 3.0)] {
        let (trapped, closed) = trap_and_first_closure(window, stall);
        assert!(
            (trapped - window).abs() <= 0.051,
            "{window} {stall}: trapped at {trapped}"
        );
        assert!(
            (closed - trapped - stall).abs() <= 0.051,
            "{window} {stall}: closed at {closed}, trapped at {trapped}"
        );
    }
}

#[test]
fn turning_in_place_is_no_stall() {
    // A robot whose position never moves but that turns at 0.6 rad/s (its rim moves by
    // stuck.progress in about a second), beside a wall fixed in the world behind its start:
    // it is trapped, but no passage is closed, however long it turns.
    let p = Params::with_beams(360);
    let mut nav = Navigator::new(p).unwrap();
    let goal = pose2(5.0, 0.0, 0.0);
    let h = 0.05;
    let mut escaping = false;
    for k in 1..=400 {
        let theta = 0.6 * k as f64 * h;
        // Beam i points at θ − π + i° in the world; the wall spans ±20° around π.
        let ranges: Vec<f64> = (0..360)
            .map(|i| {
                let world = theta - PI + (i as f64).to_radians();
                let off = wrap_angle(world - PI);
                if off.abs() <= 20f64.to_radians() {
                    0.8
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        nav.step(pose2(0.0, 0.0, theta), goal, &ranges, h);
        escaping |= nav.escape().mode() == Mode::Escaping;
        assert_eq!(nav.escape().closed(), 0, "closed at t = {} s", k as f64 * h);
    }
    assert!(escaping, "the robot that makes no progress is trapped");
}
