//! How the QP filter works in closed loop on the shipped BARN worlds: how often it passes
//! the command through, solves, or relaxes a safety row, and the wall time of the navigator
//! steps that solve (median, 90th percentile). Run with
//! `cargo run --release -p tuner --example filter_in_barn`.

use std::path::Path;
use std::time::Instant;

use models::lidar::{Lidar, LidarSpec};
use models::plant::Kobuki;
use models::raycast::RayCaster;
use models::scenario::Scenario;
use navigator::filter::FilterStatus;
use navigator::geometry::pose2;
use navigator::{Navigator, Params};

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/worlds/barn");
    let mut worlds: Vec<_> = std::fs::read_dir(&dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "world"))
        .collect();
    worlds.sort();
    let mut solve_us = Vec::new();
    let mut counts = [0usize; 5];
    for w in &worlds {
        let s = Scenario::load(w)?;
        let caster = RayCaster::new(&s.world);
        let mut lidar = Lidar::new(LidarSpec::rplidar_a2(360));
        let mut robot = Kobuki::new(Default::default(), s.start);
        let mut nav = Navigator::new(Params::with_beams(360))?;
        let h = s.control_period_s;
        for n in 0..(s.time_limit_s / h) as usize {
            let pose = (robot.pose.x, robot.pose.y, robot.pose.theta);
            if s.reached(pose) {
                break;
            }
            lidar.update(&caster, pose, n as f64 * h);
            let odom = pose2(robot.odom.x, robot.odom.y, robot.odom.theta);
            let t0 = Instant::now();
            let out = nav.step(odom, pose2(s.goal.0, s.goal.1, s.goal.2), lidar.ranges(), h);
            let us = t0.elapsed().as_secs_f64() * 1e6;
            counts[out.filter_status as usize] += 1;
            if matches!(
                out.filter_status,
                FilterStatus::Solved | FilterStatus::Relaxed
            ) {
                solve_us.push(us);
            }
            robot.advance([out.wheels.left_rad_s, out.wheels.right_rad_s], h);
        }
    }
    solve_us.sort_by(f64::total_cmp);
    let total: usize = counts.iter().sum();
    println!(
        "{} worlds, {total} steps: passed through {}, solved {}, safety relaxed {}, fallback {}",
        worlds.len(),
        counts[0],
        counts[1],
        counts[2],
        counts[3]
    );
    if !solve_us.is_empty() {
        println!(
            "steps with a solve: median {:.1} us, 90th percentile {:.1} us",
            solve_us[solve_us.len() / 2],
            solve_us[solve_us.len() * 9 / 10]
        );
    }
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
