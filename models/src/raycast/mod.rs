//! Ray casting against a [`World`].
//!
//! Circles are kept as circles; polygons and boxes become their edges.
//!
//! Whole scans, [`RayCaster::scan`], by an angular sweep: each shape within range is
//! projected once onto the scan's angles, which gives the few beams it can cover; only those
//! beams are tested against it, exactly ([`ray_circle`], [`ray_segment`]). It gives the
//! answer of testing every beam against every shape, which the tests check.
//!
//! The circles are visited nearest first, by the rings of a uniform grid of their centres
//! (3 m cells) around the origin. A cell whose circles could only reach beams that already
//! hold nearer hits (those of a circle that holds them all) is skipped whole, and a circle
//! tests only those of its beams that do not: in a dense field, most of the far ones are
//! skipped. Since each beam keeps its nearest hit, skipping changes nothing, bit for bit;
//! the order only decides how much is skipped. (The benchmark measures, in the same run, a
//! sweep without the culling (benches/common/sweep_baseline.rs, which the unit tests check
//! bit for bit against this one), and a uniform-grid index with one cast per beam.)

mod angles;
mod lanes;
mod ray;
#[cfg(test)]
mod tests;

use crate::circle_grid::CircleGrid;
use crate::world::{Shape, World};

use angles::{
    Fan, asin_upper_from_small, asin_upper_small_f32, ceil_floor_i32, fast_atan2_f32,
    near_angle_f32,
};
pub use angles::{fan_middle, fast_asin_upper, fast_atan2, near_angle};
use lanes::{CircleLanes, LANES, SPAN_CHUNK, Spans};
use ray::{keep_nearer, ray_circle_outside};
pub use ray::{ray_circle, ray_segment, segment_distance_sq};

/// The sweep without the near-first culling, which the unit tests compare with bit for bit
/// (the benchmark measures it beside this one).
#[cfg(test)]
#[path = "../../benches/common/sweep_baseline.rs"]
mod sweep_baseline;

/// A world prepared for fast ray casts: its circles (x, y, r) and segments
/// (ax, ay, bx, by) (m).
#[derive(Clone, Debug)]
pub struct RayCaster {
    circles: Vec<(f64, f64, f64)>,
    segments: Vec<(f64, f64, f64, f64)>,
    grid: CircleGrid,
    /// The grid's circles in single precision, for the sweep's spans.
    lanes: CircleLanes,
}

/// Side of the sweep's [`CircleGrid`] cells (m): a quarter of the RPLidar A2's 12 m range.
/// A cell's circles are tested together (their spans in whole vectors) or skipped together
/// (when nearer hits hide the circle that holds them all), so few, full cells cost less than
/// many sparse ones, while cells well inside the range keep the far rings out of the scan.
const SWEEP_CELL_M: f64 = 3.0;

/// The beams of a [`RayCaster::scan`], as its arguments give them.
#[derive(Clone, Copy)]
struct FanBeams<'a> {
    /// Where they start (m).
    origin: (f64, f64),
    /// The first beam's angle (rad).
    a0: f64,
    /// The angle between beams (rad).
    inc: f64,
    /// The unit directions, world frame.
    dirs: &'a [(f64, f64)],
    /// The longest range (m).
    max_m: f64,
}

impl RayCaster {
    /// The shapes of `world` as circles and segments (polygons become their edges).
    pub fn new(world: &World) -> Self {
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
        let grid = CircleGrid::new(&circles, SWEEP_CELL_M);
        Self {
            lanes: CircleLanes::new(&grid),
            grid,
            circles,
            segments,
        }
    }

    /// The circles (x, y, r) (m).
    pub fn circles(&self) -> &[(f64, f64, f64)] {
        &self.circles
    }

    /// The segments (ax, ay, bx, by) (m).
    pub fn segments(&self) -> &[(f64, f64, f64, f64)] {
        &self.segments
    }

    /// The number of primitive shapes (circles and segments).
    pub fn primitives(&self) -> usize {
        self.circles.len() + self.segments.len()
    }

    /// A whole scan by the angular sweep (module docs). Beam `i` leaves the origin along
    /// `dirs[i]` (unit vectors, world frame), whose angles are `a0 + i·inc` (rad); `out[i]`
    /// gets the distance to the first hit, or `+inf` beyond `max_m`. On an x86-64 CPU with
    /// AVX2 the same code runs compiled for AVX2, with the same answers bit for bit: it has
    /// the same IEEE operations in the same order (no fused multiply-adds).
    pub fn scan(
        &self,
        origin: (f64, f64),
        a0: f64,
        inc: f64,
        dirs: &[(f64, f64)],
        max_m: f64,
        out: &mut [f64],
    ) {
        let beams = FanBeams {
            origin,
            a0,
            inc,
            dirs,
            max_m,
        };
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.scan_avx2(&beams, out) };
        }
        self.scan_with::<false>(&beams, out);
    }

    /// [`RayCaster::scan`] compiled for AVX2: the same operations, so the same bits, four
    /// lanes wide; beam indices are rounded by the rounding instruction, to the same
    /// integers.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn scan_avx2(&self, beams: &FanBeams, out: &mut [f64]) {
        self.scan_with::<true>(beams, out);
    }

    #[inline(always)]
    fn scan_with<const ROUND: bool>(&self, beams: &FanBeams, out: &mut [f64]) {
        let FanBeams {
            origin: (ox, oy),
            a0,
            inc,
            dirs,
            max_m,
        } = *beams;
        let n = dirs.len().min(out.len());
        let out = &mut out[..n];
        out.fill(f64::INFINITY);
        if n == 0 {
            return;
        }
        let pi = std::f64::consts::PI;
        let tau = std::f64::consts::TAU;
        let (mid, turns) = fan_middle(a0, inc, n);
        let fan = Fan::<ROUND> {
            a0: a0 - turns,
            inv_inc: 1.0 / inc,
            n,
            full: inc * n as f64 >= tau - 0.5 * inc,
        };
        let near = near_angle;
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
                ray_segment(ox, oy, dirs[i].0, dirs[i].1, s)
            });
        }
        // The circles, nearest cells first: ring k of the grid holds the cells k cells
        // away from the origin's (Chebyshev), and no circle of ring k comes nearer than
        // (k − 1)·cell − r_max. A cell is skipped when every beam that a circle holding all
        // its circles could reach already holds a nearer hit (`Fan::hidden`), and a circle
        // when every beam it could reach does: that cannot change the scan,
        // since each beam keeps its nearest hit, so the scan is the same whatever is skipped.
        // The order only decides how much is.
        let g = &self.grid;
        if g.circles.is_empty() {
            return self.finish(out, max_m);
        }
        let (home, k_min, k_max) = g.rings_around(ox, oy);
        // The spans in single precision: the origin and the circles relative to the grid's
        // corner, and every circle grown by `pad`, which exceeds that precision's rounding
        // of positions, distances and radii (each below 2⁻²⁴ of the largest magnitude
        // involved, a few times over).
        let (gx, gy) = ((ox - g.x0) as f32, (oy - g.y0) as f32);
        let extent_m = g.nx.max(g.ny) as f64 * g.cell;
        let magnitude_m = (ox - g.x0).abs() + (oy - g.y0).abs() + extent_m + g.r_max;
        let pad = (1e-6 * magnitude_m) as f32;
        let mid32 = mid as f32;
        // The beam index of an angle a is (a − fan.a0)·inv_inc; the span is padded by 1e-4 rad
        // ([`Fan::range`]).
        let (beam_a0, beam_pad) = ((fan.a0 + 1e-4) as f32, (1e-4 - fan.a0) as f32);
        let inv_inc32 = fan.inv_inc as f32;
        let mut spans = Spans::default();
        for k in k_min..=k_max {
            if g.ring_floor_m(k) > max_m {
                break;
            }
            for (ix, iy) in g.ring(home, k) {
                let cs = g.cell(ix, iy);
                if cs.is_empty() {
                    continue;
                }
                if cs.len() > 1 {
                    let (bx, by, reach) = self.lanes.bounds(g, ix, iy);
                    let (qx, qy) = (bx - ox, by - oy);
                    let dc = (qx * qx + qy * qy).sqrt();
                    if dc > reach * 1.001 + 1e-9 {
                        let phi = near(fast_atan2(qy, qx), mid);
                        let w = fast_asin_upper(reach / dc);
                        if fan.hidden(phi - w, phi + w, out, dc - reach - 1e-9) {
                            continue;
                        }
                    }
                }
                // The cell's circles in two passes. First each circle's angular span, its
                // first and last beam and its nearest distance, which do not depend on the
                // hits so far: branch-free and in single precision, so that they run
                // [`LANES`] circles to a vector instead of each waiting behind the beam loop
                // of the circle before. Then each circle's beams: a beam that already holds
                // a hit no farther than the circle's nearest point cannot change, so it is
                // not tested. The grown circles of the first pass only add beams that the
                // circle cannot reach, and the exact test of the second finds that, so the
                // scan is the same bit for bit. One `Spans` serves every cell of the scan;
                // the loops are written out here, not in closures, so that the AVX2 build of
                // the scan compiles them for AVX2 too.
                let (xs, ys, rs) = self.lanes.cell(g, ix, iy);
                for (chunk, cs) in cs.chunks(SPAN_CHUNK).enumerate() {
                    for group in 0..cs.len().div_ceil(LANES) {
                        let at = chunk * SPAN_CHUNK + group * LANES;
                        let lanes = |v: &[f32]| -> [f32; LANES] {
                            v[at..at + LANES].try_into().expect("runs are whole lanes")
                        };
                        let (x, y, r) = (lanes(xs), lanes(ys), lanes(rs));
                        for l in 0..LANES {
                            let (px, py) = (x[l] - gx, y[l] - gy);
                            let d = (px * px + py * py).sqrt();
                            let r = r[l] + pad;
                            let sin_half = r / d;
                            let phi = near_angle_f32(fast_atan2_f32(py, px), mid32);
                            let half = asin_upper_small_f32(sin_half);
                            let (first, last) = ceil_floor_i32::<ROUND>(
                                (phi - half - beam_a0) * inv_inc32,
                                (phi + half + beam_pad) * inv_inc32,
                            );
                            spans.phi[group][l] = phi;
                            spans.sin_half[group][l] = sin_half;
                            spans.half[group][l] = half;
                            spans.near_m[group][l] = d - r;
                            spans.first[group][l] = first;
                            spans.last[group][l] = last;
                        }
                    }
                    for (j, &c) in cs.iter().enumerate() {
                        let (group, l) = (j / LANES, j % LANES);
                        let sin_half = spans.sin_half[group][l];
                        if sin_half >= 1.0 || sin_half.is_nan() {
                            // Inside the grown circle: every beam, which sees the far wall
                            // when the origin is inside the circle itself.
                            fan.visit(mid - pi, mid + pi - 1e-9, out, |i| {
                                ray_circle(ox, oy, dirs[i].0, dirs[i].1, c)
                            });
                            continue;
                        }
                        let near_m = f64::from(spans.near_m[group][l]);
                        if near_m > max_m {
                            continue;
                        }
                        let limit = near_m - 1e-9;
                        if fan.full && sin_half < 0.5 {
                            // d > 2r: the origin is outside the circle.
                            let (first, last) = (spans.first[group][l], spans.last[group][l]);
                            fan.around(first.into(), last.into(), &mut |i| {
                                keep_nearer(out, i, limit, || {
                                    ray_circle_outside(ox, oy, dirs[i].0, dirs[i].1, c)
                                })
                            });
                            continue;
                        }
                        let mut test = |i: usize| {
                            keep_nearer(out, i, limit, || {
                                ray_circle(ox, oy, dirs[i].0, dirs[i].1, c)
                            })
                        };
                        let phi = f64::from(spans.phi[group][l]);
                        let w = asin_upper_from_small(
                            f64::from(sin_half),
                            f64::from(spans.half[group][l]),
                        );
                        fan.each(phi - w, phi + w, &mut test);
                    }
                }
            }
        }
        self.finish(out, max_m);
    }

    /// Beyond `max_m`: no return.
    fn finish(&self, out: &mut [f64], max_m: f64) {
        for v in out.iter_mut() {
            if *v > max_m {
                *v = f64::INFINITY;
            }
        }
    }
}
