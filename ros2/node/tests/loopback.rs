//! The node as a user runs it: `kobuki-navigator-node` as a child process with the packaged
//! FMU, and this test as the robot, over real DDS on loopback (two ros2-client participants).
//! Each test has its own DDS domain, and stops its node by its pid.

mod common;

use std::time::{Duration, Instant};

use common::{Bus, NodeProcess, Robot, drive, scan_msg, scenario, wait_for};
use ros2_node::control::code;

const CLEAR: fn(usize) -> f64 = |_| f64::INFINITY;

#[test]
fn closed_loop_over_dds_reaches_the_fig4_goal_with_a_720_beam_scan_from_zero() {
    let domain = 61;
    let mut node = NodeProcess::start(domain, "fig4", &[]);
    let mut bus = Bus::new(domain, "/cmd_vel");
    let sc = scenario("paper-fig4.toml");
    let goal = sc.goal;
    // The RPLidar A2 driver's 720 beams, from 0 rad instead of the FMU's −π.
    let mut robot = Robot::new(sc, 720, 0.0);
    let mut last_goal: Option<Instant> = None;
    let took = drive(
        &mut bus,
        &mut robot,
        Duration::from_secs(120),
        |bus, _, _| {
            // Until the node has the goal (DDS discovery takes a moment), resend it.
            let waiting = matches!(bus.last_status, None | Some(code::NO_GOAL));
            if waiting && last_goal.is_none_or(|t| t.elapsed() > Duration::from_millis(300)) {
                bus.goal(goal.0, goal.1, goal.2, "odom");
                last_goal = Some(Instant::now());
            }
        },
        |_, bus| bus.last_status == Some(1),
    );
    let (stat, log) = node.stop(Duration::from_secs(5));
    let took = took.unwrap_or_else(|| {
        panic!(
            "not arrived in 120 s: pose {:?}, status {:?} ({:?})\n{log}",
            robot.pose(),
            bus.last_status,
            bus.last_text
        )
    });
    let p = robot.pose();
    assert!(
        robot.scenario.reached(p),
        "arrived (status 1) at the true pose {p:?}, goal {goal:?}"
    );
    assert!(
        robot.min_clearance_m > 0.0,
        "collision: clearance {}",
        robot.min_clearance_m
    );
    assert!(
        stat.is_some_and(|s| s.success()),
        "clean exit: {stat:?}\n{log}"
    );
    let mid = bus.last_mid.as_ref().expect("middle goals published");
    assert_eq!(mid.header.frame_id, "odom");
    eprintln!(
        "fig4 over DDS: arrived in {:.1} s wall, true pose ({:.3}, {:.3}, {:.3}), least clearance {:.3} m\n{}",
        took.as_secs_f64(),
        p.0,
        p.1,
        p.2,
        robot.min_clearance_m,
        log.lines().last().unwrap_or("")
    );
}

#[test]
fn the_goal_changes_mid_run_and_the_robot_follows_the_new_one() {
    let domain = 62;
    let _node = NodeProcess::start(domain, "goal", &[]);
    let mut bus = Bus::new(domain, "/cmd_vel");
    // Fig. 2's empty workspace: start (0, 0, 0), first goal (3, 3, 90°).
    let sc = scenario("paper-fig2.toml");
    let first = sc.goal;
    let second = (2.5, -1.0, 0.0);
    let mut robot = Robot::new(sc, 360, -std::f64::consts::PI);
    let mut last_goal: Option<Instant> = None;
    let changed = std::cell::Cell::new(false);
    let mut nearest_first = f64::INFINITY;
    let took = drive(
        &mut bus,
        &mut robot,
        Duration::from_secs(90),
        |bus, robot, _| {
            let (x, y, _) = robot.pose();
            let moved = x.hypot(y);
            if !changed.get() && moved > 1.0 {
                changed.set(true);
                last_goal = None;
            }
            let target = if changed.get() { second } else { first };
            let waiting = if changed.get() {
                // Resend until a middle goal toward the second goal shows it arrived.
                !bus.last_mid.as_ref().is_some_and(|m| m.pose.position.y < y)
            } else {
                matches!(bus.last_status, None | Some(code::NO_GOAL))
            };
            if waiting && last_goal.is_none_or(|t| t.elapsed() > Duration::from_millis(300)) {
                bus.goal(target.0, target.1, target.2, "odom");
                last_goal = Some(Instant::now());
            }
            if changed.get() {
                nearest_first = nearest_first.min((x - first.0).hypot(y - first.1));
            }
        },
        |robot, bus| {
            changed.get() && bus.last_status == Some(1) && {
                let (x, y, _) = robot.pose();
                (x - second.0).hypot(y - second.1) < 0.1
            }
        },
    );
    let p = robot.pose();
    assert!(
        took.is_some(),
        "did not arrive at the second goal: pose {p:?}, status {:?} ({:?})",
        bus.last_status,
        bus.last_text
    );
    assert!(
        (p.2 - second.2).abs() < 0.1,
        "arrived with the second goal's heading: {p:?}"
    );
    assert!(
        nearest_first > 1.0,
        "turned away from the first goal: came within {nearest_first} m of it"
    );
}

/// What the standing robot's odometry says.
#[derive(Clone, Copy)]
enum Odom {
    /// At the origin.
    Origin,
    /// x = NaN.
    Nan,
    /// Nothing.
    Silent,
}

/// What its lidar sends.
#[derive(Clone, Copy)]
enum Scan {
    /// A clear 360-beam scan.
    Clear,
    /// The same and four bytes under its type name, which do not decode.
    ClearAndJunk,
    /// 300 ranges for a 360-beam geometry.
    Short,
    /// Nothing.
    Silent,
}

/// A robot standing at the origin: odometry at 50 Hz, a scan at 10 Hz and the goal 3 m
/// ahead every 0.3 s, each when due and as asked.
struct Standing {
    next: [Instant; 3],
}

impl Standing {
    fn new() -> Self {
        Self {
            next: [Instant::now(); 3],
        }
    }

    fn due(&mut self, k: usize, every_ms: u64) -> bool {
        let now = Instant::now();
        let due = now >= self.next[k];
        if due {
            self.next[k] = now + Duration::from_millis(every_ms);
        }
        due
    }

    fn feed(&mut self, b: &Bus, odom: Odom, scan: Scan, goal: bool) {
        if self.due(0, 20) {
            match odom {
                Odom::Origin => b.odom(0.0, 0.0, 0.0),
                Odom::Nan => b.odom(f64::NAN, 0.0, 0.0),
                Odom::Silent => {}
            }
        }
        if self.due(1, 100) {
            let clear = || scan_msg(360, -std::f64::consts::PI, CLEAR);
            match scan {
                Scan::Clear => b.scan(clear()),
                Scan::ClearAndJunk => {
                    b.scan(clear());
                    b.not_a_scan();
                }
                Scan::Short => {
                    let mut s = clear();
                    s.ranges.truncate(300);
                    b.scan(s);
                }
                Scan::Silent => {}
            }
        }
        if goal && self.due(2, 300) {
            b.goal(3.0, 0.0, 0.0, "odom");
        }
    }
}

#[test]
fn stale_input_brakes_the_robot_and_says_why_once_per_episode() {
    let domain = 63;
    let mut node = NodeProcess::start(domain, "stale", &[]);
    let mut bus = Bus::new(domain, "/cmd_vel");
    let mut robot = Standing::new();
    let driving =
        |b: &Bus| b.last_status == Some(0) && b.last_cmd.is_some_and(|c| c.0.linear.x > 0.0);
    // The status, the Twist and the text come on three topics: wait for all three.
    let braked = |code: i32| {
        move |b: &Bus| {
            b.last_status == Some(code)
                && b.last_cmd.is_some_and(|c| c.0.linear.x == 0.0)
                && b.last_text
                    .as_deref()
                    .is_some_and(|t| t.starts_with("braking"))
        }
    };
    let within = Duration::from_secs(3);

    // Undecodable messages beside the scans: skipped, counted, logged once.
    assert!(
        wait_for(
            &mut bus,
            Duration::from_secs(20),
            |b| robot.feed(b, Odom::Origin, Scan::ClearAndJunk, true),
            driving
        ),
        "never drove: {:?}\n{}",
        bus.last_text,
        node.stderr()
    );

    // Scans stop.
    let stopped = Instant::now();
    assert!(wait_for(
        &mut bus,
        within,
        |b| robot.feed(b, Odom::Origin, Scan::Silent, false),
        braked(code::SCAN_STALE)
    ));
    let after = stopped.elapsed().as_secs_f64();
    assert!(
        (0.4..1.2).contains(&after),
        "braked {after} s after the scans stopped (timeout 0.5 s)"
    );
    assert!(
        bus.last_text
            .as_deref()
            .is_some_and(|t| t.contains("no scan for")),
        "{:?}",
        bus.last_text
    );
    // Still braked a while later, still one log line.
    std::thread::sleep(Duration::from_millis(300));

    // Scans back: driving again.
    assert!(wait_for(
        &mut bus,
        within,
        |b| robot.feed(b, Odom::Origin, Scan::Clear, false),
        driving
    ));

    // Odometry stops.
    let stopped = Instant::now();
    assert!(wait_for(
        &mut bus,
        within,
        |b| robot.feed(b, Odom::Silent, Scan::Clear, false),
        braked(code::ODOM_STALE)
    ));
    let after = stopped.elapsed().as_secs_f64();
    assert!(
        (0.15..0.9).contains(&after),
        "braked {after} s after odometry stopped (timeout 0.2 s)"
    );

    // Odometry back, then NaN odometry for a second: braked at once, logged once.
    assert!(wait_for(
        &mut bus,
        within,
        |b| robot.feed(b, Odom::Origin, Scan::Clear, false),
        driving
    ));
    let t0 = Instant::now();
    assert!(wait_for(
        &mut bus,
        within,
        |b| robot.feed(b, Odom::Nan, Scan::Clear, false),
        braked(code::INVALID_ODOM)
    ));
    while t0.elapsed() < Duration::from_secs(1) {
        robot.feed(&bus, Odom::Nan, Scan::Clear, false);
        std::thread::sleep(Duration::from_millis(5));
    }
    bus.poll();
    assert_eq!(bus.last_status, Some(code::INVALID_ODOM));

    // Valid odometry: driving again.
    assert!(wait_for(
        &mut bus,
        within,
        |b| robot.feed(b, Odom::Origin, Scan::Clear, false),
        driving
    ));

    // A malformed scan.
    assert!(wait_for(
        &mut bus,
        within,
        |b| robot.feed(b, Odom::Origin, Scan::Short, false),
        braked(code::INVALID_SCAN)
    ));
    assert!(
        bus.last_text
            .as_deref()
            .is_some_and(|t| t.contains("300 values")),
        "{:?}",
        bus.last_text
    );

    assert!(node.running(), "bad input never ends the node");
    let (stat, log) = node.stop(Duration::from_secs(5));
    assert!(stat.is_some_and(|s| s.success()), "{stat:?}\n{log}");
    let count = |s: &str| log.matches(s).count();
    assert_eq!(count("braking: no scan for"), 1, "{log}");
    assert_eq!(count("undecodable message on /scan"), 1, "{log}");
    assert!(
        log.contains(" undecodable messages)") && !log.contains(" 0 undecodable messages)"),
        "{log}"
    );
    assert_eq!(count("braking: no odometry for"), 1, "{log}");
    assert_eq!(
        count("braking: invalid odometry: Odometry.pose.pose.position.x = NaN"),
        1,
        "{log}"
    );
    assert_eq!(
        count("braking: invalid scan: LaserScan.ranges has 300 values"),
        1,
        "{log}"
    );
    // After no goal, no scan, no odometry and the invalid odometry.
    assert_eq!(count("driving again after"), 4, "{log}");
}

#[test]
fn sigterm_stops_the_node_cleanly_with_a_zero_twist_on_the_remapped_topic() {
    let domain = 64;
    let mut node = NodeProcess::start(domain, "stop", &["--cmd-vel-topic", "/commands/velocity"]);
    let pid = node.pid();
    let mut bus = Bus::new(domain, "/commands/velocity");
    let mut n = 0u32;
    assert!(
        wait_for(
            &mut bus,
            Duration::from_secs(20),
            |b| {
                n += 1;
                b.odom(0.0, 0.0, 0.0);
                if n.is_multiple_of(5) {
                    b.scan(scan_msg(360, -std::f64::consts::PI, CLEAR));
                }
                if n.is_multiple_of(30) {
                    b.goal(3.0, 0.0, 0.0, "");
                }
            },
            |b| b.last_cmd.is_some_and(|c| c.0.linear.x > 0.0)
        ),
        "never drove on /commands/velocity: {:?}\n{}",
        bus.last_text,
        node.stderr()
    );
    // SIGTERM; the test goes on listening while the node winds down (a reader may drop
    // the samples of a writer whose participant has left).
    let sent = Instant::now();
    node.terminate();
    while node.running() && sent.elapsed() < Duration::from_secs(5) {
        bus.poll();
        std::thread::sleep(Duration::from_millis(5));
    }
    bus.poll();
    let took = sent.elapsed();
    let (stat, log) = node.stop(Duration::from_secs(5));
    assert!(
        stat.is_some_and(|s| s.success()),
        "exit 0 after SIGTERM: {stat:?}\n{log}"
    );
    assert!(took < Duration::from_secs(2), "stopped in {took:?}");
    // The last command it sent is a stop.
    let last = bus.last_cmd.expect("commands").0;
    assert_eq!((last.linear.x, last.angular.z), (0.0, 0.0), "{log}");
    assert!(log.contains("stopped:") && log.contains("ticks"), "{log}");
    // SAFETY: probing a pid with signal 0.
    let alive = unsafe { libc::kill(pid as libc::pid_t, 0) } == 0;
    assert!(!alive, "pid {pid} is gone");
}
