#![allow(missing_docs)]
//! 360 beams in a BARN world: the lidar's angular-sweep scan against three baselines in the
//! same run: the sweep without its near-first culling (common/sweep_baseline.rs), one cast
//! per beam through a uniform-grid index (it lives here, beside its only use), and brute
//! force (every beam against every shape). All must give the same ranges, which the
//! benchmark checks before it measures.

use std::f64::consts::PI;
use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use models::lidar::{Beams, LidarSpec, scan_into};
use models::raycast::{
    RayCaster, fan_middle, fast_asin_upper, fast_atan2, near_angle, ray_circle, ray_segment,
    segment_distance_sq,
};
use models::scenario::BARN_START;
use models::world::World;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[path = "common/sweep_baseline.rs"]
mod sweep_baseline;

/// One ray against every shape.
fn brute(rc: &RayCaster, (ox, oy): (f64, f64), (dx, dy): (f64, f64), max_m: f64) -> f64 {
    let best = rc
        .circles()
        .iter()
        .map(|&c| ray_circle(ox, oy, dx, dy, c))
        .chain(
            rc.segments()
                .iter()
                .map(|&s| ray_segment(ox, oy, dx, dy, s)),
        )
        .fold(f64::INFINITY, f64::min);
    if best <= max_m { best } else { f64::INFINITY }
}

/// A uniform-grid index: each cell lists the shapes whose bounding box overlaps it; a ray
/// walks the cells it crosses in order (Amanatides & Woo) and stops once the nearest hit
/// lies within the cells walked.
struct GridIndex<'a> {
    rc: &'a RayCaster,
    x0: f64,
    y0: f64,
    cell_m: f64,
    nx: usize,
    ny: usize,
    /// Per cell, the start of its list in `items`; `nx·ny + 1` entries.
    offsets: Vec<u32>,
    /// Shape ids: circles first, then segments offset by the circle count.
    items: Vec<u32>,
}

impl<'a> GridIndex<'a> {
    fn new(rc: &'a RayCaster, cell_m: f64) -> Self {
        let boxes: Vec<(f64, f64, f64, f64)> = rc
            .circles()
            .iter()
            .map(|&(x, y, r)| (x - r, y - r, x + r, y + r))
            .chain(
                rc.segments()
                    .iter()
                    .map(|&(ax, ay, bx, by)| (ax.min(bx), ay.min(by), ax.max(bx), ay.max(by))),
            )
            .collect();
        let (x0, y0, x1, y1) = boxes.iter().fold(
            (
                f64::INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
            ),
            |a, b| (a.0.min(b.0), a.1.min(b.1), a.2.max(b.2), a.3.max(b.3)),
        );
        let nx = ((x1 - x0) / cell_m).ceil() as usize + 1;
        let ny = ((y1 - y0) / cell_m).ceil() as usize + 1;
        let cell =
            |v: f64, v0: f64, n: usize| (((v - v0) / cell_m).floor().max(0.0) as usize).min(n - 1);
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
        for (id, b) in boxes.iter().enumerate() {
            for cy in cell(b.1, y0, ny)..=cell(b.3, y0, ny) {
                for cx in cell(b.0, x0, nx)..=cell(b.2, x0, nx) {
                    lists[cy * nx + cx].push(id as u32);
                }
            }
        }
        let mut offsets = Vec::with_capacity(nx * ny + 1);
        let mut items = Vec::new();
        for l in &lists {
            offsets.push(items.len() as u32);
            items.extend_from_slice(l);
        }
        offsets.push(items.len() as u32);
        Self {
            rc,
            x0,
            y0,
            cell_m,
            nx,
            ny,
            offsets,
            items,
        }
    }

    fn hit(&self, id: u32, ox: f64, oy: f64, dx: f64, dy: f64) -> f64 {
        let (id, nc) = (id as usize, self.rc.circles().len());
        if id < nc {
            ray_circle(ox, oy, dx, dy, self.rc.circles()[id])
        } else {
            ray_segment(ox, oy, dx, dy, self.rc.segments()[id - nc])
        }
    }

    /// Distance from (ox, oy) along the unit direction (dx, dy) to the first hit, or inf
    /// beyond `max_m`.
    fn cast(&self, (ox, oy): (f64, f64), (dx, dy): (f64, f64), max_m: f64) -> f64 {
        let c = self.cell_m;
        let (gx1, gy1) = (self.x0 + self.nx as f64 * c, self.y0 + self.ny as f64 * c);
        let (mut t0, mut t1) = (0.0f64, max_m);
        for (o, d, lo, hi) in [(ox, dx, self.x0, gx1), (oy, dy, self.y0, gy1)] {
            if d.abs() < 1e-15 {
                if o < lo || o > hi {
                    return f64::INFINITY;
                }
            } else {
                let (a, b) = ((lo - o) / d, (hi - o) / d);
                t0 = t0.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
        }
        if t0 > t1 {
            return f64::INFINITY;
        }
        let (px, py) = (ox + t0 * dx, oy + t0 * dy);
        let mut cx = (((px - self.x0) / c).floor().max(0.0) as usize).min(self.nx - 1) as isize;
        let mut cy = (((py - self.y0) / c).floor().max(0.0) as usize).min(self.ny - 1) as isize;
        let (sx, sy): (isize, isize) =
            (if dx > 0.0 { 1 } else { -1 }, if dy > 0.0 { 1 } else { -1 });
        let next = |cell: isize, step: isize, v0: f64, o: f64, d: f64| {
            if d.abs() < 1e-15 {
                f64::INFINITY
            } else {
                (v0 + (cell + isize::from(step > 0)) as f64 * c - o) / d
            }
        };
        let (mut tx, mut ty) = (next(cx, sx, self.x0, ox, dx), next(cy, sy, self.y0, oy, dy));
        let span = |d: f64| {
            if d.abs() < 1e-15 {
                f64::INFINITY
            } else {
                c / d.abs()
            }
        };
        let (tdx, tdy) = (span(dx), span(dy));
        let mut best = f64::INFINITY;
        loop {
            let cell = cy as usize * self.nx + cx as usize;
            let (a, b) = (self.offsets[cell] as usize, self.offsets[cell + 1] as usize);
            for &id in &self.items[a..b] {
                best = best.min(self.hit(id, ox, oy, dx, dy));
            }
            let t_exit = tx.min(ty);
            if best <= t_exit || t_exit > t1 {
                break;
            }
            if tx < ty {
                cx += sx;
                tx += tdx;
                if cx < 0 || cx >= self.nx as isize {
                    break;
                }
            } else {
                cy += sy;
                ty += tdy;
                if cy < 0 || cy >= self.ny as isize {
                    break;
                }
            }
        }
        if best <= max_m { best } else { f64::INFINITY }
    }
}

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds/barn/world_10.world");
    let world = World::load(&path).unwrap();
    let caster = RayCaster::new(&world);
    let grid = GridIndex::new(&caster, 0.3);
    let spec = LidarSpec::rplidar_a2(360);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut out = vec![0.0; 360];
    let mut beams = Beams::new(&spec);
    // A pose inside the obstacle field, on the BARN start line.
    let pose = (BARN_START.0, BARN_START.1 + 2.0, BARN_START.2);
    let dirs: Vec<(f64, f64)> = (0..360)
        .map(|i| (pose.2 - PI + i as f64 * spec.angle_increment_rad).sin_cos())
        .map(|(s, c)| (c, s))
        .collect();
    for d in &dirs {
        let (g, b) = (
            grid.cast((pose.0, pose.1), *d, 12.0),
            brute(&caster, (pose.0, pose.1), *d, 12.0),
        );
        assert!(g == b || (g - b).abs() < 1e-9, "grid {g} vs brute {b}");
    }
    let mut g = c.benchmark_group(format!(
        "raycast_barn_world_10_{}_cylinders",
        world.shapes.len()
    ));
    g.bench_function("sweep_scan_360_beams", |b| {
        b.iter(|| {
            scan_into(
                &spec,
                &mut beams,
                &caster,
                black_box(pose),
                &mut out,
                &mut rng,
            )
        })
    });
    // The sweep with and without skipping what nearer hits hide (the same bits), from the
    // start pose above and from poses along the BARN path through the field.
    let a0 = pose.2 - PI;
    let inc = spec.angle_increment_rad;
    let path: Vec<(f64, f64)> = (0..10)
        .map(|k| (BARN_START.0, BARN_START.1 + k as f64))
        .collect();
    let mut base = vec![0.0; 360];
    for &o in std::iter::once(&(pose.0, pose.1)).chain(&path) {
        caster.scan(o, a0, inc, &dirs, 12.0, &mut out);
        sweep_baseline::scan(&caster, o, a0, inc, &dirs, 12.0, &mut base);
        assert!(
            out.iter()
                .zip(&base)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
    }
    g.bench_function("sweep_culled_360_beams", |b| {
        b.iter(|| caster.scan(black_box((pose.0, pose.1)), a0, inc, &dirs, 12.0, &mut out))
    });
    g.bench_function("sweep_baseline_360_beams", |b| {
        b.iter(|| {
            sweep_baseline::scan(
                &caster,
                black_box((pose.0, pose.1)),
                a0,
                inc,
                &dirs,
                12.0,
                &mut out,
            )
        })
    });
    g.bench_function("sweep_culled_360_beams_x10_poses_on_the_path", |b| {
        b.iter(|| {
            for &o in &path {
                caster.scan(black_box(o), a0, inc, &dirs, 12.0, &mut out);
            }
        })
    });
    g.bench_function("sweep_baseline_360_beams_x10_poses_on_the_path", |b| {
        b.iter(|| {
            for &o in &path {
                sweep_baseline::scan(&caster, black_box(o), a0, inc, &dirs, 12.0, &mut out);
            }
        })
    });
    g.bench_function("grid_cast_360_beams", |b| {
        b.iter(|| {
            for (r, d) in out.iter_mut().zip(&dirs) {
                *r = grid.cast(black_box((pose.0, pose.1)), *d, 12.0);
            }
            black_box(&out);
        })
    });
    g.bench_function("brute_force_360_beams", |b| {
        b.iter(|| {
            for (r, d) in out.iter_mut().zip(&dirs) {
                *r = brute(&caster, black_box((pose.0, pose.1)), *d, 12.0);
            }
            black_box(&out);
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
