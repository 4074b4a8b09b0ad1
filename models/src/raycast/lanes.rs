//! The sweep's circles in single-precision lanes: a [`CircleGrid`]'s circles padded to
//! whole vectors of [`LANES`], with each cell's bounding circle, and the spans of a chunk of
//! circles that the span pass fills.

use crate::circle_grid::CircleGrid;

/// How many circles the sweep's span pass takes at once: eight single-precision lanes.
pub(super) const LANES: usize = 8;

/// A [`CircleGrid`]'s circles once more for the sweep: in single precision for its spans,
/// x − x0, y − y0 and r (m), each cell's run padded to a whole number of [`LANES`] with
/// copies of its last circle, so that the span pass runs in whole vectors; and each cell's
/// bounding circle. Cell `c`'s run starts at `start[c]`.
#[derive(Clone, Debug, Default)]
pub(super) struct CircleLanes {
    pub(super) x: Vec<f32>,
    pub(super) y: Vec<f32>,
    pub(super) r: Vec<f32>,
    pub(super) start: Vec<u32>,
    /// Per [`LANES`] of a cell's run, a circle (x, y, r) (m) that holds all of the cell's
    /// circles, for the test of whether nearer hits hide them all: a cell's is at its run's
    /// start / [`LANES`], so that empty cells take no room.
    pub(super) bounds: Vec<(f64, f64, f64)>,
}

impl CircleLanes {
    pub(super) fn new(g: &CircleGrid) -> Self {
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
    pub(super) fn bounds(&self, g: &CircleGrid, ix: i64, iy: i64) -> (f64, f64, f64) {
        self.bounds[self.start[iy as usize * g.nx + ix as usize] as usize / LANES]
    }

    /// [`CircleGrid::cell`]'s circles of grid `g`: x − x0, y − y0 and r (m), padded to whole
    /// lanes.
    #[inline(always)]
    pub(super) fn cell(&self, g: &CircleGrid, ix: i64, iy: i64) -> (&[f32], &[f32], &[f32]) {
        let c = iy as usize * g.nx + ix as usize;
        let run = self.start[c] as usize..self.start[c + 1] as usize;
        (&self.x[run.clone()], &self.y[run.clone()], &self.r[run])
    }
}

/// A circle (x, y, r) (m) that holds every one of `circles` (at least one): the middle of
/// their bounding box, and the farthest reach from it, grown by more than the rounding of
/// the distances to it, there and in a scan's test.
pub(super) fn bounding_circle(circles: &[(f64, f64, f64)]) -> (f64, f64, f64) {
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

/// How many circles [`RayCaster::scan`] takes at a time: their spans first, then their beams.
pub(super) const SPAN_CHUNK: usize = 32;

/// The spans of up to [`SPAN_CHUNK`] circles, by circle: `[j / LANES][j % LANES]` holds
/// circle j's. They are worked out in single precision for the circle grown by a pad larger
/// than that precision's rounding (the span pass of [`RayCaster::scan`]), so that each span
/// holds every beam of the circle itself and `near_m` is never farther than its nearest
/// point.
pub(super) struct Spans {
    /// The angle of the direction to the centre (rad), near the fan's middle.
    pub(super) phi: [[f32; LANES]; SPAN_GROUPS],
    /// (r + pad) / d: the sine of the half-width of the span; 1 or more (or NaN) when the
    /// origin lies inside the grown circle.
    pub(super) sin_half: [[f32; LANES]; SPAN_GROUPS],
    /// `asin_upper_small_f32` of `sin_half`: the half-width (rad) when `sin_half` < 0.5.
    pub(super) half: [[f32; LANES]; SPAN_GROUPS],
    /// d − r − pad: at most the distance from the origin to the nearest point (m).
    pub(super) near_m: [[f32; LANES]; SPAN_GROUPS],
    /// The first and the last beam of the padded span `phi ± half` ([`Fan::range`]), not
    /// yet taken round the fan: the span's beams when `sin_half` < 0.5 and the fan is full.
    pub(super) first: [[i32; LANES]; SPAN_GROUPS],
    pub(super) last: [[i32; LANES]; SPAN_GROUPS],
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
