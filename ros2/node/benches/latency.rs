//! End-to-end latency of `kobuki-navigator-node` over DDS on loopback, and its tick cost.
//!
//! `cargo bench -p ros2-node --bench latency` (the packaged FMU must exist).
//!
//! The bench is the robot: a unicycle driven by the node's Twist, odometry at 50 Hz, a clear
//! 360-beam scan at 10 Hz, the goal far ahead. Once the command is steady it publishes one
//! scan with a wall 0.45 m ahead, which the velocity filter's safety rows answer at once
//! with a lower speed (by at least limit.accel · h), and measures from that publication to
//! the first Twist that is slower by more than 1 mm/s.
//! Then clear scans again until the speed is back. The phase of the wall scan against the
//! node's timer is varied over the period, so the figures include the wait for the next tick
//! as a robot sees it. Runs at 20 Hz (the default) and at 200 Hz, in the same run: the
//! difference is the timer's share.

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::{Duration, Instant};

use common::{Bus, NodeProcess, scan_msg, wait_for};

fn wall(k: usize) -> f64 {
    let a = -std::f64::consts::PI + k as f64 * std::f64::consts::TAU / 360.0;
    if a.abs() < 40f64.to_radians() {
        0.45 / a.cos()
    } else {
        f64::INFINITY
    }
}

struct Sim {
    x: f64,
    y: f64,
    th: f64,
    last: Instant,
}

impl Sim {
    fn advance(&mut self, bus: &Bus) {
        let dt = self.last.elapsed().as_secs_f64();
        self.last = Instant::now();
        let (v, w) = bus
            .last_cmd
            .map_or((0.0, 0.0), |c| (c.0.linear.x, c.0.angular.z));
        self.x += v * dt * self.th.cos();
        self.y += v * dt * self.th.sin();
        self.th += w * dt;
    }
}

/// When the robot's next odometry, scan and goal are due.
struct Feeder {
    next_odom: Instant,
    next_scan: Instant,
    next_goal: Instant,
}

impl Default for Feeder {
    fn default() -> Self {
        let now = Instant::now();
        Self {
            next_odom: now,
            next_scan: now,
            next_goal: now,
        }
    }
}

impl Feeder {
    /// Advances the robot and publishes what is due; the goal too when `goal`.
    fn feed(&mut self, b: &Bus, sim: &mut Sim, goal: bool) {
        sim.advance(b);
        let now = Instant::now();
        if now >= self.next_odom {
            self.next_odom = now + Duration::from_millis(20);
            b.odom(sim.x, sim.y, sim.th);
        }
        if now >= self.next_scan {
            self.next_scan = now + Duration::from_millis(100);
            b.scan(scan_msg(360, -std::f64::consts::PI, |_| f64::INFINITY));
        }
        if goal && now >= self.next_goal {
            self.next_goal = now + Duration::from_millis(300);
            b.goal(50.0, 0.0, 0.0, "odom");
        }
    }
}

fn stats(xs: &mut [f64]) -> String {
    xs.sort_by(f64::total_cmp);
    let q = |p: f64| xs[((xs.len() - 1) as f64 * p).round() as usize];
    let mean = xs.iter().sum::<f64>() / xs.len() as f64;
    format!(
        "n {:3}  mean {:6.2} ms  median {:6.2} ms  p95 {:6.2} ms  max {:6.2} ms",
        xs.len(),
        mean * 1e3,
        q(0.5) * 1e3,
        q(0.95) * 1e3,
        q(1.0) * 1e3
    )
}

fn run(rate_hz: f64, domain: u16, trials: usize) -> (String, String) {
    let rate = format!("{rate_hz}");
    let mut node = NodeProcess::start(domain, "latency", &["--rate", &rate]);
    let mut bus = Bus::new(domain, "/cmd_vel");
    let mut sim = Sim {
        x: 0.0,
        y: 0.0,
        th: 0.0,
        last: Instant::now(),
    };
    let mut f = Feeder::default();
    let steady =
        |b: &Bus| b.last_status == Some(0) && b.last_cmd.is_some_and(|c| c.0.linear.x > 0.2);
    assert!(
        wait_for(
            &mut bus,
            Duration::from_secs(20),
            |b| f.feed(b, &mut sim, true),
            steady
        ),
        "the node never drove\n{}",
        node.stderr()
    );
    let period = 1.0 / rate_hz;
    let mut lat = Vec::new();
    for k in 0..trials {
        // Steady again, then wait a phase offset that walks over the tick period.
        assert!(wait_for(
            &mut bus,
            Duration::from_secs(5),
            |b| f.feed(b, &mut sim, false),
            steady
        ));
        let settle = Instant::now() + Duration::from_millis(300);
        while Instant::now() < settle {
            bus.poll();
            f.feed(&bus, &mut sim, false);
            std::thread::sleep(Duration::from_millis(2));
        }
        let phase = Duration::from_secs_f64(period * ((k * 7) % 10) as f64 / 10.0);
        std::thread::sleep(phase);
        bus.poll();
        let v0 = bus.last_cmd.map_or(0.0, |c| c.0.linear.x);
        bus.scan(scan_msg(360, -std::f64::consts::PI, wall));
        let sent = Instant::now();
        // The next regular scan is due a full scan period later.
        f.next_scan = sent + Duration::from_millis(100);
        let got = wait_for(
            &mut bus,
            Duration::from_secs(2),
            |b| sim.advance(b),
            |b| {
                b.last_cmd
                    .is_some_and(|c| c.1 > sent && c.0.linear.x < v0 - 1e-3)
            },
        );
        assert!(got, "no slower Twist after the wall scan (v0 {v0})");
        lat.push((bus.last_cmd.unwrap().1 - sent).as_secs_f64());
    }
    let (_, log) = node.stop(Duration::from_secs(5));
    let ticks = log
        .lines()
        .rev()
        .find(|l| l.contains("stopped:"))
        .unwrap_or("no statistics line")
        .to_string();
    (stats(&mut lat), ticks)
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` runs a short smoke test.
    let trials = if std::env::args().any(|a| a == "--bench") {
        40
    } else {
        3
    };
    for (rate, domain) in [(20.0, 71), (200.0, 72)] {
        let (lat, ticks) = run(rate, domain, trials);
        println!("scan published -> slower Twist received, node at {rate:5} Hz: {lat}");
        println!("    node's own figures: {ticks}");
    }
}
