//! The escape's occupancy grid and its navigation function.
//!
//! # The map
//! For each goal, a grid of `escape.cell` squares covers the box around the start position
//! and the goal, grown by `escape.margin` on every side (at most [`MAX_CELLS`] cells: a larger
//! box gets coarser cells). Every new scan (a scan held between lidar updates is mapped
//! once), each return closer than `escape.map_range` marks its
//! cell occupied, and so does the segment between two adjacent returns of one cluster (see
//! [`crate::scan`]), so that a wall seen at a grazing angle has no holes. Cells are never
//! cleared: the worlds are static. Each cell keeps its clearance, the distance between its
//! centre and the nearest occupied cell's centre.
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
use crate::params::EscapeParams;

/// The largest grid, in cells (8 bytes each).
pub const MAX_CELLS: usize = 1 << 20;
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
    /// Occupied cells, in the order they were marked.
    pub(super) marks: Vec<u32>,
    /// Distance from each cell's centre to the nearest occupied cell's centre [mm], capped.
    pub(super) clearance_mm: Vec<u32>,
    /// Cells within `inflation + band` of a cell: (dx, dy, distance [mm]).
    stamp: Vec<(i32, i32, u32)>,
    /// Cost to the goal, in tenths of a cell; [`UNSET`] where not reached.
    pub(super) cost: Vec<u32>,
    /// The inputs of the last plan: marks used, goal, robot cell. `None`: no plan.
    plan: Option<PlanInputs>,
    /// Bucket queue, scratch.
    buckets: Vec<Vec<u32>>,
}

/// What a plan was computed from, so that it can be recomputed after a restore.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PlanInputs {
    marks: usize,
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
        Self {
            origin,
            cell_m,
            nx,
            ny,
            inflation_mm,
            band_mm,
            occupied: vec![false; n],
            marks: Vec::new(),
            clearance_mm: vec![u32::MAX; n],
            stamp,
            cost: vec![UNSET; n],
            plan: None,
            buckets: Vec::new(),
        }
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
        self.marks.len()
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

    /// Marks the cell holding `p` occupied. Returns true when it was new.
    pub fn mark(&mut self, p: Point2<f64>) -> bool {
        let Some(c) = self.cell_of(p) else {
            return false;
        };
        if self.occupied[c] {
            return false;
        }
        self.occupied[c] = true;
        self.marks.push(c as u32);
        self.stamp_clearance(c);
        true
    }

    fn stamp_clearance(&mut self, c: usize) {
        for i in 0..self.stamp.len() {
            let (dx, dy, d) = self.stamp[i];
            if let Some(n) = self.offset(c, dx, dy) {
                let slot = &mut self.clearance_mm[n];
                *slot = (*slot).min(d);
            }
        }
    }

    /// The cost of entering cell `c` on a move of base cost `base`.
    fn entry_cost(&self, c: usize, base: u32) -> u32 {
        let clear = self.clearance_mm[c];
        let beyond = clear.saturating_sub(self.inflation_mm);
        if self.band_mm == 0 || beyond >= self.band_mm {
            return base;
        }
        // Linear from BAND_FACTOR× at the inflation edge to 1× at the band's outer edge.
        let extra = (BAND_FACTOR - 1) * base * (self.band_mm - beyond) / self.band_mm;
        base + extra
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
        let robot_cell = self.cell_of(robot)?;
        self.plan = Some(PlanInputs {
            marks: self.marks.len(),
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
        let ring = (max_edge.max(max_seed) + 1) as usize;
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
                        self.buckets[cost as usize % ring].push(c as u32);
                        queued += 1;
                    }
                }
            }
        }
        // Stop once the robot's neighbourhood is settled and a margin beyond it.
        let settle_radius = self.entry_radius();
        let mut stop_at = UNSET;
        let mut current: u32 = 0;
        while queued > 0 && current <= stop_at {
            let slot = current as usize % ring;
            while let Some(c) = self.buckets[slot].pop() {
                queued -= 1;
                let c = c as usize;
                if self.cost[c] != current {
                    continue; // stale entry
                }
                if stop_at == UNSET && self.near(c, robot_cell, settle_radius) {
                    stop_at = current + max_edge * (settle_radius as u32 + 10);
                }
                for &(dx, dy, base) in &NEIGHBOURS {
                    let Some(n) = self.offset(c, dx, dy) else {
                        continue;
                    };
                    if !self.passable(n) || !self.corner_free(c, dx, dy) {
                        continue;
                    }
                    let next = current + self.entry_cost(n, base);
                    if next < self.cost[n] {
                        self.cost[n] = next;
                        self.buckets[next as usize % ring].push(n as u32);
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

    fn near(&self, a: usize, b: usize, r: usize) -> bool {
        let (ax, ay) = (a % self.nx, a / self.nx);
        let (bx, by) = (b % self.nx, b / self.nx);
        ax.abs_diff(bx) <= r && ay.abs_diff(by) <= r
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

    /// True when the plan was computed from the whole current map.
    pub fn fresh(&self) -> bool {
        self.plan.is_some_and(|p| p.marks == self.marks.len())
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

    /// Appends the grid (geometry, marks, plan inputs) to `w`. The clearance and the plan
    /// are not stored: [`Grid::load`] recomputes them from the marks.
    pub(super) fn save(&self, w: &mut Writer<'_>) {
        w.f64(self.origin.x);
        w.f64(self.origin.y);
        w.f64(self.cell_m);
        w.u64(self.nx as u64);
        w.u64(self.ny as u64);
        w.u64(u64::from(self.inflation_mm));
        w.u64(u64::from(self.band_mm));
        match self.plan {
            Some(p) => {
                w.u64(p.marks as u64);
                w.f64(p.goal.x);
                w.f64(p.goal.y);
                w.u64(p.robot_cell as u64);
            }
            None => w.u64(u64::MAX),
        }
        w.u64(self.marks.len() as u64);
        for &m in &self.marks {
            w.u32(m);
        }
    }

    /// Reads a grid written by [`Grid::save`], replaying its marks and plan.
    pub(super) fn load(r: &mut Reader<'_>) -> Result<Self, MemoryError> {
        let origin = Point2::new(r.f64()?, r.f64()?);
        let cell_m = r.f64()?;
        let nx = r.u64()? as usize;
        let ny = r.u64()? as usize;
        let inflation_mm = r.u64_as_u32("escape inflation out of range")?;
        let band_mm = r.u64_as_u32("escape band out of range")?;
        if !((origin.x.is_finite() && origin.y.is_finite()) && cell_m.is_finite() && cell_m > 0.0)
            || nx == 0
            || ny == 0
            || nx.saturating_mul(ny) > MAX_CELLS
        {
            return Err(MemoryError::Invalid("escape grid geometry"));
        }
        let plan_marks = r.u64()?;
        let plan = if plan_marks == u64::MAX {
            None
        } else {
            Some(PlanInputs {
                marks: plan_marks as usize,
                goal: Point2::new(r.f64()?, r.f64()?),
                robot_cell: r.u64()? as usize,
            })
        };
        let count = r.u64()? as usize;
        let mut g = Self::with_geometry(origin, cell_m, nx, ny, inflation_mm, band_mm);
        if count > g.occupied.len() {
            return Err(MemoryError::Invalid(
                "escape grid holds more marks than cells",
            ));
        }
        if plan.is_some_and(|p| p.marks > count || p.robot_cell >= g.occupied.len()) {
            return Err(MemoryError::Invalid(
                "escape plan refers to marks or cells that do not exist",
            ));
        }
        let mut marks = Vec::with_capacity(count);
        for _ in 0..count {
            let m = r.u32()? as usize;
            if m >= g.occupied.len() || g.occupied[m] {
                return Err(MemoryError::Invalid(
                    "escape grid mark is out of range or repeated",
                ));
            }
            g.occupied[m] = true;
            marks.push(m);
        }
        // Replay: the plan saw exactly its first `marks` marks.
        for i in 0..=count {
            if let Some(p) = plan.filter(|p| p.marks == i) {
                g.plan = Some(p);
                g.search(p.goal, p.robot_cell);
            }
            if let Some(&m) = marks.get(i) {
                g.marks.push(m as u32);
                g.stamp_clearance(m);
            }
        }
        Ok(g)
    }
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
