//! The node's control logic with the packaged FMU and a clock the test sets: freshness,
//! braking with its reason, one log line per episode, bad messages, and the restart from
//! rest. No DDS here; `loopback.rs` runs the same through the node process.

mod common;

use ros2_control_loop::fmu::FmuNavigator;
use ros2_node::control::{Config, Control, Output, Step, Stepper, code};
use ros2_node::msgs::{Header, LaserScan, Odometry, PoseStamped, Time};
use ros2_node::resample::Beams;

fn control() -> Control<FmuNavigator> {
    let nav = FmuNavigator::load(&common::fmu_path(), "control-test", Vec::new()).unwrap();
    Control::new(nav, Config::default())
}

fn odom(x: f64, y: f64, th: f64) -> Odometry {
    let mut m = Odometry {
        header: Header {
            stamp: Time::now(),
            frame_id: "odom".into(),
        },
        ..Odometry::default()
    };
    m.pose.pose = common::pose(x, y, th);
    m
}

fn goal(x: f64, y: f64, th: f64, frame: &str) -> PoseStamped {
    PoseStamped {
        header: Header {
            stamp: Time::now(),
            frame_id: frame.into(),
        },
        pose: common::pose(x, y, th),
    }
}

fn clear_scan() -> LaserScan {
    common::scan_msg(360, -std::f64::consts::PI, |_| f64::INFINITY)
}

/// Ticks at 20 Hz from `t` for `n` ticks, feeding odometry and (when `scan`) scans at every
/// tick; returns the outputs.
fn run<N: Stepper>(
    c: &mut Control<N>,
    t: &mut f64,
    n: usize,
    scan: bool,
    odo: bool,
) -> Vec<Output> {
    (0..n)
        .map(|_| {
            *t += 0.05;
            if scan {
                c.on_scan(&clear_scan(), *t);
            }
            if odo {
                c.on_odom(&odom(0.0, 0.0, 0.0), *t);
            }
            c.tick(*t)
        })
        .collect()
}

#[test]
fn it_brakes_until_goal_scan_and_odometry_are_there_and_says_why() {
    let mut c = control();
    let o = c.tick(0.0);
    assert_eq!(
        (o.status, o.twist.linear.x, o.filter_status),
        (code::NO_GOAL, 0.0, -1)
    );
    assert!(o.text.contains("no goal"), "{}", o.text);
    assert_eq!(o.log.len(), 1, "the episode's start is logged");
    c.on_goal(&goal(3.0, 0.0, 0.0, "odom"), 0.01);
    let o = c.tick(0.05);
    assert_eq!(o.status, code::SCAN_STALE);
    assert!(o.text.contains("no scan received yet"), "{}", o.text);
    c.on_scan(&clear_scan(), 0.06);
    let o = c.tick(0.10);
    assert_eq!(o.status, code::ODOM_STALE);
    c.on_odom(&odom(0.0, 0.0, 0.0), 0.11);
    let o = c.tick(0.15);
    assert_eq!(o.status, 0, "{}", o.text);
    assert!(o.twist.linear.x > 0.0, "drives toward the goal ahead");
    assert_eq!(
        o.log,
        vec!["driving again after: no odometry received yet".to_string()]
    );
    let (mx, my, _) = o.mid.unwrap();
    assert!(
        mx > 0.0 && my.abs() < 1e-9,
        "the middle goal lies ahead: {mx} {my}"
    );
}

#[test]
fn stale_scans_and_odometry_brake_after_their_timeouts_and_each_episode_logs_once() {
    let mut c = control();
    let mut t = 0.0;
    c.on_goal(&goal(3.0, 0.0, 0.0, "odom"), 0.0);
    let o = run(&mut c, &mut t, 40, true, true);
    let v_driving = o.last().unwrap().twist.linear.x;
    // v = k_rho·rho toward a middle goal at most apf.step_max = 0.6 m ahead.
    assert!(v_driving > 0.2, "ramped up: {v_driving}");

    // Scans stop at t; odometry goes on. Braked once the newest scan is older than 0.5 s.
    let last_scan = t;
    let o = run(&mut c, &mut t, 20, false, true);
    let first = o.iter().position(|o| o.status == code::SCAN_STALE).unwrap();
    let braked_at = last_scan + 0.05 * (first + 1) as f64;
    assert!(
        (braked_at - last_scan - 0.5).abs() < 0.051,
        "braked {} s after the last scan",
        braked_at - last_scan
    );
    assert!(
        o[..first]
            .iter()
            // The odometry here stands still, so after `escape.window` without progress
            // the FMU may escape (status 4): still driving.
            .all(|o| (o.status == 0 || o.status == 4) && o.twist.linear.x > 0.0)
    );
    assert!(
        o[first..]
            .iter()
            .all(|o| o.twist.linear.x == 0.0 && o.twist.angular.z == 0.0)
    );
    assert!(
        o[first].text.contains("no scan for 0.5"),
        "{}",
        o[first].text
    );
    let logs: Vec<_> = o.iter().flat_map(|o| o.log.clone()).collect();
    assert_eq!(logs.len(), 1, "once per episode, not every tick: {logs:?}");

    // Scans back: driving resumes from rest (the FMU is reset), within the accel limit.
    let o = run(&mut c, &mut t, 3, true, true);
    assert_eq!(o[0].status, 0);
    assert!(
        o[0].log[0].starts_with("driving again after: no scan for"),
        "{:?}",
        o[0].log
    );
    assert!(
        o[0].twist.linear.x > 0.0 && o[0].twist.linear.x <= 0.5 * 0.05 + 1e-9,
        "from rest, at most limit.accel * h: {}",
        o[0].twist.linear.x
    );

    // Odometry stops: braked after 0.2 s.
    let last_odom = t;
    let o = run(&mut c, &mut t, 10, true, false);
    let first = o.iter().position(|o| o.status == code::ODOM_STALE).unwrap();
    let after = 0.05 * (first + 1) as f64;
    assert!(
        (after - 0.2).abs() < 0.051,
        "braked {after} s after the last odometry"
    );
    assert!(
        o[first].text.contains("no odometry for"),
        "{}",
        o[first].text
    );
    let _ = last_odom;
}

#[test]
fn bad_messages_get_the_safe_answer_and_a_message_naming_the_field() {
    let mut c = control();
    let mut t = 0.0;
    c.on_goal(&goal(3.0, 0.0, 0.0, "odom"), 0.0);
    run(&mut c, &mut t, 10, true, true);

    // NaN odometry: braked at once, the field and the value named.
    let mut bad = odom(0.0, 0.0, 0.0);
    bad.pose.pose.position.x = f64::NAN;
    c.on_odom(&bad, t);
    let o = c.tick(t + 0.01);
    assert_eq!((o.status, o.twist.linear.x), (code::INVALID_ODOM, 0.0));
    assert!(o.text.contains("position.x = NaN"), "{}", o.text);
    // A zero quaternion has no heading.
    let mut bad = odom(0.0, 0.0, 0.0);
    bad.pose.pose.orientation.w = 0.0;
    c.on_odom(&bad, t + 0.02);
    let o = c.tick(t + 0.05);
    assert_eq!(o.status, code::INVALID_ODOM);
    assert!(o.log.is_empty(), "same episode, no new line: {:?}", o.log);
    assert!(o.text.contains("no planar heading"), "{}", o.text);
    t += 0.05;
    run(&mut c, &mut t, 2, true, true);

    // A scan with the wrong length.
    let mut s = clear_scan();
    s.ranges.truncate(300);
    c.on_scan(&s, t);
    let o = c.tick(t + 0.01);
    assert_eq!(o.status, code::INVALID_SCAN);
    assert!(o.text.contains("ranges has 300 values"), "{}", o.text);
    t += 0.01;
    run(&mut c, &mut t, 2, true, true);

    // A goal in another frame, and a NaN goal.
    c.on_goal(&goal(3.0, 0.0, 0.0, "map"), t);
    let o = c.tick(t + 0.01);
    assert_eq!(o.status, code::INVALID_GOAL);
    assert!(
        o.text.contains("frame_id = `map`") && o.text.contains("`odom`"),
        "{}",
        o.text
    );
    c.on_goal(&goal(f64::NAN, 0.0, 0.0, "odom"), t + 0.02);
    let o = c.tick(t + 0.03);
    assert_eq!(o.status, code::INVALID_GOAL);
    assert!(o.text.contains("position.x = NaN"), "{}", o.text);
    // A valid goal drives again; "/odom" is the same frame as "odom".
    c.on_goal(&goal(3.0, 0.0, 0.0, "/odom"), t + 0.04);
    t += 0.04;
    let o = run(&mut c, &mut t, 2, true, true);
    assert_eq!(o[1].status, 0, "{}", o[1].text);
}

#[test]
fn a_goal_in_another_frame_is_refused_whichever_comes_first() {
    let mut c = control();
    // The goal in `map` before any odometry names its frame.
    c.on_goal(&goal(3.0, 0.0, 0.0, "map"), 0.0);
    c.on_scan(&clear_scan(), 0.0);
    c.on_odom(&odom(0.0, 0.0, 0.0), 0.01);
    let o = c.tick(0.05);
    assert_eq!(o.status, code::INVALID_GOAL, "{}", o.text);
    assert!(o.text.contains("frame_id = `map`"), "{}", o.text);
    // The same goal in `odom` drives.
    c.on_goal(&goal(3.0, 0.0, 0.0, "odom"), 0.06);
    c.on_scan(&clear_scan(), 0.06);
    c.on_odom(&odom(0.0, 0.0, 0.0), 0.06);
    assert_eq!(c.tick(0.10).status, 0);
}

/// The packaged FMU, with `fmi2DoStep` failing on the steps `fail` names (0-based count of
/// step calls), as an FMU error would.
struct Failing {
    fmu: FmuNavigator,
    calls: usize,
    resets: usize,
    fail: std::ops::Range<usize>,
}

impl Stepper for Failing {
    fn beams(&self) -> Beams {
        self.fmu.beams()
    }
    fn step(&mut self, t_s: f64, inputs: fmu_importer::Inputs<'_>) -> Result<Step, String> {
        let k = self.calls;
        self.calls += 1;
        if self.fail.contains(&k) {
            return Err("fmi2DoStep returned fmi2Error".into());
        }
        self.fmu.step(t_s, inputs)
    }
    fn reset(&mut self) -> Result<(), String> {
        self.resets += 1;
        self.fmu.reset()
    }
}

#[test]
fn an_fmu_error_brakes_logs_once_and_driving_resumes_after_a_reset() {
    let fmu = FmuNavigator::load(&common::fmu_path(), "failing", Vec::new()).unwrap();
    let nav = Failing {
        fmu,
        calls: 0,
        resets: 0,
        fail: 10..15,
    };
    let mut c = Control::new(nav, Config::default());
    let mut t = 0.0;
    c.on_goal(&goal(3.0, 0.0, 0.0, "odom"), 0.0);
    let o = run(&mut c, &mut t, 25, true, true);
    // Steps 0–9 drive, 10–14 fail, then it drives again.
    let failed: Vec<_> = o.iter().filter(|o| o.status == code::FMU_ERROR).collect();
    assert_eq!(failed.len(), 5);
    assert!(
        failed
            .iter()
            .all(|o| o.twist.linear.x == 0.0 && o.twist.angular.z == 0.0)
    );
    assert!(
        failed[0]
            .text
            .contains("FMU error: fmi2DoStep returned fmi2Error"),
        "{}",
        failed[0].text
    );
    let logs: Vec<_> = o.iter().flat_map(|o| o.log.clone()).collect();
    assert_eq!(
        logs.iter()
            .filter(|l| l.starts_with("braking: FMU error"))
            .count(),
        1,
        "{logs:?}"
    );
    assert_eq!(o.last().unwrap().status, 0, "drives again");
    // Reset before each retry after an error (5), and once before the first step.
    assert!(c.navigator().resets >= 5, "{}", c.navigator().resets);
}

#[test]
fn a_720_beam_scan_from_zero_reaches_the_fmu_by_angle() {
    let mut c = control();
    // A wall 1 m ahead (±30°) in a 720-beam scan that starts at 0 rad, as some drivers send.
    let s = common::scan_msg(720, 0.0, |k| {
        let a = k as f64 * std::f64::consts::PI / 360.0;
        let a = kobuki::angle::wrap(a);
        if a.abs() <= 30f64.to_radians() {
            1.0 / a.cos()
        } else {
            f64::INFINITY
        }
    });
    c.on_scan(&s, 0.0);
    let b = c.navigator().beams();
    let r = c.ranges();
    assert_eq!(r.len(), b.count);
    // FMU beam 181 (index 180) points straight ahead.
    assert!((r[180] - 1.0).abs() < 1e-6, "{}", r[180]);
    assert!(
        (r[150] - 1.0 / 30f64.to_radians().cos()).abs() < 0.01,
        "{}",
        r[150]
    );
    assert!(r[0..140].iter().all(|x| x.is_infinite()));
    assert!(r[222..].iter().all(|x| x.is_infinite()));
}
