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

use crate::world::{Shape, World};

/// The sweep without the near-first culling, which the unit tests compare with bit for bit
/// (the benchmark measures it beside this one).
#[cfg(test)]
#[path = "../benches/common/sweep_baseline.rs"]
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

/// The circles bucketed by the cell of their centre on a uniform grid, so that a scan can
/// visit them nearest cells first, and skip a cell, or a circle, that nearer hits already
/// hide. Cell `iy·nx + ix` holds `circles[start[c]..start[c + 1]]`.
#[derive(Clone, Debug, Default)]
pub(crate) struct CircleGrid {
    /// Lower-left corner of cell (0, 0) (m).
    x0: f64,
    /// …
    y0: f64,
    /// Cell side (m).
    cell: f64,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    /// The circles (x, y, r) (m), in cell order.
    circles: Vec<(f64, f64, f64)>,
    /// The largest radius (m).
    r_max: f64,
}

/// How many circles the sweep's span pass takes at once: eight single-precision lanes.
const LANES: usize = 8;

/// A [`CircleGrid`]'s circles once more for the sweep: in single precision for its spans,
/// x − x0, y − y0 and r (m), each cell's run padded to a whole number of [`LANES`] with
/// copies of its last circle, so that the span pass runs in whole vectors; and each cell's
/// bounding circle. Cell `c`'s run starts at `start[c]`.
#[derive(Clone, Debug, Default)]
struct CircleLanes {
    x: Vec<f32>,
    y: Vec<f32>,
    r: Vec<f32>,
    start: Vec<u32>,
    /// Per [`LANES`] of a cell's run, a circle (x, y, r) (m) that holds all of the cell's
    /// circles, for the test of whether nearer hits hide them all: a cell's is at its run's
    /// start / [`LANES`], so that empty cells take no room.
    bounds: Vec<(f64, f64, f64)>,
}

impl CircleLanes {
    fn new(g: &CircleGrid) -> Self {
        let mut lanes = Self::default();
        for c in 0..g.nx * g.ny {
            lanes.start.push(lanes.x.len() as u32);
            let run = &g.circles[g.start[c] as usize..g.start[c + 1] as usize];
            let padded = run.len().next_multiple_of(LANES);
            if !run.is_empty() {
                let b = bounding_circle(run);
                lanes.bounds.extend(std::iter::repeat_n(b, padded / LANES));
            }
            for k in 0..padded {
                let (x, y, r) = run[k.min(run.len() - 1)];
                lanes.x.push((x - g.x0) as f32);
                lanes.y.push((y - g.y0) as f32);
                lanes.r.push(r as f32);
            }
        }
        lanes.start.push(lanes.x.len() as u32);
        lanes
    }

    /// The circle that holds every circle of cell (ix, iy) of grid `g` (x, y, r) (m); the
    /// cell holds a circle.
    #[inline(always)]
    fn bounds(&self, g: &CircleGrid, ix: i64, iy: i64) -> (f64, f64, f64) {
        self.bounds[self.start[iy as usize * g.nx + ix as usize] as usize / LANES]
    }

    /// [`CircleGrid::cell`]'s circles of grid `g`: x − x0, y − y0 and r (m), padded to whole
    /// lanes.
    #[inline(always)]
    fn cell(&self, g: &CircleGrid, ix: i64, iy: i64) -> (&[f32], &[f32], &[f32]) {
        let c = iy as usize * g.nx + ix as usize;
        let run = self.start[c] as usize..self.start[c + 1] as usize;
        (&self.x[run.clone()], &self.y[run.clone()], &self.r[run])
    }
}

/// A circle (x, y, r) (m) that holds every one of `circles` (at least one): the middle of
/// their bounding box, and the farthest reach from it, grown by more than the rounding of
/// the distances to it, there and in a scan's test.
fn bounding_circle(circles: &[(f64, f64, f64)]) -> (f64, f64, f64) {
    let (mut lo, mut hi) = (
        (f64::INFINITY, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for &(x, y, r) in circles {
        lo = (lo.0.min(x - r), lo.1.min(y - r));
        hi = (hi.0.max(x + r), hi.1.max(y + r));
    }
    let (cx, cy) = (0.5 * (lo.0 + hi.0), 0.5 * (lo.1 + hi.1));
    let reach = circles
        .iter()
        .map(|&(x, y, r)| ((x - cx) * (x - cx) + (y - cy) * (y - cy)).sqrt() + r)
        .fold(0.0, f64::max);
    (cx, cy, reach + 1e-9 * (1.0 + reach + cx.abs() + cy.abs()))
}

impl CircleGrid {
    /// The grid of `circles` with cells of `cell_m` (m), or coarser for a world wider than
    /// 2048 cells.
    pub(crate) fn new(circles: &[(f64, f64, f64)], cell_m: f64) -> Self {
        if circles.is_empty() {
            return Self::default();
        }
        let fold = |f: fn(f64, f64) -> f64, init: f64, k: fn(&(f64, f64, f64)) -> f64| {
            circles.iter().map(k).fold(init, f)
        };
        let (x0, y0) = (
            fold(f64::min, f64::INFINITY, |c| c.0),
            fold(f64::min, f64::INFINITY, |c| c.1),
        );
        let (x1, y1) = (
            fold(f64::max, f64::NEG_INFINITY, |c| c.0),
            fold(f64::max, f64::NEG_INFINITY, |c| c.1),
        );
        // At most 2¹¹ + 1 cells a side (about 4 million, 16 MB of offsets): a world wider
        // than 2048 cells gets coarser cells, never a huge grid.
        let cell = cell_m.max((x1 - x0).max(y1 - y0) / 2048.0);
        let nx = ((x1 - x0) / cell).floor() as usize + 1;
        let ny = ((y1 - y0) / cell).floor() as usize + 1;
        let cell_of = |c: &(f64, f64, f64)| {
            let ix = (((c.0 - x0) / cell).floor() as usize).min(nx - 1);
            let iy = (((c.1 - y0) / cell).floor() as usize).min(ny - 1);
            iy * nx + ix
        };
        let mut order: Vec<usize> = (0..circles.len()).collect();
        order.sort_by_key(|&i| (cell_of(&circles[i]), i));
        let mut start = vec![0u32; nx * ny + 1];
        for c in circles {
            start[cell_of(c) + 1] += 1;
        }
        for i in 0..nx * ny {
            start[i + 1] += start[i];
        }
        Self {
            x0,
            y0,
            cell,
            nx,
            ny,
            start,
            circles: order.iter().map(|&i| circles[i]).collect(),
            r_max: fold(f64::max, 0.0, |c| c.2),
        }
    }

    /// The cell (ix, iy) of point (x, y) (m), which may lie off the grid, and the first and
    /// last rings around it that hold grid cells: ring k holds the cells k cells away
    /// (Chebyshev), and no circle of ring k comes nearer to the point than
    /// [`CircleGrid::ring_floor_m`].
    #[inline(always)]
    pub(crate) fn rings_around(&self, x: f64, y: f64) -> ((i64, i64), i64, i64) {
        let cx = ((x - self.x0) / self.cell).floor() as i64;
        let cy = ((y - self.y0) / self.cell).floor() as i64;
        let (nx, ny) = (self.nx as i64, self.ny as i64);
        let k_min = (-cx).max(cx - (nx - 1)).max(-cy).max(cy - (ny - 1)).max(0);
        let k_max = cx.max(nx - 1 - cx).max(cy).max(ny - 1 - cy).max(k_min);
        ((cx, cy), k_min, k_max)
    }

    /// The grid cells (ix, iy) of ring `k` around cell (cx, cy): its bottom and top rows,
    /// then its left and right columns between them.
    #[inline(always)]
    pub(crate) fn ring(&self, (cx, cy): (i64, i64), k: i64) -> impl Iterator<Item = (i64, i64)> {
        let (nx, ny) = (self.nx as i64, self.ny as i64);
        let (xlo, xhi) = ((cx - k).max(0), (cx + k).min(nx - 1));
        let (ylo, yhi) = ((cy - k + 1).max(0), (cy + k - 1).min(ny - 1));
        // (a row, its y or a column's x, the cells' first and last x or y); ring 0 is its
        // one cell.
        [
            (true, cy - k, xlo, xhi),
            (true, cy + k, if k > 0 { xlo } else { xhi + 1 }, xhi),
            (false, cx - k, ylo, yhi),
            (false, cx + k, ylo, yhi),
        ]
        .into_iter()
        .filter(move |&(row, at, _, _)| (0..if row { ny } else { nx }).contains(&at))
        .flat_map(|(row, at, lo, hi)| (lo..=hi).map(move |v| if row { (v, at) } else { (at, v) }))
    }

    /// The circles (x, y, r) (m) of cell (ix, iy).
    #[inline(always)]
    pub(crate) fn cell(&self, ix: i64, iy: i64) -> &[(f64, f64, f64)] {
        let c = iy as usize * self.nx + ix as usize;
        &self.circles[self.start[c] as usize..self.start[c + 1] as usize]
    }

    /// No circle of ring `k` ([`CircleGrid::rings_around`]) comes nearer to the point than
    /// this (m): (k − 1)·cell − r_max.
    #[inline(always)]
    pub(crate) fn ring_floor_m(&self, k: i64) -> f64 {
        (k - 1) as f64 * self.cell - self.r_max
    }

    /// Every circle (x, y, r) (m), in cell order.
    pub(crate) fn all(&self) -> &[(f64, f64, f64)] {
        &self.circles
    }

    /// True when the grid holds no circle.
    pub(crate) fn is_empty(&self) -> bool {
        self.circles.is_empty()
    }
}

/// Distance along a unit ray (ox, oy) + t·(dx, dy) to a circle, if hit at t ≥ 0.
#[inline]
pub fn ray_circle(ox: f64, oy: f64, dx: f64, dy: f64, c: (f64, f64, f64)) -> f64 {
    let (b, cc) = ray_circle_terms(ox, oy, dx, dy, c);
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

/// The terms of the ray–circle quadratic t² + 2bt + cc = 0: b = (o − c)·d and
/// cc = |o − c|² − r²; its discriminant is b² − cc.
#[inline(always)]
fn ray_circle_terms(ox: f64, oy: f64, dx: f64, dy: f64, c: (f64, f64, f64)) -> (f64, f64) {
    let (px, py) = (ox - c.0, oy - c.1);
    (px * dx + py * dy, px * px + py * py - c.2 * c.2)
}

/// [`ray_circle`] from an origin outside the circle (|o − c|² > r²), the same bits.
#[inline(always)]
fn ray_circle_outside(ox: f64, oy: f64, dx: f64, dy: f64, c: (f64, f64, f64)) -> f64 {
    let (b, cc) = ray_circle_terms(ox, oy, dx, dy, c);
    let disc = b * b - cc;
    // With cc > 0, disc ≤ fl(b²), whose root is |b|: so −b − √disc ≥ 0 when b ≤ 0, and
    // `ray_circle` returns it.
    if b > 0.0 || disc < 0.0 {
        f64::INFINITY
    } else {
        -b - disc.sqrt()
    }
}

/// Beam `i` keeps the hit `t()` when nearer than its hit so far; `t` is worked out only
/// when that hit lies farther than `limit` (m), which no hit of the shape can be nearer
/// than. Always true, to go on. The nearer of the two is a select, not a branch, since
/// whether a tested beam's hit is nearer is hard to predict.
#[inline(always)]
fn keep_nearer(out: &mut [f64], i: usize, limit: f64, t: impl FnOnce() -> f64) -> bool {
    let now = out[i];
    if now > limit {
        let t = t();
        out[i] = if t < now { t } else { now };
    }
    true
}

/// Distance along a unit ray to a segment (ax, ay)–(bx, by), if hit at t ≥ 0.
#[inline]
pub fn ray_segment(ox: f64, oy: f64, dx: f64, dy: f64, s: (f64, f64, f64, f64)) -> f64 {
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

/// The middle angle of the fan of `n` beams at `a0 + i·inc` (rad), wrapped into (−π, π],
/// and the whole turns (rad) taken off to wrap it. Shape angles are taken within π of the
/// middle, so that one conditional turn ([`near_angle`]) brings any atan2 result there; the
/// fan's first angle is turned by the same whole turns.
#[doc(hidden)] // shared with the benchmark's baseline sweep
#[inline]
pub fn fan_middle(a0: f64, inc: f64, n: usize) -> (f64, f64) {
    let (pi, tau) = (std::f64::consts::PI, std::f64::consts::TAU);
    let mid_raw = a0 + 0.5 * inc * (n as f64 - 1.0);
    let turns = tau * ((mid_raw + pi) / tau).floor();
    (mid_raw - turns, turns)
}

/// Defines, for one float type, the angle approximations of the sweep: `$near` (`a` (rad)
/// turned by at most one whole turn into (reference − π, reference + π]), `$atan2`
/// (atan2(y, x) within 2e-5 rad, plus the type's rounding: a minimax polynomial on [0, 1]
/// and octant folding) and `$asin` (an upper bound of asin(x) for x < 0.5, plus the type's
/// rounding). The sweep pads every interval by 1e-4 rad, more than these errors, so they
/// never drop a beam. Selects, not branches, so that a loop over many points vectorises.
macro_rules! angle_approximations {
    ($vis:vis $t:ident, $near:ident, $atan2:ident, $asin:ident) => {
        /// `a` (rad) turned by at most one whole turn into (reference − π, reference + π].
        #[doc(hidden)] // the f64 ones are shared with the benchmark's baseline sweep
        #[inline(always)]
        $vis fn $near(a: $t, reference: $t) -> $t {
            let (pi, tau) = (std::$t::consts::PI, std::$t::consts::TAU);
            let d = a - reference;
            let down = if d > pi { a - tau } else { a };
            if d <= -pi { a + tau } else { down }
        }

        /// atan2(y, x) within 2e-5 rad, plus rounding.
        #[doc(hidden)]
        #[inline(always)]
        $vis fn $atan2(y: $t, x: $t) -> $t {
            let (ax, ay) = (x.abs(), y.abs());
            let swap = ay > ax;
            let (num, den) = (if swap { ax } else { ay }, if swap { ay } else { ax });
            let t = num / den;
            let t2 = t * t;
            let a = t
                * (0.999_866
                    + t2 * (-0.330_299_5
                        + t2 * (0.180_141 + t2 * (-0.085_133 + t2 * 0.020_835_1))));
            let a = if swap { std::$t::consts::FRAC_PI_2 - a } else { a };
            let a = if x < 0.0 { std::$t::consts::PI - a } else { a };
            let a = if y < 0.0 { -a } else { a };
            if den == 0.0 { 0.0 } else { a }
        }

        /// An upper bound of asin(x) for x < 0.5, up to rounding.
        #[inline(always)]
        fn $asin(x: $t) -> $t {
            // x + x³/6 + 3x⁵/40 + 5x⁷/112 + (rest ≤ 1.2e-3 at 0.5), padded.
            let x2 = x * x;
            x * (1.0 + x2 * (1.0 / 6.0 + x2 * (3.0 / 40.0 + x2 * (5.0 / 112.0 + x2 * 0.1))))
                + 1e-9
        }
    };
}
angle_approximations!(pub f64, near_angle, fast_atan2, asin_upper_small);
angle_approximations!(f32, near_angle_f32, fast_atan2_f32, asin_upper_small_f32);

/// An upper bound of asin(x) for x in [0, 1], tight for small x.
#[doc(hidden)] // shared with the benchmark's baseline sweep
#[inline]
pub fn fast_asin_upper(x: f64) -> f64 {
    asin_upper_from_small(x, asin_upper_small(x))
}

/// [`fast_asin_upper`] of `x` given `small` = [`asin_upper_small`]`(x)`, which is the
/// bound for x < 0.5; libm's asin above.
#[inline(always)]
fn asin_upper_from_small(x: f64, small: f64) -> f64 {
    if x < 0.5 { small } else { x.min(1.0).asin() }
}

/// ⌊x⌋ for |x| < 2⁶³ (an index). `ROUND` when the build has a rounding instruction (the
/// AVX2 build: SSE4.1's `roundsd`); without, `f64::floor` is a libm call on x86-64, and the
/// truncation is corrected instead. Both give the same integer.
#[inline(always)]
fn floor_i64<const ROUND: bool>(x: f64) -> i64 {
    if ROUND {
        x.floor() as i64
    } else {
        let t = x as i64;
        t - i64::from((t as f64) > x)
    }
}

/// ⌈x⌉ for |x| < 2⁶³, as [`floor_i64`].
#[inline(always)]
fn ceil_i64<const ROUND: bool>(x: f64) -> i64 {
    if ROUND {
        x.ceil() as i64
    } else {
        let t = x as i64;
        t + i64::from((t as f64) < x)
    }
}

/// (⌈lo⌉, ⌊hi⌋) of f32s below 2³¹ in size, as [`ceil_i64`] and [`floor_i64`] give them for
/// f64s.
#[inline(always)]
fn ceil_floor_i32<const ROUND: bool>(lo: f32, hi: f32) -> (i32, i32) {
    if ROUND {
        (lo.ceil() as i32, hi.floor() as i32)
    } else {
        let (a, b) = (lo as i32, hi as i32);
        (
            a + i32::from((a as f32) < lo),
            b - i32::from((b as f32) > hi),
        )
    }
}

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

/// How many circles [`RayCaster::scan`] takes at a time: their spans first, then their beams.
const SPAN_CHUNK: usize = 32;

/// The spans of up to [`SPAN_CHUNK`] circles, by circle: `[j / LANES][j % LANES]` holds
/// circle j's. They are worked out in single precision for the circle grown by a pad larger
/// than that precision's rounding (the span pass of [`RayCaster::scan`]), so that each span
/// holds every beam of the circle itself and `near_m` is never farther than its nearest
/// point.
struct Spans {
    /// The angle of the direction to the centre (rad), near the fan's middle.
    phi: [[f32; LANES]; SPAN_GROUPS],
    /// (r + pad) / d: the sine of the half-width of the span; 1 or more (or NaN) when the
    /// origin lies inside the grown circle.
    sin_half: [[f32; LANES]; SPAN_GROUPS],
    /// `asin_upper_small_f32` of `sin_half`: the half-width (rad) when `sin_half` < 0.5.
    half: [[f32; LANES]; SPAN_GROUPS],
    /// d − r − pad: at most the distance from the origin to the nearest point (m).
    near_m: [[f32; LANES]; SPAN_GROUPS],
    /// The first and the last beam of the padded span `phi ± half` ([`Fan::range`]), not
    /// yet taken round the fan: the span's beams when `sin_half` < 0.5 and the fan is full.
    first: [[i32; LANES]; SPAN_GROUPS],
    last: [[i32; LANES]; SPAN_GROUPS],
}

/// The groups of [`LANES`] circles in a [`SPAN_CHUNK`].
const SPAN_GROUPS: usize = SPAN_CHUNK / LANES;

impl Default for Spans {
    fn default() -> Self {
        let zero = [[0.0; LANES]; SPAN_GROUPS];
        Self {
            phi: zero,
            sin_half: zero,
            half: zero,
            near_m: zero,
            first: [[0; LANES]; SPAN_GROUPS],
            last: [[0; LANES]; SPAN_GROUPS],
        }
    }
}

/// The beams of a scan: angles `a0 + i·inc`, i < n; `full` when they close the circle.
/// `ROUND`: the build has a rounding instruction ([`floor_i64`]).
struct Fan<const ROUND: bool> {
    a0: f64,
    /// 1 / the beam increment: beam indices by a product. Its rounding shifts an index bound by at most
    /// one beam at the interval's padded ends, which only adds or drops a beam that the
    /// shape cannot reach.
    inv_inc: f64,
    n: usize,
    full: bool,
}

impl<const ROUND: bool> Fan<ROUND> {
    /// Tests `hit` on every beam whose angle lies in [lo, hi] (hi − lo < 2π), keeping the
    /// nearest hit per beam. The interval is widened by 1e-4 rad, more than the angle
    /// approximations' error, so a beam is never missed; extra beams only cost a test.
    #[inline]
    fn visit(&self, lo: f64, hi: f64, out: &mut [f64], hit: impl Fn(usize) -> f64) {
        self.each(lo, hi, |i| {
            let t = hit(i);
            if t < out[i] {
                out[i] = t;
            }
            true
        });
    }

    /// True when every beam [`Fan::visit`] would test for [lo, hi] already holds a hit no
    /// farther than `limit` (m): then nothing at least `limit` away can change the scan there.
    #[inline]
    fn hidden(&self, lo: f64, hi: f64, out: &[f64], limit: f64) -> bool {
        self.each(lo, hi, |i| out[i] <= limit)
    }

    /// Calls `f` on the beams of [lo, hi], padded as [`Fan::visit`] says, until it returns
    /// false; true when it never did.
    #[inline(always)]
    fn each(&self, lo: f64, hi: f64, mut f: impl FnMut(usize) -> bool) -> bool {
        if !self.range(lo, hi, &mut f) {
            return false;
        }
        // A fan's angles are taken near its middle; an interval that crosses the opposite
        // direction also covers the fan's other end.
        self.full
            || (self.range(
                lo - std::f64::consts::TAU,
                hi - std::f64::consts::TAU,
                &mut f,
            ) && self.range(
                lo + std::f64::consts::TAU,
                hi + std::f64::consts::TAU,
                &mut f,
            ))
    }

    #[inline(always)]
    fn range(&self, lo: f64, hi: f64, f: &mut impl FnMut(usize) -> bool) -> bool {
        let n = self.n as i64;
        // The beams whose angles lie in the padded interval, and no more.
        let first = ceil_i64::<ROUND>((lo - 1e-4 - self.a0) * self.inv_inc);
        let last = floor_i64::<ROUND>((hi + 1e-4 - self.a0) * self.inv_inc);
        if self.full {
            self.around(first, last, f)
        } else {
            for i in first.max(0)..=last.min(n - 1) {
                if !f(i as usize) {
                    return false;
                }
            }
            true
        }
    }

    /// Calls `f` on the beams `first..=last` of a full fan, the indices taken round the
    /// fan (at most its every beam once), until it returns false; true when it never did.
    #[inline(always)]
    fn around(&self, first: i64, last: i64, f: &mut impl FnMut(usize) -> bool) -> bool {
        let n = self.n as i64;
        let count = (last - first).min(n - 1) + 1;
        // Angles lie within a turn or two of the fan: a few conditional turns, no integer
        // division.
        let mut i = first;
        while i < 0 {
            i += n;
        }
        while i >= n {
            i -= n;
        }
        let mut i = i as usize;
        for _ in 0..count {
            if !f(i) {
                return false;
            }
            i += 1;
            if i == self.n {
                i = 0;
            }
        }
        true
    }
}

/// Squared distance from (x, y) to a segment (ax, ay, bx, by).
#[doc(hidden)] // shared with the benchmark's baseline sweep
pub fn segment_distance_sq(s: (f64, f64, f64, f64), x: f64, y: f64) -> f64 {
    let (px, py) = crate::world::segment_nearest((s.0, s.1), (s.2, s.3), x, y);
    (x - px) * (x - px) + (y - py) * (y - py)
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Every shape against one ray: the reference.
    fn cast_brute(rc: &RayCaster, ox: f64, oy: f64, angle: f64, max_m: f64) -> f64 {
        let (dy, dx) = angle.sin_cos();
        let best = rc
            .circles
            .iter()
            .map(|&c| ray_circle(ox, oy, dx, dy, c))
            .chain(rc.segments.iter().map(|&s| ray_segment(ox, oy, dx, dy, s)))
            .fold(f64::INFINITY, f64::min);
        if best <= max_m { best } else { f64::INFINITY }
    }

    /// The unit directions (cos, sin) of the beams at `a0 + i·inc`, i < n.
    fn fan_dirs(a0: f64, inc: f64, n: usize) -> Vec<(f64, f64)> {
        (0..n)
            .map(|i| {
                let (s, c) = (a0 + i as f64 * inc).sin_cos();
                (c, s)
            })
            .collect()
    }

    /// Every range of `a` is that of `b`, bit for bit.
    fn assert_same_bits(a: &[f64], b: &[f64], what: &str) {
        assert_eq!(a.len(), b.len(), "{what}");
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert_eq!(x.to_bits(), y.to_bits(), "{what}, beam {i}: {x} vs {y}");
        }
    }

    /// A world of 1 to `most − 1` random circles, segments and boxes.
    fn random_world(rng: &mut ChaCha8Rng, most: usize) -> World {
        let mut shapes = Vec::new();
        for _ in 0..rng.gen_range(1..most) {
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
    #[allow(clippy::needless_range_loop)]
    fn sweep_scan_equals_brute_force_on_random_worlds() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for case in 0..300 {
            let w = random_world(&mut rng, 60);
            let rc = RayCaster::new(&w);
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
            let dirs = fan_dirs(a0, inc, n);
            let max = rng.gen_range(1.0..15.0);
            let mut out = vec![0.0; n];
            rc.scan((ox, oy), a0, inc, &dirs, max, &mut out);
            for i in 0..n {
                let b = cast_brute(&rc, ox, oy, a0 + i as f64 * inc, max);
                if !(out[i] == b || (out[i] - b).abs() < 1e-9) {
                    let a = a0 + i as f64 * inc;
                    let (dy, dx) = a.sin_cos();
                    for id in 0..rc.primitives() as u32 {
                        let nc = rc.circles.len() as u32;
                        let t = if id < nc {
                            ray_circle(ox, oy, dx, dy, rc.circles[id as usize])
                        } else {
                            ray_segment(ox, oy, dx, dy, rc.segments[(id - nc) as usize])
                        };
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
    fn the_culled_sweep_is_the_baseline_sweep_and_the_portable_build_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let barn =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds/barn/world_10.world");
        let mut worlds: Vec<World> = (0..300).map(|_| random_world(&mut rng, 120)).collect();
        // A circle far off makes a large grid, whose single-precision spans round more.
        for w in worlds.iter_mut().step_by(10) {
            w.shapes.push(Shape::Circle {
                x: 1500.0,
                y: -800.0,
                r: 0.3,
            });
        }
        worlds.push(World::load(&barn).unwrap());
        for (case, w) in worlds.iter().enumerate() {
            let rc = RayCaster::new(w);
            let poses = if case == 300 { 200 } else { 10 };
            for _ in 0..poses {
                let n = [90usize, 360, 720][rng.gen_range(0..3)];
                let span = if rng.gen_bool(0.5) {
                    std::f64::consts::TAU
                } else {
                    rng.gen_range(0.5..6.0)
                };
                let inc = span / n as f64;
                let a0 = rng.gen_range(-7.0..7.0);
                let (ox, oy) = (rng.gen_range(-7.0..7.0), rng.gen_range(-4.0..14.0));
                let dirs = fan_dirs(a0, inc, n);
                let max = rng.gen_range(1.0..15.0);
                let (mut a, mut b, mut c) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                rc.scan((ox, oy), a0, inc, &dirs, max, &mut a);
                super::sweep_baseline::scan(&rc, (ox, oy), a0, inc, &dirs, max, &mut b);
                // The portable build of the sweep, which `scan` runs on a CPU without AVX2
                // (on one with AVX2, `a` came from the AVX2 build).
                let beams = FanBeams {
                    origin: (ox, oy),
                    a0,
                    inc,
                    dirs: &dirs,
                    max_m: max,
                };
                rc.scan_with::<false>(&beams, &mut c);
                for (other, name) in [(&b, "the baseline"), (&c, "the portable build")] {
                    assert_same_bits(&a, other, &format!("world {case}, against {name}"));
                }
            }
        }
    }

    #[test]
    fn origins_on_the_rim_of_a_circle_far_from_the_grid_corner_scan_as_the_baseline() {
        // Hundreds of metres from the grid's corner, single precision rounds a position by
        // tens of micrometres: an origin that close to a rim is inside the circle or out
        // of it only in double precision.
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let mut circles = vec![(0.0, 0.0, 0.2)];
        for _ in 0..200 {
            circles.push((
                rng.gen_range(395.0..405.0),
                rng.gen_range(295.0..305.0),
                rng.gen_range(0.05..0.8),
            ));
        }
        let rc = RayCaster::new(&World::of_circles("rim", &circles));
        let n = 360;
        let inc = std::f64::consts::TAU / n as f64;
        for case in 0..2000 {
            let (cx, cy, r) = circles[1 + case % 200];
            let a: f64 = rng.gen_range(-3.2..3.2);
            let off = [-3e-5, -1e-5, -1e-6, 0.0, 1e-6, 1e-5, 3e-5][case % 7];
            let (ox, oy) = (cx + (r + off) * a.cos(), cy + (r + off) * a.sin());
            let a0 = rng.gen_range(-4.0..4.0);
            let dirs = fan_dirs(a0, inc, n);
            let (mut out, mut base) = (vec![0.0; n], vec![0.0; n]);
            rc.scan((ox, oy), a0, inc, &dirs, 12.0, &mut out);
            super::sweep_baseline::scan(&rc, (ox, oy), a0, inc, &dirs, 12.0, &mut base);
            assert_same_bits(&out, &base, &format!("case {case}, against the baseline"));
        }
    }

    #[test]
    fn cells_hidden_behind_a_dense_forest_are_skipped_without_changing_a_beam() {
        // Most cells of a dense forest lie behind nearer trees, and the sweep skips them
        // by the circle that holds each cell's circles; near and far from the world's
        // origin, where a bound that is not grown by its rounding would drop a tree.
        let mut rng = ChaCha8Rng::seed_from_u64(23);
        for offset in [0.0, 1e5, 3e6] {
            let circles: Vec<(f64, f64, f64)> = (0..3000)
                .map(|_| {
                    (
                        offset + rng.gen_range(-15.0..15.0),
                        rng.gen_range(-15.0..15.0),
                        rng.gen_range(0.03..0.3),
                    )
                })
                .collect();
            let rc = RayCaster::new(&World::of_circles("forest", &circles));
            let n = 360;
            let inc = std::f64::consts::TAU / n as f64;
            for case in 0..300 {
                let (ox, oy) = (
                    offset + rng.gen_range(-16.0..16.0),
                    rng.gen_range(-16.0..16.0),
                );
                let a0 = rng.gen_range(-4.0..4.0);
                let dirs = fan_dirs(a0, inc, n);
                let max = rng.gen_range(2.0..15.0);
                let (mut out, mut base) = (vec![0.0; n], vec![0.0; n]);
                rc.scan((ox, oy), a0, inc, &dirs, max, &mut out);
                super::sweep_baseline::scan(&rc, (ox, oy), a0, inc, &dirs, max, &mut base);
                let what = format!("offset {offset} m, case {case}, against the baseline");
                assert_same_bits(&out, &base, &what);
            }
        }
    }

    #[test]
    fn the_outside_ray_test_is_the_ray_test_from_outside() {
        let mut rng = ChaCha8Rng::seed_from_u64(19);
        for _ in 0..200_000 {
            let c: (f64, f64, f64) = (
                rng.gen_range(-3.0..3.0),
                rng.gen_range(-3.0..3.0),
                rng.gen_range(0.01..1.0),
            );
            let (ox, oy): (f64, f64) = (rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0));
            if (ox - c.0).powi(2) + (oy - c.1).powi(2) <= c.2 * c.2 {
                continue;
            }
            // Beams at random, and beams that graze the rim.
            let a = if rng.gen_bool(0.5) {
                rng.gen_range(-4.0..4.0)
            } else {
                let to = f64::atan2(c.1 - oy, c.0 - ox);
                let d = (c.0 - ox).hypot(c.1 - oy);
                to + (c.2 / d).asin() * rng.gen_range(0.999_999..1.000_001)
            };
            let (dy, dx) = f64::sin_cos(a);
            assert_eq!(
                ray_circle_outside(ox, oy, dx, dy, c).to_bits(),
                ray_circle(ox, oy, dx, dy, c).to_bits(),
                "{c:?} from ({ox}, {oy}) at {a}"
            );
        }
    }

    #[test]
    fn a_world_tens_of_kilometres_wide_gets_a_small_grid_and_the_same_scan() {
        let w = World::of_circles(
            "wide",
            &[(0.0, 0.0, 0.5), (2.0, 0.0, 0.3), (60_000.0, 45_000.0, 1.0)],
        );
        let rc = RayCaster::new(&w);
        assert!(
            rc.grid.nx * rc.grid.ny <= 2049 * 2049,
            "{} x {}",
            rc.grid.nx,
            rc.grid.ny
        );
        let n = 360;
        let inc = std::f64::consts::TAU / n as f64;
        let dirs = fan_dirs(-3.0, inc, n);
        let (mut out, mut base) = (vec![0.0; n], vec![0.0; n]);
        for origin in [(1.0, 0.5), (59_998.0, 45_000.5)] {
            rc.scan(origin, -3.0, inc, &dirs, 12.0, &mut out);
            super::sweep_baseline::scan(&rc, origin, -3.0, inc, &dirs, 12.0, &mut base);
            assert_same_bits(&out, &base, &format!("{origin:?}, against the baseline"));
            assert!(
                out.iter().any(|r| r.is_finite()),
                "{origin:?} sees a circle"
            );
        }
    }

    #[test]
    fn integer_floor_and_ceil_are_floor_and_ceil() {
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        for k in 0..100_000 {
            let x: f64 = match k % 4 {
                0 => rng.gen_range(-1e6..1e6),
                1 => f64::from(rng.gen_range(-1000..1000)),
                2 => f64::from(rng.gen_range(-1000..1000)) + 0.5,
                _ => rng.gen_range(-2.0..2.0),
            };
            for (floor, ceil) in [
                (floor_i64::<false>(x), ceil_i64::<false>(x)),
                (floor_i64::<true>(x), ceil_i64::<true>(x)),
            ] {
                assert_eq!(floor, x.floor() as i64, "{x}");
                assert_eq!(ceil, x.ceil() as i64, "{x}");
            }
        }
        assert_eq!((floor_i64::<false>(-0.0), ceil_i64::<false>(-0.0)), (0, 0));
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
            // Single precision, as the sweep's spans use them: within 1e-6 rad more, far
            // inside the sweep's 1e-4 rad pad.
            let (y32, x32, v32) = (y as f32, x as f32, (v * 0.5) as f32);
            let exact = f64::atan2(y32.into(), x32.into());
            assert!(
                (f64::from(fast_atan2_f32(y32, x32)) - exact).abs() < 2.1e-5,
                "{y32} {x32}"
            );
            assert!(f64::from(asin_upper_small_f32(v32)) >= f64::from(v32).asin() - 1e-6);
        }
    }

    #[test]
    fn axis_aligned_rays_and_empty_worlds() {
        let w = World::of_circles("w", &[(2.0, 0.0, 0.5)]);
        // Four beams from the origin: +x, +y, −x, −y.
        let scan = |rc: &RayCaster, max_m: f64| {
            let inc = std::f64::consts::FRAC_PI_2;
            let dirs: Vec<(f64, f64)> = (0..4)
                .map(|i| (f64::from(i) * inc).sin_cos())
                .map(|(s, c)| (c, s))
                .collect();
            let mut out = vec![0.0; 4];
            rc.scan((0.0, 0.0), 0.0, inc, &dirs, max_m, &mut out);
            out
        };
        let rc = RayCaster::new(&w);
        let out = scan(&rc, 12.0);
        assert!((out[0] - 1.5).abs() < 1e-12, "{out:?}");
        assert_eq!(out[2], f64::INFINITY);
        assert_eq!(scan(&rc, 1.0)[0], f64::INFINITY, "beyond max range");
        let empty = RayCaster::new(&World::default());
        assert!(scan(&empty, 12.0).iter().all(|r| *r == f64::INFINITY));
    }
}
