//! The escape's occupancy grid and its navigation function, by job:
//!
//! - this module: the grid's geometry (cells, their centres and neighbours) and its state;
//! - [`evidence`]: the map, each cell's evidence from the scans;
//! - [`clearance`]: each cell's distance to the nearest occupied cell;
//! - [`plan`]: the navigation function (A* toward the robot, a bucket queue), its descent;
//! - [`codec`]: the grid in the navigator's memory bytes.
//!
//! For each goal, a grid of `escape.cell` squares covers the box around the start position
//! and the goal, grown by `escape.margin` on every side (at most [`MAX_CELLS`] cells: a larger
//! box gets coarser cells).

mod clearance;
mod codec;
mod evidence;
mod plan;
#[cfg(test)]
pub(super) mod tests;

use evidence::EVIDENCE_FULL;
use plan::{PlanInputs, UNSET, band_table};

use crate::geometry::{Point2, Vector2};
use crate::params::EscapeParams;

/// The largest grid, in cells (12 bytes each).
pub const MAX_CELLS: usize = 1 << 20;

/// [`Grid::coords`] divides by the row length as a product with ⌈2^ROW_SHIFT / nx⌉ and a
/// shift. That overestimates c / nx by less than c / 2^ROW_SHIFT, and the fraction of c / nx
/// is at most 1 − 1/nx, so the row is exact while c · nx < 2^ROW_SHIFT: for every cell of
/// every grid (c, nx ≤ [`MAX_CELLS`]).
const ROW_SHIFT: u32 = 42;

/// One row of the clearance stamp: the cells (dx .. dx + len, dy) from a cell are in reach,
/// at distances `stamp_mm[start..start + len]`.
#[derive(Clone, Copy, Debug, Default)]
struct StampRow {
    dy: i32,
    dx: i32,
    start: usize,
    len: usize,
}

/// The occupancy grid and its navigation function.
#[derive(Clone, Debug, Default)]
pub struct Grid {
    /// World position of the lower-left corner of cell (0, 0) (m).
    origin: Point2<f64>,
    /// Cell side (m).
    cell_m: f64,
    nx: usize,
    ny: usize,
    /// ⌈2^[`ROW_SHIFT`] / nx⌉: a cell's row by a product and a shift ([`Grid::coords`]).
    row_factor: u64,
    /// Passability threshold on the clearance (mm).
    inflation_mm: u32,
    /// Width of the costly band beyond the inflation (mm).
    band_mm: u32,
    occupied: Vec<bool>,
    /// Each cell's evidence of being occupied (module docs).
    evidence: Vec<u8>,
    /// Cells the escape closed: occupied whatever beams say, until [`Grid::reopen`].
    closed: Vec<bool>,
    /// Cells that ever held evidence, in the order they were first touched.
    pub(super) marks: Vec<u32>,
    /// True for the cells in `marks`.
    listed: Vec<bool>,
    /// Occupancy changes so far; a plan made at the current count is fresh.
    version: u64,
    /// Number of occupied cells.
    occupied_count: usize,
    /// True when cells were freed since the clearance was last computed.
    stale: bool,
    /// Distance from each cell's centre to the nearest occupied cell's centre (mm), capped.
    pub(super) clearance_mm: Vec<u32>,
    /// Cells within `inflation + band` of a cell, row by row; their distances (mm) are in
    /// `stamp_mm`.
    stamp: Vec<StampRow>,
    /// The distances of `stamp`'s rows, row after row (mm).
    stamp_mm: Vec<u32>,
    /// Cost to the goal, in tenths of a cell; [`UNSET`] where not reached.
    pub(super) cost: Vec<u32>,
    /// The entry costs of a straight and of a diagonal move into a cell whose clearance lies
    /// `i` mm beyond the inflation, for every `i` inside the band ([`Grid::entry_cost`]).
    band_costs: Vec<[u32; 2]>,
    /// The inputs of the last plan: marks used, goal, robot cell. `None`: no plan.
    plan: Option<PlanInputs>,
    /// Bucket queue, scratch.
    buckets: Vec<Vec<u32>>,
}

impl Grid {
    /// An empty grid over the box around `a` and `b`, grown by `margin_m`.
    pub fn new(a: Point2<f64>, b: Point2<f64>, p: &EscapeParams) -> Self {
        let lo = Point2::new(a.x.min(b.x), a.y.min(b.y)) - Vector2::new(p.margin_m, p.margin_m);
        let hi = Point2::new(a.x.max(b.x), a.y.max(b.y)) + Vector2::new(p.margin_m, p.margin_m);
        let size = hi - lo;
        let mut cell = p.cell_m;
        let count = |cell: f64| {
            (
                ((size.x / cell).ceil() as usize).max(1),
                ((size.y / cell).ceil() as usize).max(1),
            )
        };
        let (mut nx, mut ny) = count(cell);
        while nx.saturating_mul(ny) > MAX_CELLS {
            cell *= ((nx * ny) as f64 / MAX_CELLS as f64).sqrt() * 1.01;
            (nx, ny) = count(cell);
        }
        let to_mm = |m: f64| (m * 1000.0).round().clamp(0.0, 1e9) as u32;
        Self::with_geometry(lo, cell, nx, ny, to_mm(p.inflation_m), to_mm(p.band_m))
    }

    fn with_geometry(
        origin: Point2<f64>,
        cell_m: f64,
        nx: usize,
        ny: usize,
        inflation_mm: u32,
        band_mm: u32,
    ) -> Self {
        let reach_mm = inflation_mm + band_mm;
        let k = (f64::from(reach_mm) / (cell_m * 1000.0)).ceil() as i32;
        // Within a row the distance grows with |dx|, so each row's cells in reach are one
        // run, symmetric about the centre column.
        let mut stamp = Vec::new();
        let mut stamp_mm = Vec::new();
        for dy in -k..=k {
            let start = stamp_mm.len();
            let mut first = None;
            for dx in -k..=k {
                let d_mm = (f64::from(dx * dx + dy * dy).sqrt() * cell_m * 1000.0).round() as u32;
                if d_mm <= reach_mm {
                    first.get_or_insert(dx);
                    stamp_mm.push(d_mm);
                }
            }
            if let Some(dx) = first {
                stamp.push(StampRow {
                    dy,
                    dx,
                    start,
                    len: stamp_mm.len() - start,
                });
            }
        }
        let n = nx * ny;
        let mut grid = Self {
            origin,
            cell_m,
            nx,
            ny,
            row_factor: (1u64 << ROW_SHIFT).div_ceil(nx as u64),
            inflation_mm,
            band_mm,
            occupied: vec![false; n],
            evidence: vec![0; n],
            closed: vec![false; n],
            marks: Vec::new(),
            listed: vec![false; n],
            version: 0,
            occupied_count: 0,
            stale: false,
            clearance_mm: vec![u32::MAX; n],
            stamp,
            stamp_mm,
            cost: vec![UNSET; n],
            band_costs: Vec::new(),
            plan: None,
            buckets: Vec::new(),
        };
        grid.band_costs = band_table(band_mm);
        grid
    }

    /// The clearance a planned path keeps (m).
    pub(super) fn inflation_m(&self) -> f64 {
        f64::from(self.inflation_mm) / 1000.0
    }

    /// Cell side (m).
    pub fn cell_m(&self) -> f64 {
        self.cell_m
    }

    /// Number of occupied cells.
    pub fn occupied_count(&self) -> usize {
        self.occupied_count
    }

    /// The cell holding world point `p`, if inside the grid.
    pub fn cell_of(&self, p: Point2<f64>) -> Option<usize> {
        let fx = (p.x - self.origin.x) / self.cell_m;
        let fy = (p.y - self.origin.y) / self.cell_m;
        if !(fx >= 0.0 && fy >= 0.0) {
            return None;
        }
        let (ix, iy) = (fx as usize, fy as usize);
        (ix < self.nx && iy < self.ny).then_some(iy * self.nx + ix)
    }

    /// Cell `c`'s column and row, `(c % nx, c / nx)`, without a division: the search and the
    /// stamps ask for them at every cell they visit.
    #[inline]
    fn coords(&self, c: usize) -> (usize, usize) {
        let iy = ((c as u64 * self.row_factor) >> ROW_SHIFT) as usize;
        (c - iy * self.nx, iy)
    }

    fn centre(&self, c: usize) -> Point2<f64> {
        let (ix, iy) = self.coords(c);
        self.origin + Vector2::new(ix as f64 + 0.5, iy as f64 + 0.5) * self.cell_m
    }

    fn offset(&self, c: usize, dx: i32, dy: i32) -> Option<usize> {
        let (ix, iy) = self.coords(c);
        let (ix, iy) = (ix as i64 + i64::from(dx), iy as i64 + i64::from(dy));
        (ix >= 0 && iy >= 0 && (ix as usize) < self.nx && (iy as usize) < self.ny)
            .then(|| iy as usize * self.nx + ix as usize)
    }

    /// True when the cell may be entered.
    pub fn passable(&self, c: usize) -> bool {
        self.clearance_mm[c] >= self.inflation_mm
    }

    /// The world point's clearance (m); `None` outside the grid.
    pub fn clearance_m(&self, p: Point2<f64>) -> Option<f64> {
        self.cell_of(p).map(|c| match self.clearance_mm[c] {
            u32::MAX => f64::INFINITY,
            mm => f64::from(mm) / 1000.0,
        })
    }
}
