#![allow(missing_docs)]
//! One navigator step with 360 beams and a few obstacles (with and without the QP filter),
//! against a bare loop doing the scan arithmetic alone (the baseline, measured in the same
//! run); and the QP filter alone: an active solve and the fast path.

use std::f64::consts::PI;
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use navigator::filter::{FilterStatus, Request, SafetyFilter};
use navigator::geometry::Pose2;
use navigator::geometry::{Point2, pose2};
use navigator::polar::Twist;
use navigator::scan::Obstacle;
use navigator::{Navigator, Params};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A seeded scan: three posts and a wall segment, the rest no return.
fn scene(n: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut r = vec![f64::INFINITY; n];
    for _ in 0..3 {
        let c = rng.gen_range(0..n - 8);
        let d = rng.gen_range(0.4..1.5);
        for k in 0..6 {
            r[c + k] = d + 0.01 * k as f64;
        }
    }
    for (k, v) in r.iter_mut().enumerate().skip(n / 2 - 30).take(60) {
        let a = -PI + k as f64 * 2.0 * PI / n as f64;
        *v = 2.0 / a.cos().abs().max(0.3);
    }
    r
}

fn bench(c: &mut Criterion) {
    let n = 360;
    let ranges = scene(n);
    let mut nav = Navigator::new(Params::with_beams(n)).unwrap();
    let goal = pose2(6.0, 1.0, 0.3);
    let mut g = c.benchmark_group("navigator");
    g.bench_function("step_360_beams", |b| {
        let mut t = 0.0f64;
        b.iter(|| {
            t += 1e-3;
            let pose = pose2(0.1 * t.sin(), 0.0, 0.01);
            black_box(nav.step(black_box(pose), goal, black_box(&ranges), 0.05))
        })
    });
    // Baseline: the per-beam arithmetic only (validity, point, squared distance, minimum).
    let dirs: Vec<(f64, f64)> = (0..n)
        .map(|i| (-PI + i as f64 * 2.0 * PI / n as f64).sin_cos())
        .collect();
    g.bench_function("bare_scan_loop_360_beams", |b| {
        b.iter(|| {
            let mut best = f64::INFINITY;
            let mut sx = 0.0;
            for (&r, &(s, c)) in black_box(&ranges).iter().zip(&dirs) {
                if r.is_finite() && (0.15..=12.0).contains(&r) {
                    let (x, y) = (r * c, r * s);
                    let d2 = x * x + y * y;
                    best = best.min(d2);
                    sx += x;
                }
            }
            black_box((best.sqrt(), sx))
        })
    });
    // From rest every step: the acceleration limits bind, so the filter solves its QP.
    let mut from_rest = Navigator::new(Params::with_beams(n)).unwrap();
    g.bench_function("step_360_beams_active_filter", |b| {
        b.iter(|| {
            from_rest.reset();
            let out = from_rest.step(
                black_box(pose2(0.0, 0.0, 0.01)),
                goal,
                black_box(&ranges),
                0.05,
            );
            debug_assert_ne!(out.filter_status, FilterStatus::PassThrough);
            black_box(out)
        })
    });
    let mut off = Params::with_beams(n);
    off.filter_enabled = false;
    let mut bare = Navigator::new(off).unwrap();
    g.bench_function("step_360_beams_filter_off", |b| {
        let mut t = 0.0f64;
        b.iter(|| {
            t += 1e-3;
            let pose = pose2(0.1 * t.sin(), 0.0, 0.01);
            black_box(bare.step(black_box(pose), goal, black_box(&ranges), 0.05))
        })
    });
    g.finish();

    // The QP filter alone: an active solve (the desired command breaks the wheel and
    // acceleration limits, three obstacles give safety rows) and the fast path.
    let mut f = g_filter();
    let robot = navigator::params::Robot::default();
    let limits = navigator::params::Limits::default();
    let fp = navigator::params::FilterParams::default();
    let obstacles: Vec<Obstacle> = [(0.6, 0.3), (0.9, -0.4), (-0.5, 0.8)]
        .iter()
        .map(|&(x, y)| Obstacle::at(Point2::new(x, y), Pose2::default(), fp.lookahead_m))
        .collect();
    let prev = Twist::new(0.3, 0.2);
    let mut g = c.benchmark_group("filter");
    let mut k = 0u64;
    let post = |x: f64| {
        vec![Obstacle::at(
            Point2::new(x, 0.0),
            Pose2::default(),
            fp.lookahead_m,
        )]
    };
    // Each case: its obstacles, the previous command, the desired one (perturbed by k so
    // that nothing is cached) and the statuses it must give.
    // - active_solve: the desired command breaks the wheel and acceleration limits;
    // - a post straight ahead, 0.6 m/s wanted straight on: 0.4 m ahead from 0.5 m/s the
    //   safety row cannot hold within the acceleration limits, so it gives way (Clarabel,
    //   with the slack); 0.6 m ahead from 0.3 m/s it binds (v ≤ 0.32 m/s) within the
    //   acceleration limits (0.275–0.325 m/s), so the rows admit a command together (the
    //   enumeration).
    let any_solve = &[
        FilterStatus::Solved,
        FilterStatus::Relaxed,
        FilterStatus::Fallback,
        FilterStatus::Disabled,
    ][..];
    for (name, obs, previous, desired, expect) in [
        (
            "active_solve",
            obstacles.clone(),
            prev,
            Twist::new(1.5, 3.0),
            any_solve,
        ),
        (
            "active_solve_safety_binding",
            post(0.4),
            Twist::new(0.5, 0.0),
            Twist::new(0.6, 0.0),
            &[FilterStatus::Solved, FilterStatus::Relaxed][..],
        ),
        (
            "active_solve_safety_binding_feasible",
            post(0.6),
            Twist::new(0.3, 0.0),
            Twist::new(0.6, 0.0),
            &[FilterStatus::Solved][..],
        ),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                k += 1;
                let desired =
                    Twist::new(desired.v_m_s + 1e-6 * (k % 7) as f64, desired.omega_rad_s);
                let r = f.filter(
                    &robot,
                    &limits,
                    &fp,
                    Request {
                        desired: black_box(desired),
                        previous,
                        h_s: 0.05,
                        pose: Pose2::default(),
                    },
                    &obs,
                );
                debug_assert!(expect.contains(&r.status), "{name}: {r:?}");
                black_box(r)
            })
        });
    }
    g.bench_function("fast_path", |b| {
        b.iter(|| {
            black_box(f.filter(
                &robot,
                &limits,
                &fp,
                Request {
                    desired: black_box(Twist::new(0.31, 0.2)),
                    previous: prev,
                    h_s: 0.05,
                    pose: Pose2::default(),
                },
                &[],
            ))
        })
    });
    g.finish();
}

fn g_filter() -> SafetyFilter {
    SafetyFilter::default()
}

criterion_group!(benches, bench);
criterion_main!(benches);
