//! The map: each cell's evidence of being occupied, from the scans.
//! For each goal, a grid of `escape.cell` squares covers the box around the start position
//! and the goal, grown by `escape.margin` on every side (at most [`MAX_CELLS`] cells: a larger
//! box gets coarser cells). Every new scan (a scan held between lidar updates is mapped
//! once), each return closer than `escape.map_range` is evidence that its cell is
//! occupied, and so is the segment between two adjacent returns of one cluster (see
//! [`crate::scan`]), so that a wall seen at a grazing angle has no holes; the cells a
//! return's beam crosses before it, up to a cell short of the return and within
//! `escape.clear_depth` of that point, are evidence that they are free. A cell holds its
//! evidence between 0 and [`EVIDENCE_FULL`]: a return adds [`HIT`], a crossing beam takes
//! [`MISS`], and the cell is occupied at [`HIT`] or more. So
//! a single return marks a cell at once, and a cell that later scans see through is cleared:
//! a noisy return in free space, or an obstacle smeared to where it is not by drifting
//! odometry, fades, while a surface hit in every scan stays. Beams without a return are no
//! evidence (a dropped beam looks like one). Cells the escape closes itself (a passage the
//! robot could not pass, see [`super`]) stay occupied until the escape opens them again
//! ([`Grid::reopen`]). Each cell keeps its clearance, the
//! distance between its centre and the nearest occupied cell's centre.

use super::Grid;
use crate::geometry::Point2;

/// Where beams start, in a grid's cells ([`Grid::beam_origin`]): worked out once for all the
/// beams of a scan.
#[derive(Clone, Copy, Debug)]
pub struct BeamOrigin {
    /// The start (m).
    from: Point2<f64>,
    /// The start in cell units from the grid's origin.
    fx: f64,
    fy: f64,
    /// The start's cell.
    ix: i64,
    iy: i64,
}

/// Evidence a return adds to its cell; a cell at this evidence or more is occupied.
pub const HIT: u8 = 3;

/// True when `evidence` alone makes a cell occupied (a closed cell is occupied whatever it is).
#[inline]
fn occupies(evidence: u8) -> bool {
    evidence >= HIT
}
/// Evidence a beam that crosses a cell takes from it.
pub const MISS: u8 = 1;
/// The most evidence a cell holds: a surface seen for long is cleared after this many
/// crossings.
pub const EVIDENCE_FULL: u8 = 12;

impl Grid {
    /// A return at `p`: evidence that its cell is occupied. Returns true when the cell
    /// became occupied.
    pub fn mark(&mut self, p: Point2<f64>) -> bool {
        match self.cell_of(p) {
            Some(c) => self.hit(c),
            None => false,
        }
    }

    /// A beam from `from` that returned at `to`: [`Grid::pass`], then [`Grid::mark`] at
    /// `to`, finding `to`'s cell once.
    pub fn observe(&mut self, from: Point2<f64>, to: Point2<f64>) {
        self.observe_from(&self.beam_origin(from), to, f64::INFINITY);
    }

    /// [`Grid::observe`] of a beam from `origin`, which the beams of one scan share, that
    /// takes evidence only from the cells within `clear_depth_m` (m) of the point where
    /// [`Grid::pass`] stops.
    pub fn observe_from(&mut self, origin: &BeamOrigin, to: Point2<f64>, clear_depth_m: f64) {
        let end = self.cell_of(to);
        self.pass_to(origin, to, end, clear_depth_m);
        if let Some(c) = end {
            self.hit(c);
        }
    }

    /// Where beams from `from` start, in this grid's cells.
    pub fn beam_origin(&self, from: Point2<f64>) -> BeamOrigin {
        // In cell units, from the grid's origin.
        let (fx, fy) = (
            (from.x - self.origin.x) / self.cell_m,
            (from.y - self.origin.y) / self.cell_m,
        );
        BeamOrigin {
            from,
            fx,
            fy,
            ix: fx.floor() as i64,
            iy: fy.floor() as i64,
        }
    }

    /// Evidence that cell `c` is occupied; true when it became occupied.
    pub(super) fn hit(&mut self, c: usize) -> bool {
        self.touch(c);
        self.evidence[c] = self.evidence[c].saturating_add(HIT).min(EVIDENCE_FULL);
        self.update(c)
    }

    /// Closes the cell holding `p` (a passage the robot could not pass): occupied whatever
    /// beams say, until [`Grid::reopen`].
    pub fn close(&mut self, p: Point2<f64>) -> bool {
        let Some(c) = self.cell_of(p) else {
            return false;
        };
        self.touch(c);
        self.closed[c] = true;
        self.update(c)
    }

    /// Reopens every cell [`Grid::close`] closed; true when there was one.
    pub fn reopen(&mut self) -> bool {
        let mut any = false;
        for i in 0..self.marks.len() {
            let c = self.marks[i] as usize;
            if self.closed[c] {
                self.closed[c] = false;
                self.update(c);
                any = true;
            }
        }
        any
    }

    /// A beam from `from` that returned at `to`: the cells it crosses up to a cell short of
    /// `to`, never `to`'s own, lose evidence. The cells are visited once each, in order, by
    /// a grid traversal (Amanatides & Woo 1987).
    pub fn pass(&mut self, from: Point2<f64>, to: Point2<f64>) {
        self.pass_to(&self.beam_origin(from), to, self.cell_of(to), f64::INFINITY);
    }

    /// [`Grid::pass`] from `origin`, with `to`'s cell given, over the last `depth_m` (m) of
    /// the beam before the point a cell short of `to` (the whole beam when it is shorter
    /// than that); nothing when `depth_m` is 0.
    pub(super) fn pass_to(
        &mut self,
        origin: &BeamOrigin,
        to: Point2<f64>,
        end: Option<usize>,
        depth_m: f64,
    ) {
        let d = to - origin.from;
        let len = d.norm();
        let reach = len - self.cell_m;
        if reach.is_nan() || reach <= 0.0 || depth_m.is_nan() || depth_m <= 0.0 {
            return;
        }
        let (dx, dy) = (d.x / self.cell_m, d.y / self.cell_m);
        // The traversal starts at the beam parameter `t0`: where the last `depth_m` begin, in
        // that point's cell, or 0 at the origin, in the cell the scan's beams share.
        let BeamOrigin { fx, fy, ix, iy, .. } = *origin;
        let (t0, fx, fy, mut ix, mut iy) = if reach > depth_m {
            let t0 = (reach - depth_m) / len;
            let (fx, fy) = (fx + dx * t0, fy + dy * t0);
            (t0, fx, fy, fx.floor() as i64, fy.floor() as i64)
        } else {
            (0.0, fx, fy, ix, iy)
        };
        let t_end = reach / len;
        let step = |v: f64| if v > 0.0 { 1 } else { -1 };
        let (sx, sy) = (step(dx), step(dy));
        let first = |f: f64, i: i64, s: i64, v: f64| {
            if v == 0.0 {
                f64::INFINITY
            } else {
                ((i + i64::from(s > 0)) as f64 - f) / v
            }
        };
        // Adding t0 = 0 changes no value (at most the sign of a zero, which no comparison
        // sees).
        let (mut tx, mut ty) = (t0 + first(fx, ix, sx, dx), t0 + first(fy, iy, sy, dy));
        let mut t = t0;
        let (ddx, ddy) = (
            if dx == 0.0 {
                f64::INFINITY
            } else {
                1.0 / dx.abs()
            },
            if dy == 0.0 {
                f64::INFINITY
            } else {
                1.0 / dy.abs()
            },
        );
        let (nx, ny) = (self.nx as u64, self.ny as u64);
        let end = end.unwrap_or(usize::MAX);
        while t <= t_end {
            // A negative coordinate wraps to a huge one and fails the same test.
            if (ix as u64) < nx && (iy as u64) < ny {
                let c = iy as usize * self.nx + ix as usize;
                let e = self.evidence[c];
                if e > 0 && c != end {
                    let after = e.saturating_sub(MISS);
                    self.evidence[c] = after;
                    // The occupancy follows the evidence ([`Grid::update`]): it can only
                    // change where the evidence stops occupying the cell.
                    if occupies(e) && !occupies(after) {
                        self.update(c);
                    }
                }
            }
            if tx < ty {
                t = tx;
                tx += ddx;
                ix += sx;
            } else {
                t = ty;
                ty += ddy;
                iy += sy;
            }
        }
    }

    /// Remembers a cell that holds evidence, for saving.
    pub(super) fn touch(&mut self, c: usize) {
        if !self.listed[c] {
            self.listed[c] = true;
            self.marks.push(c as u32);
        }
    }

    /// Sets the cell's occupancy from its evidence; true when it became occupied.
    pub(super) fn update(&mut self, c: usize) -> bool {
        let occ = self.closed[c] || occupies(self.evidence[c]);
        if occ == self.occupied[c] {
            return false;
        }
        self.occupied[c] = occ;
        self.version += 1;
        if occ {
            self.occupied_count += 1;
            self.stamp_clearance(c);
        } else {
            // Recomputed when the map is next planned on ([`Grid::refresh`]): freeing cells
            // one by one would cost a neighbourhood search each. Until then the clearance of
            // the cells around a freed one is too small, never too large: the map errs on
            // the side of caution.
            self.occupied_count -= 1;
            self.stale = true;
        }
        occ
    }
}
