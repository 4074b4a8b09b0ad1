#![allow(missing_docs)]
//! The navigator step while escaping, on the inputs of a real escape episode (the U-shaped
//! trap, in the closed loop with the Kobuki plant and the simulated lidar), against the plain
//! step on exactly the same inputs, measured in the same run; one full replan; and the
//! escape map's share of a step, each new scan of the episode mapped.

use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use models::scenario::Scenario;
use navigator::geometry::{Planar, Pose2, pose2};
use navigator::{Navigator, Params, Status};
use tuner::sim::Beams;
use tuner::sim::{SimOptions, scenario_params};
use tuner::{Control, Inputs, Stepper, simulate};

/// One recorded step's inputs.
type Input = (Pose2, Pose2, Vec<f64>, f64);

/// Drives a navigator, records every input, and keeps a copy of the navigator as it was
/// just before the first escaping step.
struct Recorder {
    nav: Navigator,
    inputs: Vec<Input>,
    statuses: Vec<Status>,
    before_escape: Option<(usize, Navigator)>,
}

impl Stepper for Recorder {
    fn beams(&self) -> Beams {
        let l = &self.nav.params().lidar;
        Beams {
            count: (std::f64::consts::TAU / l.angle_increment_rad).round() as usize,
            angle_min_rad: l.angle_min_rad,
            angle_increment_rad: l.angle_increment_rad,
        }
    }

    fn reset(&mut self) -> Result<(), String> {
        self.nav.reset();
        Ok(())
    }

    fn step(&mut self, _t_s: f64, inputs: Inputs<'_>) -> Result<Control, String> {
        let (odom, goal, ranges, h_s) = (inputs.odom, inputs.goal, inputs.ranges, inputs.h_s);
        let (o, g) = (pose2(odom.0, odom.1, odom.2), pose2(goal.0, goal.1, goal.2));
        let copy = self.before_escape.is_none().then(|| self.nav.clone());
        let out = self.nav.step(o, g, ranges, h_s);
        if let Some(c) = copy.filter(|_| out.status == Status::Escaping) {
            self.before_escape = Some((self.inputs.len(), c));
        }
        self.inputs.push((o, g, ranges.to_vec(), h_s));
        self.statuses.push(out.status);
        Ok(navigator::interface::control(&self.nav, &out))
    }
}

/// Replays `episode` from `start`, restarting from a copy at its end; the time of `iters`
/// steps, copies excluded.
fn replay(start: &Navigator, episode: &[Input], iters: u64) -> Duration {
    let mut total = Duration::ZERO;
    let mut done = 0u64;
    while done < iters {
        let mut nav = start.clone();
        let n = episode.len().min((iters - done) as usize);
        let t0 = Instant::now();
        for (o, g, r, h) in &episode[..n] {
            black_box(nav.step(black_box(*o), *g, black_box(r), *h));
        }
        total += t0.elapsed();
        done += n as u64;
    }
    total
}

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/scenarios/hard/u-trap.toml");
    let scenario = Scenario::load(&path).unwrap();
    let params = scenario_params(&scenario, 360, None).unwrap();
    let mut rec = Recorder {
        nav: Navigator::new(params).unwrap(),
        inputs: Vec::new(),
        statuses: Vec::new(),
        before_escape: None,
    };
    simulate(&scenario, &mut rec, &SimOptions::default()).unwrap();
    let (at, start) = rec.before_escape.expect("the U-trap run escapes");
    let len = rec.statuses[at..]
        .iter()
        .take_while(|s| **s == Status::Escaping)
        .count();
    let episode = &rec.inputs[at..at + len];
    let grew = {
        let mut nav = start.clone();
        let mut n = 0;
        let mut marks = 0;
        for (o, g, r, h) in episode {
            nav.step(*o, *g, r, *h);
            let m = nav.escape().grid().map_or(0, |g| g.occupied_count());
            n += usize::from(m != marks);
            marks = m;
        }
        n
    };
    println!(
        "escape episode: {len} steps ({:.1} s); the map grew on {grew} of them",
        len as f64 * scenario.control_period_s
    );
    let mut plain_start = start.clone();
    plain_start
        .set_params(Params {
            escape: navigator::params::EscapeParams {
                enabled: false,
                ..params.escape
            },
            ..params
        })
        .unwrap();

    let mut g = c.benchmark_group("escape");
    g.bench_function("step_escaping", |b| {
        b.iter_custom(|iters| replay(&start, episode, iters))
    });
    g.bench_function("step_plain_same_inputs", |b| {
        b.iter_custom(|iters| replay(&plain_start, episode, iters))
    });
    // One full plan on the map as it is at the end of the episode.
    let mut end = start.clone();
    for (o, g, r, h) in episode {
        end.step(*o, *g, r, *h);
    }
    let grid = end.escape().grid().unwrap().clone();
    let (o, goal, _, _) = &episode[len - 1];
    g.bench_function("replan", |b| {
        let mut grid = grid.clone();
        b.iter(|| black_box(grid.plan(goal.position(), black_box(o.position()))))
    });
    // The episode's new scans (a held scan repeats the last ranges), each mapped where it
    // was taken onto the map as it was at the episode's start; the time per scan.
    let mut table = navigator::scan::BeamTable::default();
    table.update(360, &params.lidar);
    let scans: Vec<&Input> = episode
        .iter()
        .enumerate()
        .filter(|&(i, s)| i == 0 || s.2 != episode[i - 1].2)
        .map(|(_, s)| s)
        .collect();
    g.bench_function("map_scan", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            let mut done = 0u64;
            while done < iters {
                let mut escape = start.escape().clone();
                escape.flush();
                let n = scans.len().min((iters - done) as usize);
                let t0 = Instant::now();
                for (serial, (o, _, r, _)) in scans[..n].iter().enumerate() {
                    escape.map_scan(
                        black_box(r),
                        serial as u64,
                        &params.lidar,
                        &table,
                        *o,
                        navigator::escape::MapReach::of(&params.escape),
                    );
                    escape.flush();
                }
                total += t0.elapsed();
                done += n as u64;
            }
            total
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
