//! The escape's occupancy grid and its navigation function.
//!
//! # The map
//! For each goal, a grid of `escape.cell` squares covers the box around the start position
//! and the goal, grown by `escape.margin` on every side (at most [`MAX_CELLS`] cells: a larger
//! box gets coarser cells). Every new scan (a scan held between lidar updates is mapped
//! once), each return closer than `escape.map_range` is evidence that its cell is
//! occupied, and so is the segment between two adjacent returns of one cluster (see
//! [`crate::scan`]), so that a wall seen at a grazing angle has no holes; the cells a
//! return's beam crosses before it, up to a cell short of the return, are evidence that
//! they are free. A cell holds its evidence between 0 and [`EVIDENCE_FULL`]: a return adds
//! [`HIT`], a crossing beam takes [`MISS`], and the cell is occupied at [`HIT`] or more. So
//! a single return marks a cell at once, and a cell that later scans see through is cleared:
//! a noisy return in free space, or an obstacle smeared to where it is not by drifting
//! odometry, fades, while a surface hit in every scan stays. Beams without a return are no
//! evidence (a dropped beam looks like one). Cells the escape closes itself (a passage the
//! robot could not pass, see [`super`]) stay occupied until the escape opens them again
//! ([`Grid::reopen`]). Each cell keeps its clearance, the
//! distance between its centre and the nearest occupied cell's centre.
//!
//! # The navigation function
//! A cell is *passable* when its clearance is at least `escape.inflation`. Unknown cells are
//! free (the free-space assumption). The cost to the goal is computed by Dijkstra's algorithm
//! with integer edge costs (10 straight, 14 diagonal, no corner cutting) and a bucket queue,
//! from the passable cells within `escape.inflation` of the goal. Entering a cell whose
//! clearance lies within `escape.band` beyond the inflation costs up to 5× more, so that the
//! path keeps to the middle of a gap. The result has no local minima by construction: every
//! reached cell except the seeds has a neighbour with a lower cost. The middle goal is found
//! by steepest descent from the robot's cell, up to `apf.step_max` away, with the heading of
//! the segment to it; a descent that reaches a seed cell targets the goal pose itself.
//!
//! The field is recomputed when new cells were marked, at most once per `escape.replan`,
//! and right away when the robot's cell has no cost. The search stops once the robot's cell
//! and a margin around it are settled.
//!

use crate::geometry::{Point2, Vector2};
use crate::memory::{MemoryError, Reader, Writer};
use crate::params::table::spec;
use crate::params::{EscapeParams, Range, Spec};

/// The largest grid, in cells (12 bytes each).
pub const MAX_CELLS: usize = 1 << 20;
/// Evidence a return adds to its cell; a cell at this evidence or more is occupied.
pub const HIT: u8 = 3;
/// Evidence a beam that crosses a cell takes from it.
pub const MISS: u8 = 1;
/// The most evidence a cell holds: a surface seen for long is cleared after this many
/// crossings.
pub const EVIDENCE_FULL: u8 = 12;
/// Cost of a straight move, in tenths of a cell.
const STRAIGHT: u32 = 10;
/// Cost of a diagonal move, in tenths of a cell.
const DIAGONAL: u32 = 14;
/// The most a cell in the clearance band multiplies its entry cost by.
const BAND_FACTOR: u32 = 5;
/// No cost yet.
const UNSET: u32 = u32::MAX;
/// Neighbour offsets (dx, dy, cost): four straight, then four diagonal.
const NEIGHBOURS: [(i32, i32, u32); 8] = [
    (1, 0, STRAIGHT),
    (-1, 0, STRAIGHT),
    (0, 1, STRAIGHT),
    (0, -1, STRAIGHT),
    (1, 1, DIAGONAL),
    (-1, 1, DIAGONAL),
    (1, -1, DIAGONAL),
    (-1, -1, DIAGONAL),
];

/// The occupancy grid and its navigation function.
#[derive(Clone, Debug, Default)]
pub struct Grid {
    /// World position of the lower-left corner of cell (0, 0) [m].
    origin: Point2<f64>,
    /// Cell side [m].
    cell_m: f64,
    nx: usize,
    ny: usize,
    /// Passability threshold on the clearance [mm].
    inflation_mm: u32,
    /// Width of the costly band beyond the inflation [mm].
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
    /// Distance from each cell's centre to the nearest occupied cell's centre [mm], capped.
    pub(super) clearance_mm: Vec<u32>,
    /// Cells within `inflation + band` of a cell: (dx, dy, distance [mm]).
    stamp: Vec<(i32, i32, u32)>,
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

/// What a plan was computed from.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PlanInputs {
    /// The map's [`Grid::version`] then.
    version: u64,
    goal: Point2<f64>,
    robot_cell: usize,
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
        let mut stamp = Vec::new();
        for dy in -k..=k {
            for dx in -k..=k {
                let d_mm = (f64::from(dx * dx + dy * dy).sqrt() * cell_m * 1000.0).round() as u32;
                if d_mm <= reach_mm {
                    stamp.push((dx, dy, d_mm));
                }
            }
        }
        let n = nx * ny;
        let mut grid = Self {
            origin,
            cell_m,
            nx,
            ny,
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
            cost: vec![UNSET; n],
            band_costs: Vec::new(),
            plan: None,
            buckets: Vec::new(),
        };
        grid.band_costs = band_table(band_mm);
        grid
    }

    /// The clearance a planned path keeps [m].
    pub(super) fn inflation_m(&self) -> f64 {
        f64::from(self.inflation_mm) / 1000.0
    }

    /// True once a plan was made.
    pub(super) fn has_plan(&self) -> bool {
        self.plan.is_some()
    }

    /// Cell side [m].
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

    fn centre(&self, c: usize) -> Point2<f64> {
        let (ix, iy) = (c % self.nx, c / self.nx);
        self.origin + Vector2::new(ix as f64 + 0.5, iy as f64 + 0.5) * self.cell_m
    }

    fn offset(&self, c: usize, dx: i32, dy: i32) -> Option<usize> {
        let ix = (c % self.nx) as i64 + i64::from(dx);
        let iy = (c / self.nx) as i64 + i64::from(dy);
        (ix >= 0 && iy >= 0 && (ix as usize) < self.nx && (iy as usize) < self.ny)
            .then(|| iy as usize * self.nx + ix as usize)
    }

    /// True when the cell may be entered.
    pub fn passable(&self, c: usize) -> bool {
        self.clearance_mm[c] >= self.inflation_mm
    }

    /// The world point's clearance [m]; `None` outside the grid.
    pub fn clearance_m(&self, p: Point2<f64>) -> Option<f64> {
        self.cell_of(p).map(|c| match self.clearance_mm[c] {
            u32::MAX => f64::INFINITY,
            mm => f64::from(mm) / 1000.0,
        })
    }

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
        let end = self.cell_of(to);
        self.pass_to(from, to, end);
        if let Some(c) = end {
            self.hit(c);
        }
    }

    /// Evidence that cell `c` is occupied; true when it became occupied.
    fn hit(&mut self, c: usize) -> bool {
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
        self.pass_to(from, to, self.cell_of(to));
    }

    /// [`Grid::pass`] with `to`'s cell given.
    fn pass_to(&mut self, from: Point2<f64>, to: Point2<f64>, end: Option<usize>) {
        let d = to - from;
        let len = d.norm();
        let reach = len - self.cell_m;
        if reach.is_nan() || reach <= 0.0 {
            return;
        }
        // In cell units, from the grid's origin.
        let (fx, fy) = (
            (from.x - self.origin.x) / self.cell_m,
            (from.y - self.origin.y) / self.cell_m,
        );
        let (dx, dy) = (d.x / self.cell_m, d.y / self.cell_m);
        let t_end = reach / len;
        let (mut ix, mut iy) = (fx.floor() as i64, fy.floor() as i64);
        let step = |v: f64| if v > 0.0 { 1 } else { -1 };
        let (sx, sy) = (step(dx), step(dy));
        let first = |f: f64, i: i64, s: i64, v: f64| {
            if v == 0.0 {
                f64::INFINITY
            } else {
                ((i + i64::from(s > 0)) as f64 - f) / v
            }
        };
        let (mut tx, mut ty) = (first(fx, ix, sx, dx), first(fy, iy, sy, dy));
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
        let mut t = 0.0;
        while t <= t_end {
            // A negative coordinate wraps to a huge one and fails the same test.
            if (ix as u64) < nx && (iy as u64) < ny {
                let c = iy as usize * self.nx + ix as usize;
                if self.evidence[c] > 0 && c != end {
                    self.evidence[c] = self.evidence[c].saturating_sub(MISS);
                    self.update(c);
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
    fn touch(&mut self, c: usize) {
        if !self.listed[c] {
            self.listed[c] = true;
            self.marks.push(c as u32);
        }
    }

    /// Sets the cell's occupancy from its evidence; true when it became occupied.
    fn update(&mut self, c: usize) -> bool {
        let occ = self.closed[c] || self.evidence[c] >= HIT;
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

    /// [`Grid::refresh`], then the grid.
    pub(super) fn refreshed(&mut self) -> &Self {
        self.refresh();
        self
    }

    /// Recomputes the clearance after cells were freed; [`Grid::plan`] and the escape's
    /// check of a free segment to the goal run it first.
    pub fn refresh(&mut self) {
        if !self.stale {
            return;
        }
        self.stale = false;
        self.clearance_mm.fill(u32::MAX);
        for i in 0..self.marks.len() {
            let c = self.marks[i] as usize;
            if self.occupied[c] {
                self.stamp_clearance(c);
            }
        }
    }

    fn stamp_clearance(&mut self, c: usize) {
        // The cell's coordinates once, not a division per stamp entry.
        let (ix, iy) = ((c % self.nx) as i64, (c / self.nx) as i64);
        let (nx, ny) = (self.nx as u64, self.ny as u64);
        for &(dx, dy, d) in &self.stamp {
            let (x, y) = (ix + i64::from(dx), iy + i64::from(dy));
            // A negative coordinate wraps to a huge one and fails the same test.
            if (x as u64) < nx && (y as u64) < ny {
                let slot = &mut self.clearance_mm[y as usize * self.nx + x as usize];
                *slot = (*slot).min(d);
            }
        }
    }

    /// The cost of entering cell `c` by a straight (`diagonal` false) or a diagonal move:
    /// the base cost, more inside the band ([`band_table`]).
    #[inline]
    fn entry_cost(&self, c: usize, diagonal: bool) -> u32 {
        let beyond = self.clearance_mm[c].saturating_sub(self.inflation_mm);
        match self.band_costs.get(beyond as usize) {
            Some(costs) => costs[usize::from(diagonal)],
            None if diagonal => DIAGONAL,
            None => STRAIGHT,
        }
    }

    /// A diagonal move from `c` by (dx, dy) must not cut a blocked corner.
    fn corner_free(&self, c: usize, dx: i32, dy: i32) -> bool {
        if dx == 0 || dy == 0 {
            return true;
        }
        let a = self.offset(c, dx, 0);
        let b = self.offset(c, 0, dy);
        matches!((a, b), (Some(a), Some(b)) if self.passable(a) && self.passable(b))
    }

    /// Recomputes the cost to `goal` (module docs). Returns the robot cell's cost, or `None`
    /// when the robot's cell (or its passable neighbourhood) cannot reach the goal.
    pub fn plan(&mut self, goal: Point2<f64>, robot: Point2<f64>) -> Option<u32> {
        self.refresh();
        let robot_cell = self.cell_of(robot)?;
        self.plan = Some(PlanInputs {
            version: self.version,
            goal,
            robot_cell,
        });
        self.search(goal, robot_cell);
        self.entry(robot_cell).map(|(_, cost)| cost)
    }

    fn search(&mut self, goal: Point2<f64>, robot_cell: usize) {
        self.cost.fill(UNSET);
        let max_edge = DIAGONAL * BAND_FACTOR;
        // Seeds: passable cells within the inflation of the goal, at their straight-line cost.
        let seed_reach = self.seed_reach_m();
        let k = (seed_reach / self.cell_m).ceil() as i32;
        let max_seed =
            (f64::from(k) * std::f64::consts::SQRT_2 * f64::from(STRAIGHT)).ceil() as u32;
        // A power of two, so that a cost's slot is a mask; more than the largest edge, so
        // that the slots in use never wrap onto each other.
        let ring = (max_edge.max(max_seed) as usize + 1).next_power_of_two();
        let slot_of = |cost: u32| cost as usize & (ring - 1);
        if self.buckets.len() != ring {
            self.buckets = vec![Vec::new(); ring];
        }
        for b in &mut self.buckets {
            b.clear();
        }
        let mut queued = 0usize;
        if let Some(g) = self.cell_of(goal) {
            for dy in -k..=k {
                for dx in -k..=k {
                    let Some(c) = self.offset(g, dx, dy) else {
                        continue;
                    };
                    let d = (self.centre(c) - goal).norm();
                    if d > seed_reach || !self.passable(c) {
                        continue;
                    }
                    let cost = (d / self.cell_m * f64::from(STRAIGHT)).round() as u32;
                    if cost < self.cost[c] {
                        self.cost[c] = cost;
                        self.buckets[slot_of(cost)].push(c as u32);
                        queued += 1;
                    }
                }
            }
        }
        // Stop once the robot's neighbourhood is settled and a margin beyond it.
        let settle_radius = self.entry_radius();
        let (rx, ry) = (robot_cell % self.nx, robot_cell / self.nx);
        let nx = self.nx;
        let mut stop_at = UNSET;
        let mut current: u32 = 0;
        while queued > 0 && current <= stop_at {
            let slot = slot_of(current);
            while let Some(c) = self.buckets[slot].pop() {
                queued -= 1;
                let c = c as usize;
                if self.cost[c] != current {
                    continue; // stale entry
                }
                // The cell's coordinates, by one division.
                let iy = c / nx;
                let ix = c - iy * nx;
                if stop_at == UNSET
                    && ix.abs_diff(rx) <= settle_radius
                    && iy.abs_diff(ry) <= settle_radius
                {
                    stop_at = current + max_edge * (settle_radius as u32 + 10);
                }
                // The straight neighbours (+x, −x, +y, −y, NEIGHBOURS' order) by index
                // arithmetic, and which of them are inside the grid and passable: a diagonal
                // move needs both of the straight cells it passes between (no corner cutting).
                let inside = [ix + 1 < nx, ix > 0, iy + 1 < self.ny, iy > 0];
                let straight = [
                    c.wrapping_add(1),
                    c.wrapping_sub(1),
                    c.wrapping_add(nx),
                    c.wrapping_sub(nx),
                ];
                let mut open = [false; 4];
                for k in 0..4 {
                    open[k] = inside[k] && self.passable(straight[k]);
                }
                // NEIGHBOURS' order: the four straight moves, then (1, 1), (−1, 1), (1, −1),
                // (−1, −1), each given by its x and y straight neighbours.
                const DIAGONALS: [(usize, usize); 4] = [(0, 2), (1, 2), (0, 3), (1, 3)];
                for k in 0..8 {
                    let n = if k < 4 {
                        if !open[k] {
                            continue;
                        }
                        straight[k]
                    } else {
                        let (a, b) = DIAGONALS[k - 4];
                        if !(open[a] && open[b]) {
                            continue;
                        }
                        let n = straight[a].wrapping_add(straight[b]).wrapping_sub(c);
                        if !self.passable(n) {
                            continue;
                        }
                        n
                    };
                    let next = current + self.entry_cost(n, k >= 4);
                    if next < self.cost[n] {
                        self.cost[n] = next;
                        self.buckets[slot_of(next)].push(n as u32);
                        queued += 1;
                    }
                }
            }
            current += 1;
        }
    }

    /// The search starts from the passable cells this close to the goal: the inflation plus
    /// a cell [m].
    fn seed_reach_m(&self) -> f64 {
        f64::from(self.inflation_mm) / 1000.0 + self.cell_m
    }

    /// How far (in cells) from the robot's cell a reached cell may serve as its entry.
    fn entry_radius(&self) -> usize {
        (f64::from(self.inflation_mm) / 1000.0 / self.cell_m).ceil() as usize + 1
    }

    /// The cell the robot descends from: its own when reached, else the cheapest reached cell
    /// near it (the robot may stand inside the inflation). `None`: nothing near is reached.
    fn entry(&self, robot_cell: usize) -> Option<(usize, u32)> {
        if self.cost[robot_cell] != UNSET {
            return Some((robot_cell, self.cost[robot_cell]));
        }
        let r = self.entry_radius() as i32;
        let mut best: Option<(usize, u32)> = None;
        for dy in -r..=r {
            for dx in -r..=r {
                let Some(c) = self.offset(robot_cell, dx, dy) else {
                    continue;
                };
                if self.cost[c] == UNSET {
                    continue;
                }
                let cheb = dx.unsigned_abs().max(dy.unsigned_abs());
                let key = self.cost[c] + STRAIGHT * BAND_FACTOR * cheb;
                if best.is_none_or(|(_, k)| key < k) {
                    best = Some((c, key));
                }
            }
        }
        best
    }

    /// [`Grid::entry`] for the cell holding world point `p`.
    pub(super) fn entry_at(&self, p: Point2<f64>) -> Option<(usize, u32)> {
        self.entry(self.cell_of(p)?)
    }

    /// True when the plan was computed from the current map.
    pub fn fresh(&self) -> bool {
        self.plan.is_some_and(|p| p.version == self.version)
    }

    /// Steepest descent from the robot, up to `step_max_m` away: the target position and
    /// whether it reached a seed (the goal's cells). `None` when the robot has no route.
    pub fn descend(&self, robot: Point2<f64>, step_max_m: f64) -> Option<(Point2<f64>, bool)> {
        let (mut c, _) = self.entry(self.cell_of(robot)?)?;
        let limit = 4 * ((step_max_m / self.cell_m).ceil() as usize + 2);
        for _ in 0..limit {
            if self.cost[c] == 0 || (self.centre(c) - robot).norm() >= step_max_m {
                break;
            }
            let mut next = None;
            let mut best = self.cost[c];
            for &(dx, dy, _) in &NEIGHBOURS {
                let Some(n) = self.offset(c, dx, dy) else {
                    continue;
                };
                if self.cost[n] < best && self.corner_free(c, dx, dy) {
                    best = self.cost[n];
                    next = Some(n);
                }
            }
            match next {
                Some(n) => c = n,
                None => break,
            }
        }
        Some((self.centre(c), self.is_seed(c)))
    }

    /// True for the cells the search starts from: passable, within the inflation (plus a
    /// cell) of the planned goal.
    fn is_seed(&self, c: usize) -> bool {
        self.plan.is_some_and(|p| {
            self.passable(c) && (self.centre(c) - p.goal).norm() <= self.seed_reach_m()
        })
    }

    /// True when every point of segment a–b, sampled every half cell, has at least
    /// `clearance_m` of clearance and lies in the grid.
    pub fn segment_clear(&self, a: Point2<f64>, b: Point2<f64>, clearance_m: f64) -> bool {
        let need = (clearance_m * 1000.0).round().max(0.0) as u32;
        let n = ((b - a).norm() / (0.5 * self.cell_m)).ceil() as usize;
        (0..=n).all(|i| {
            let t = if n == 0 { 0.0 } else { i as f64 / n as f64 };
            self.cell_of(a + (b - a) * t)
                .is_some_and(|c| self.clearance_mm[c] >= need)
        })
    }

    /// Appends the grid (geometry, each touched cell's evidence, the plan and its cost
    /// field) to `w`. The clearance is not stored: [`Grid::load`] recomputes it.
    pub(super) fn save(&self, w: &mut Writer<'_>) {
        w.f64(self.origin.x);
        w.f64(self.origin.y);
        w.f64(self.cell_m);
        w.u64(self.nx as u64);
        w.u64(self.ny as u64);
        w.u64(u64::from(self.inflation_mm));
        w.u64(u64::from(self.band_mm));
        w.u64(self.version);
        w.u64(self.marks.len() as u64);
        for &m in &self.marks {
            w.u32(m);
            let c = m as usize;
            w.u32(u32::from(self.evidence[c]) | (u32::from(self.closed[c]) << 8));
        }
        match self.plan {
            Some(p) => {
                w.u64(p.version);
                w.f64(p.goal.x);
                w.f64(p.goal.y);
                w.u64(p.robot_cell as u64);
                let reached: Vec<usize> = (0..self.cost.len())
                    .filter(|&c| self.cost[c] != UNSET)
                    .collect();
                w.u64(reached.len() as u64);
                for c in reached {
                    w.u32(c as u32);
                    w.u32(self.cost[c]);
                }
            }
            None => w.u64(u64::MAX),
        }
    }

    /// Reads a grid written by [`Grid::save`].
    pub(super) fn load(r: &mut Reader<'_>) -> Result<Self, MemoryError> {
        let origin = Point2::new(r.f64()?, r.f64()?);
        let cell_m = r.f64()?;
        let nx = r.u64()? as usize;
        let ny = r.u64()? as usize;
        let inflation_mm = r.u64_as_u32("escape inflation out of range")?;
        let band_mm = r.u64_as_u32("escape band out of range")?;
        // Within the parameter table's ranges of `escape.inflation`, `escape.band` and (from
        // below: a large box coarsens its cells) `escape.cell`, so that a state cannot ask
        // for tables larger than the parameters allow.
        let range = |name| spec(name).and_then(Spec::range);
        let accepts =
            |name, mm: u32| range(name).is_some_and(|r| r.accepts(f64::from(mm) / 1000.0));
        if !(accepts("escape.inflation", inflation_mm) && accepts("escape.band", band_mm)) {
            return Err(MemoryError::Invalid(
                "escape inflation or band out of range",
            ));
        }
        let fine_enough =
            matches!(range("escape.cell"), Some(Range::Closed(lo, _)) if cell_m >= lo);
        if !((origin.x.is_finite() && origin.y.is_finite()) && cell_m.is_finite() && fine_enough)
            || nx == 0
            || ny == 0
            || nx.saturating_mul(ny) > MAX_CELLS
        {
            return Err(MemoryError::Invalid("escape grid geometry"));
        }
        let mut g = Self::with_geometry(origin, cell_m, nx, ny, inflation_mm, band_mm);
        let version = r.u64()?;
        let count = r.u64()? as usize;
        if count > g.occupied.len() {
            return Err(MemoryError::Invalid(
                "escape grid holds more marks than cells",
            ));
        }
        for _ in 0..count {
            let c = r.u32()? as usize;
            let v = r.u32()?;
            let (evidence, closed) = ((v & 0xff) as u8, v >> 8);
            if c >= g.occupied.len() || g.listed[c] || evidence > EVIDENCE_FULL || closed > 1 {
                return Err(MemoryError::Invalid(
                    "escape grid cell is out of range, repeated or invalid",
                ));
            }
            g.touch(c);
            g.evidence[c] = evidence;
            g.closed[c] = closed == 1;
            g.update(c);
        }
        g.refresh();
        g.version = version;
        let plan_version = r.u64()?;
        if plan_version != u64::MAX {
            let goal = Point2::new(r.f64()?, r.f64()?);
            let robot_cell = r.u64()? as usize;
            if plan_version > version || robot_cell >= g.occupied.len() {
                return Err(MemoryError::Invalid(
                    "escape plan refers to a map or a cell that does not exist",
                ));
            }
            g.plan = Some(PlanInputs {
                version: plan_version,
                goal,
                robot_cell,
            });
            let reached = r.u64()? as usize;
            if reached > g.cost.len() {
                return Err(MemoryError::Invalid(
                    "escape plan reaches more cells than exist",
                ));
            }
            for _ in 0..reached {
                let c = r.u32()? as usize;
                let cost = r.u32()?;
                if c >= g.cost.len() || cost == UNSET {
                    return Err(MemoryError::Invalid("escape plan cell out of range"));
                }
                g.cost[c] = cost;
            }
        }
        Ok(g)
    }
}

/// The entry costs of a straight and of a diagonal move into a cell whose clearance lies
/// `beyond` mm beyond the inflation, for each `beyond` in [0, `band_mm`): linear from
/// [`BAND_FACTOR`]× at the inflation edge to 1× at the band's outer edge, rounded down,
/// base + ⌊(BAND_FACTOR − 1)·base·(band − beyond) / band⌋. Each quotient is carried from
/// the previous one with its remainder, without a division per entry: a new goal builds a
/// new grid, and the band may be 5,000 mm.
fn band_table(band_mm: u32) -> Vec<[u32; 2]> {
    let mut out = vec![[0; 2]; band_mm as usize];
    for (k, base) in [STRAIGHT, DIAGONAL].into_iter().enumerate() {
        // At beyond = 0 the numerator is (BAND_FACTOR − 1)·base·band: quotient
        // (BAND_FACTOR − 1)·base, remainder 0. Each later entry takes (BAND_FACTOR − 1)·base
        // from the numerator.
        let drop = i64::from((BAND_FACTOR - 1) * base);
        let (mut q, mut r) = (drop, 0i64);
        for entry in &mut out {
            entry[k] = base + q as u32;
            r -= drop;
            while r < 0 {
                r += i64::from(band_mm);
                q -= 1;
            }
        }
    }
    out
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// The escape settings of the tests: the defaults with a 2.5 m margin.
    pub(crate) fn params() -> EscapeParams {
        EscapeParams {
            margin_m: 2.5,
            ..EscapeParams::default()
        }
    }

    /// A wall from (2, −1.5) to (2, 1.5) between the robot at the origin and a goal at (4, 0).
    fn walled() -> Grid {
        let mut g = Grid::new(Point2::new(0.0, 0.0), Point2::new(4.0, 0.0), &params());
        for i in 0..=60 {
            g.mark(Point2::new(2.0, -1.5 + 0.05 * f64::from(i)));
        }
        g
    }

    #[test]
    fn the_field_leads_around_a_wall_without_local_minima() {
        let mut g = walled();
        let robot = Point2::new(0.0, 0.0);
        let goal = Point2::new(4.0, 0.0);
        assert!(g.plan(goal, robot).is_some());
        // Every reached cell but the seeds has a strictly lower neighbour.
        for c in 0..g.cost.len() {
            if g.cost[c] == UNSET || g.is_seed(c) {
                continue;
            }
            let lower = NEIGHBOURS.iter().any(|&(dx, dy, _)| {
                g.offset(c, dx, dy)
                    .is_some_and(|n| g.cost[n] < g.cost[c] && g.corner_free(c, dx, dy))
            });
            assert!(lower || g.cost[c] == 0, "cell {c} is a local minimum");
        }
        // Following the descent reaches the goal, passing around the wall's ends.
        let mut p = robot;
        let mut max_abs_y: f64 = 0.0;
        for _ in 0..200 {
            let (t, seed) = g.descend(p, 0.5).unwrap();
            assert!(
                g.segment_clear(p, t, 0.1),
                "step {p:?} → {t:?} crosses the wall"
            );
            p = t;
            max_abs_y = max_abs_y.max(p.y.abs());
            if seed {
                break;
            }
        }
        assert!((p - goal).norm() < 0.4, "ended at {p:?}");
        assert!(max_abs_y > 1.5, "the path goes round the wall: {max_abs_y}");
    }

    #[test]
    fn an_enclosed_goal_is_unreachable() {
        let mut g = Grid::new(Point2::new(0.0, 0.0), Point2::new(4.0, 0.0), &params());
        // A closed box 1 m × 1 m around the goal.
        for i in 0..=20 {
            let t = -0.5 + 0.05 * f64::from(i);
            for p in [
                Point2::new(3.5, t),
                Point2::new(4.5, t),
                Point2::new(4.0 + t, -0.5),
                Point2::new(4.0 + t, 0.5),
            ] {
                g.mark(p);
            }
        }
        assert_eq!(g.plan(Point2::new(4.0, 0.0), Point2::new(0.0, 0.0)), None);
        assert_eq!(g.descend(Point2::new(0.0, 0.0), 0.5), None);
    }

    #[test]
    fn cells_seen_through_are_cleared_and_surfaces_and_closures_stay() {
        let mut g = Grid::new(Point2::new(0.0, 0.0), Point2::new(4.0, 0.0), &params());
        let lidar = Point2::new(0.0, 0.0);
        // A noisy return 1 m ahead, then a beam through it that returns at the wall, 3 m.
        let noise = Point2::new(1.0, 0.02);
        let wall = Point2::new(3.0, 0.02);
        assert!(g.mark(noise));
        let clear_before = g.clearance_m(Point2::new(1.0, 0.3)).unwrap();
        assert!(clear_before < 0.35);
        g.pass(lidar, wall);
        g.mark(wall);
        assert!(
            !g.occupied[g.cell_of(noise).unwrap()],
            "seen through: cleared"
        );
        g.refresh();
        assert!(
            g.clearance_m(Point2::new(1.0, 0.3)).unwrap() > clear_before,
            "its clearance is gone with it"
        );
        // A surface seen in many scans outlasts a few grazing crossings.
        for _ in 0..10 {
            g.mark(wall);
        }
        for _ in 0..5 {
            g.pass(Point2::new(2.0, -2.0), Point2::new(4.0, 2.0));
        }
        assert!(g.occupied[g.cell_of(wall).unwrap()]);
        // A closed cell stays closed whatever crosses it.
        let gate = Point2::new(2.0, 1.0);
        g.close(gate);
        for _ in 0..20 {
            g.pass(Point2::new(2.0, 0.0), Point2::new(2.0, 2.0));
        }
        assert!(g.occupied[g.cell_of(gate).unwrap()]);
        // The evidence survives a save and load.
        let mut bytes = Vec::new();
        g.save(&mut Writer(&mut bytes));
        let back = Grid::load(&mut Reader::new(&bytes)).unwrap();
        assert_eq!(back.occupied, g.occupied);
        assert_eq!(back.evidence, g.evidence);
        assert_eq!(back.clearance_mm, g.clearance_mm);
        assert_eq!(back.occupied_count(), g.occupied_count());
        // Reopened, the closed cell is as its evidence says: free, since beams crossed it.
        assert!(g.reopen());
        assert!(!g.occupied[g.cell_of(gate).unwrap()]);
        assert!(g.occupied[g.cell_of(wall).unwrap()], "evidence stays");
        assert!(!g.reopen(), "nothing left to reopen");
    }

    #[test]
    fn the_band_table_is_the_formula() {
        for band in [1, 2, 7, 55, 300, 4999, 5000] {
            let t = band_table(band);
            assert_eq!(t.len(), band as usize);
            for (beyond, costs) in t.iter().enumerate() {
                let beyond = beyond as u32;
                for (k, base) in [STRAIGHT, DIAGONAL].into_iter().enumerate() {
                    let want = base + (BAND_FACTOR - 1) * base * (band - beyond) / band;
                    assert_eq!(costs[k], want, "band {band} beyond {beyond} base {base}");
                }
            }
        }
    }

    #[test]
    fn a_state_cannot_ask_for_tables_beyond_the_parameters_bounds() {
        let g = walled();
        let mut bytes = Vec::new();
        g.save(&mut Writer(&mut bytes));
        assert!(Grid::load(&mut Reader::new(&bytes)).is_ok());
        // origin x, y, cell, nx, ny (8 bytes each), then inflation and band [mm].
        for (at, value) in [(40, 5001u64), (48, 4_000_000_000)] {
            let mut bad = bytes.clone();
            bad[at..at + 8].copy_from_slice(&value.to_le_bytes());
            assert!(Grid::load(&mut Reader::new(&bad)).is_err(), "{at}: {value}");
        }
        let mut tiny = bytes.clone();
        tiny[16..24].copy_from_slice(&1e-9f64.to_le_bytes());
        assert!(Grid::load(&mut Reader::new(&tiny)).is_err(), "a 1 nm cell");
    }

    #[test]
    fn huge_boxes_get_coarser_cells() {
        let g = Grid::new(
            Point2::new(0.0, 0.0),
            Point2::new(1000.0, 1000.0),
            &params(),
        );
        assert!(g.nx * g.ny <= MAX_CELLS);
        assert!(g.cell_m > 0.9);
    }
}
