#![allow(missing_docs)]
//! One navigator step with 360 beams and a few obstacles, against a bare loop doing the
//! scan arithmetic alone (the baseline, measured in the same run).

use std::f64::consts::PI;
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use navigator::geometry::Pose2;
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
    let goal = Pose2::new(6.0, 1.0, 0.3);
    let mut g = c.benchmark_group("navigator");
    g.bench_function("step_360_beams", |b| {
        let mut t = 0.0f64;
        b.iter(|| {
            t += 1e-3;
            let pose = Pose2::new(0.1 * t.sin(), 0.0, 0.01);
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
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
