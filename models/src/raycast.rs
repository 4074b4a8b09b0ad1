//! Ray casting against a [`World`].
//!
//! Circles are kept as circles; polygons and boxes become their edges.
//!
//! * Single rays, [`RayCaster::cast`]: a uniform-grid spatial index. Each cell lists the
//!   shapes whose bounding box overlaps it; a ray walks the cells it crosses in order
//!   (Amanatides & Woo) and stops once the nearest hit lies within the cells walked.
//! * Whole scans, [`RayCaster::scan`]: an angular sweep, the index turned around. Each shape
//!   within range is projected once onto the scan's angles, which gives the few beams it
//!   can cover; only those beams are tested against it, exactly. A scan costs one
//!   projection per shape plus one exact test per (beam, shape it covers), instead of a
//!   walk through the grid per beam.
//!
//! Both give the answer of testing every beam against every shape
//! ([`RayCaster::cast_brute`]), which the tests check.

use crate::world::{Shape, World};

/// A world prepared for fast ray casts.
#[derive(Clone, Debug)]
pub struct RayCaster {
    circles: Vec<(f64, f64, f64)>,
    segments: Vec<(f64, f64, f64, f64)>,
    x0: f64,
    y0: f64,
    cell_m: f64,
    nx: usize,
    ny: usize,
    /// Per cell, the start of its list in `items`; `nx·ny + 1` entries.
    offsets: Vec<u32>,
    /// Shape ids: circles first, then segments offset by `circles.len()`.
    items: Vec<u32>,
}

/// Distance along a unit ray (ox, oy) + t·(dx, dy) to a circle, if hit at t ≥ 0.
#[inline]
fn hit_circle(ox: f64, oy: f64, dx: f64, dy: f64, c: (f64, f64, f64)) -> f64 {
    let (px, py) = (ox - c.0, oy - c.1);
    let b = px * dx + py * dy;
    let cc = px * px + py * py - c.2 * c.2;
    if b > 0.0 && cc > 0.0 {
        return f64::INFINITY; // outside, and pointing away
    }
    let disc = b * b - cc;
    if disc < 0.0 {
        return f64::INFINITY;
    }
    let s = disc.sqrt();
    let t = -b - s;
    if t >= 0.0 {
        t
    } else if -b + s >= 0.0 {
        -b + s // the origin is inside: the far wall
    } else {
        f64::INFINITY
    }
}

/// Distance along a unit ray to a segment (ax, ay)–(bx, by), if hit at t ≥ 0.
#[inline]
fn hit_segment(ox: f64, oy: f64, dx: f64, dy: f64, s: (f64, f64, f64, f64)) -> f64 {
    let (ex, ey) = (s.2 - s.0, s.3 - s.1);
    let denom = dx * ey - dy * ex;
    if denom.abs() < 1e-15 {
        return f64::INFINITY;
    }
    let (wx, wy) = (s.0 - ox, s.1 - oy);
    let t = (wx * ey - wy * ex) / denom;
    let u = (wx * dy - wy * dx) / denom;
    if t >= 0.0 && (0.0..=1.0).contains(&u) {
        t
    } else {
        f64::INFINITY
    }
}

/// atan2(y, x) within 2e-5 rad (a minimax polynomial on [0, 1] and octant folding). The
/// sweep pads every interval by a whole beam, so this error never drops a beam.
#[inline]
fn fast_atan2(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    let (num, den, swap) = if ay > ax {
        (ax, ay, true)
    } else {
        (ay, ax, false)
    };
    if den == 0.0 {
        return 0.0;
    }
    let t = num / den;
    let t2 = t * t;
    let mut a = t
        * (0.999_866_0
            + t2 * (-0.330_299_5 + t2 * (0.180_141_0 + t2 * (-0.085_133_0 + t2 * 0.020_835_1))));
    if swap {
        a = std::f64::consts::FRAC_PI_2 - a;
    }
    if x < 0.0 {
        a = std::f64::consts::PI - a;
    }
    if y < 0.0 { -a } else { a }
}

/// An upper bound of asin(x) for x in [0, 1], tight for small x.
#[inline]
fn fast_asin_upper(x: f64) -> f64 {
    if x < 0.5 {
        // x + x³/6 + 3x⁵/40 + 5x⁷/112 + (rest ≤ 1.2e-3 at 0.5), padded.
        let x2 = x * x;
        x * (1.0 + x2 * (1.0 / 6.0 + x2 * (3.0 / 40.0 + x2 * (5.0 / 112.0 + x2 * 0.1)))) + 1e-9
    } else {
        x.min(1.0).asin()
    }
}

/// The beams of a scan: angles `a0 + i·inc`, i < n; `full` when they close the circle.
struct Fan {
    a0: f64,
    inc: f64,
    n: usize,
    full: bool,
}

impl Fan {
    /// Tests `hit` on every beam whose angle lies in [lo, hi] (hi − lo < 2π), keeping the
    /// nearest hit per beam. The interval is widened by 1e-4 rad, more than the angle
    /// approximations' error, so a beam is never missed; extra beams only cost a test.
    #[inline]
    fn visit(&self, lo: f64, hi: f64, out: &mut [f64], hit: impl Fn(usize) -> f64) {
        self.range(lo, hi, out, &hit);
        if !self.full {
            // A fan's angles are taken near its middle; an interval that crosses the
            // opposite direction also covers the fan's other end.
            self.range(
                lo - std::f64::consts::TAU,
                hi - std::f64::consts::TAU,
                out,
                &hit,
            );
            self.range(
                lo + std::f64::consts::TAU,
                hi + std::f64::consts::TAU,
                out,
                &hit,
            );
        }
    }

    #[inline]
    fn range(&self, lo: f64, hi: f64, out: &mut [f64], hit: &impl Fn(usize) -> f64) {
        let n = self.n as i64;
        let first = ((lo - 1e-4 - self.a0) / self.inc).floor() as i64;
        let last = ((hi + 1e-4 - self.a0) / self.inc).ceil() as i64;
        let mut visit = |i: usize| {
            let t = hit(i);
            if t < out[i] {
                out[i] = t;
            }
        };
        if self.full {
            let count = (last - first).min(n - 1) + 1;
            let mut i = first.rem_euclid(n) as usize;
            for _ in 0..count {
                visit(i);
                i += 1;
                if i == self.n {
                    i = 0;
                }
            }
        } else {
            for i in first.max(0)..=last.min(n - 1) {
                visit(i as usize);
            }
        }
    }
}

/// Squared distance from (x, y) to a segment (ax, ay, bx, by).
fn segment_distance_sq(s: (f64, f64, f64, f64), x: f64, y: f64) -> f64 {
    let (px, py) = crate::world::segment_nearest((s.0, s.1), (s.2, s.3), x, y);
    (x - px) * (x - px) + (y - py) * (y - py)
}

impl RayCaster {
    /// Indexes `world` with cells of about `cell_m` metres (enlarged for huge worlds).
    pub fn new(world: &World, cell_m: f64) -> Self {
        let mut circles = Vec::new();
        let mut segments = Vec::new();
        for s in &world.shapes {
            match s {
                Shape::Circle { x, y, r } => circles.push((*x, *y, *r)),
                Shape::Segment(a, b) => segments.push((a.0, a.1, b.0, b.1)),
                Shape::Polygon(p) => {
                    for i in 0..p.len() {
                        let (a, b) = (p[i], p[(i + 1) % p.len()]);
                        segments.push((a.0, a.1, b.0, b.1));
                    }
                }
            }
        }
        let (bx0, by0, bx1, by1) = world.bounds().unwrap_or((0.0, 0.0, 1.0, 1.0));
        let (w, h) = ((bx1 - bx0).max(1e-6), (by1 - by0).max(1e-6));
        let mut cell_m = cell_m.max(1e-3);
        while (w / cell_m) * (h / cell_m) > 1.0e6 {
            cell_m *= 2.0;
        }
        let nx = (w / cell_m).ceil() as usize + 1;
        let ny = (h / cell_m).ceil() as usize + 1;
        let boxes: Vec<(f64, f64, f64, f64)> = circles
            .iter()
            .map(|&(x, y, r)| (x - r, y - r, x + r, y + r))
            .chain(
                segments
                    .iter()
                    .map(|&(ax, ay, bx, by)| (ax.min(bx), ay.min(by), ax.max(bx), ay.max(by))),
            )
            .collect();
        let cell_of =
            |v: f64, v0: f64, n: usize| (((v - v0) / cell_m).floor().max(0.0) as usize).min(n - 1);
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
        for (id, b) in boxes.iter().enumerate() {
            for cy in cell_of(b.1, by0, ny)..=cell_of(b.3, by0, ny) {
                for cx in cell_of(b.0, bx0, nx)..=cell_of(b.2, bx0, nx) {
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
            circles,
            segments,
            x0: bx0,
            y0: by0,
            cell_m,
            nx,
            ny,
            offsets,
            items,
        }
    }

    /// The number of primitive shapes (circles and segments).
    pub fn primitives(&self) -> usize {
        self.circles.len() + self.segments.len()
    }

    #[inline]
    fn hit(&self, id: u32, ox: f64, oy: f64, dx: f64, dy: f64) -> f64 {
        let id = id as usize;
        if id < self.circles.len() {
            hit_circle(ox, oy, dx, dy, self.circles[id])
        } else {
            hit_segment(ox, oy, dx, dy, self.segments[id - self.circles.len()])
        }
    }

    /// Distance [m] from (ox, oy) along the direction `angle` [rad] to the first obstacle,
    /// or `+inf` when nothing lies within `max_m`.
    pub fn cast(&self, ox: f64, oy: f64, angle: f64, max_m: f64) -> f64 {
        let (dy, dx) = angle.sin_cos();
        self.cast_dir(ox, oy, dx, dy, max_m)
    }

    /// As [`RayCaster::cast`], with a unit direction (dx, dy).
    pub fn cast_dir(&self, ox: f64, oy: f64, dx: f64, dy: f64, max_m: f64) -> f64 {
        if self.items.is_empty() {
            return f64::INFINITY;
        }
        let c = self.cell_m;
        let (gx1, gy1) = (self.x0 + self.nx as f64 * c, self.y0 + self.ny as f64 * c);
        // Clip the ray to the grid's box.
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
        let step_x: isize = if dx > 0.0 { 1 } else { -1 };
        let step_y: isize = if dy > 0.0 { 1 } else { -1 };
        let next = |cell: isize, step: isize, v0: f64, o: f64, d: f64| {
            if d.abs() < 1e-15 {
                f64::INFINITY
            } else {
                let edge = v0 + (cell + if step > 0 { 1 } else { 0 }) as f64 * c;
                (edge - o) / d
            }
        };
        let mut t_max_x = next(cx, step_x, self.x0, ox, dx);
        let mut t_max_y = next(cy, step_y, self.y0, oy, dy);
        let t_dx = if dx.abs() < 1e-15 {
            f64::INFINITY
        } else {
            c / dx.abs()
        };
        let t_dy = if dy.abs() < 1e-15 {
            f64::INFINITY
        } else {
            c / dy.abs()
        };
        let mut best = f64::INFINITY;
        loop {
            let cell = cy as usize * self.nx + cx as usize;
            let (a, b) = (self.offsets[cell] as usize, self.offsets[cell + 1] as usize);
            for &id in &self.items[a..b] {
                best = best.min(self.hit(id, ox, oy, dx, dy));
            }
            let t_exit = t_max_x.min(t_max_y);
            if best <= t_exit || t_exit > t1 {
                break;
            }
            if t_max_x < t_max_y {
                cx += step_x;
                t_max_x += t_dx;
                if cx < 0 || cx >= self.nx as isize {
                    break;
                }
            } else {
                cy += step_y;
                t_max_y += t_dy;
                if cy < 0 || cy >= self.ny as isize {
                    break;
                }
            }
        }
        if best <= max_m { best } else { f64::INFINITY }
    }

    /// A whole scan by the angular sweep (module docs). Beam `i` leaves the origin along
    /// `dirs[i]` (unit vectors, world frame), whose angles are `a0 + i·inc` [rad]; `out[i]`
    /// gets the distance to the first hit, or `+inf` beyond `max_m`.
    pub fn scan(
        &self,
        (ox, oy): (f64, f64),
        a0: f64,
        inc: f64,
        dirs: &[(f64, f64)],
        max_m: f64,
        out: &mut [f64],
    ) {
        let n = dirs.len().min(out.len());
        let out = &mut out[..n];
        out.fill(f64::INFINITY);
        if n == 0 {
            return;
        }
        let pi = std::f64::consts::PI;
        let tau = std::f64::consts::TAU;
        // Shape angles are taken within π of the fan's middle. The middle is wrapped into
        // (−π, π], so that one conditional turn brings any atan2 result there, and the fan's
        // first angle is turned by the same whole turns.
        let mid_raw = a0 + 0.5 * inc * (n as f64 - 1.0);
        let turns = tau * ((mid_raw + pi) / tau).floor();
        let mid = mid_raw - turns;
        let fan = Fan {
            a0: a0 - turns,
            inc,
            n,
            full: inc * n as f64 >= tau - 0.5 * inc,
        };
        let near = |a: f64, reference: f64| {
            let d = a - reference;
            if d > pi {
                a - tau
            } else if d <= -pi {
                a + tau
            } else {
                a
            }
        };
        for &c in &self.circles {
            let (px, py) = (c.0 - ox, c.1 - oy);
            let d2 = px * px + py * py;
            if d2 <= c.2 * c.2 {
                // Inside: every beam sees the far wall.
                fan.visit(mid - pi, mid + pi - 1e-9, out, |i| {
                    hit_circle(ox, oy, dirs[i].0, dirs[i].1, c)
                });
                continue;
            }
            let d = d2.sqrt();
            if d - c.2 > max_m {
                continue;
            }
            let phi = near(fast_atan2(py, px), mid);
            let w = fast_asin_upper(c.2 / d);
            fan.visit(phi - w, phi + w, out, |i| {
                hit_circle(ox, oy, dirs[i].0, dirs[i].1, c)
            });
        }
        for &s in &self.segments {
            if segment_distance_sq(s, ox, oy) > max_m * max_m {
                continue;
            }
            let a = near(fast_atan2(s.1 - oy, s.0 - ox), mid);
            let mut b = near(fast_atan2(s.3 - oy, s.2 - ox), a);
            if (b - a).abs() >= pi - 1e-9 {
                // The origin is (nearly) on the segment's line between its ends: all beams.
                b = a + tau - 1e-9;
            }
            let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
            fan.visit(lo, hi, out, |i| {
                hit_segment(ox, oy, dirs[i].0, dirs[i].1, s)
            });
        }
        for v in out.iter_mut() {
            if *v > max_m {
                *v = f64::INFINITY;
            }
        }
    }

    /// The same answer as [`RayCaster::cast`] by testing every shape: the baseline.
    pub fn cast_brute(&self, ox: f64, oy: f64, angle: f64, max_m: f64) -> f64 {
        let (dy, dx) = angle.sin_cos();
        let best = (0..self.primitives() as u32)
            .map(|id| self.hit(id, ox, oy, dx, dy))
            .fold(f64::INFINITY, f64::min);
        if best <= max_m { best } else { f64::INFINITY }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_world(rng: &mut ChaCha8Rng) -> World {
        let mut shapes = Vec::new();
        for _ in 0..rng.gen_range(1..60) {
            let (x, y) = (rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0));
            shapes.push(match rng.gen_range(0..3) {
                0 => Shape::Circle {
                    x,
                    y,
                    r: rng.gen_range(0.05..0.8),
                },
                1 => Shape::Segment(
                    (x, y),
                    (x + rng.gen_range(-2.0..2.0), y + rng.gen_range(-2.0..2.0)),
                ),
                _ => Shape::Polygon(crate::world::box_corners(
                    x,
                    y,
                    rng.gen_range(-3.0..3.0),
                    rng.gen_range(0.1..1.5),
                    rng.gen_range(0.1..1.5),
                )),
            });
        }
        World {
            name: "random".into(),
            shapes,
        }
    }

    #[test]
    fn grid_cast_equals_brute_force_on_random_worlds() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..200 {
            let w = random_world(&mut rng);
            let rc = RayCaster::new(&w, rng.gen_range(0.1..1.0));
            for _ in 0..200 {
                let (ox, oy) = (rng.gen_range(-8.0..8.0), rng.gen_range(-8.0..8.0));
                let a = rng.gen_range(-4.0..4.0);
                let max = rng.gen_range(0.5..15.0);
                let (g, b) = (rc.cast(ox, oy, a, max), rc.cast_brute(ox, oy, a, max));
                assert!(g == b || (g - b).abs() < 1e-9, "grid {g} vs brute {b}");
            }
        }
    }

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn sweep_scan_equals_brute_force_on_random_worlds() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for case in 0..300 {
            let w = random_world(&mut rng);
            let rc = RayCaster::new(&w, 0.3);
            let n = [4usize, 90, 360, 720][case % 4];
            // Full circles and partial fans.
            let span = if case % 3 == 0 {
                std::f64::consts::TAU
            } else {
                rng.gen_range(0.5..6.0)
            };
            let inc = span / n as f64;
            let a0 = rng.gen_range(-7.0..7.0);
            let (ox, oy) = (rng.gen_range(-7.0..7.0), rng.gen_range(-7.0..7.0));
            let dirs: Vec<(f64, f64)> = (0..n)
                .map(|i| {
                    let (s, c) = (a0 + i as f64 * inc).sin_cos();
                    (c, s)
                })
                .collect();
            let max = rng.gen_range(1.0..15.0);
            let mut out = vec![0.0; n];
            rc.scan((ox, oy), a0, inc, &dirs, max, &mut out);
            for i in 0..n {
                let b = rc.cast_brute(ox, oy, a0 + i as f64 * inc, max);
                if !(out[i] == b || (out[i] - b).abs() < 1e-9) {
                    let a = a0 + i as f64 * inc;
                    let (dy, dx) = a.sin_cos();
                    for id in 0..rc.primitives() as u32 {
                        let t = rc.hit(id, ox, oy, dx, dy);
                        if (t - b).abs() < 1e-12 {
                            eprintln!(
                                "missed primitive {id} (circles {}): {:?} {:?} origin ({ox}, {oy}) a0 {a0} inc {inc} n {n}",
                                rc.circles.len(),
                                rc.circles.get(id as usize),
                                rc.segments
                                    .get(id as usize - rc.circles.len().min(id as usize))
                            );
                        }
                    }
                }
                assert!(
                    out[i] == b || (out[i] - b).abs() < 1e-9,
                    "case {case} beam {i}: sweep {} vs brute {b}",
                    out[i]
                );
            }
        }
    }

    #[test]
    fn fast_trig_bounds() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        for _ in 0..100_000 {
            let (y, x) = (rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0));
            assert!(
                (fast_atan2(y, x) - f64::atan2(y, x)).abs() < 2e-5,
                "{y} {x}"
            );
            let v: f64 = rng.gen_range(0.0..1.0);
            assert!(fast_asin_upper(v) >= v.asin());
        }
    }

    #[test]
    fn axis_aligned_rays_and_empty_worlds() {
        let w = World {
            name: "w".into(),
            shapes: vec![Shape::Circle {
                x: 2.0,
                y: 0.0,
                r: 0.5,
            }],
        };
        let rc = RayCaster::new(&w, 0.3);
        assert!((rc.cast(0.0, 0.0, 0.0, 12.0) - 1.5).abs() < 1e-12);
        assert_eq!(rc.cast(0.0, 0.0, std::f64::consts::PI, 12.0), f64::INFINITY);
        assert_eq!(
            rc.cast(0.0, 0.0, 0.0, 1.0),
            f64::INFINITY,
            "beyond max range"
        );
        let empty = RayCaster::new(&World::default(), 0.3);
        assert_eq!(empty.cast(0.0, 0.0, 0.3, 12.0), f64::INFINITY);
    }
}
