//! The navigation function.
//! A cell is *passable* when its clearance is at least `escape.inflation`. Unknown cells are
//! free (the free-space assumption). The cost to the goal is computed by a best-first search
//! with integer edge costs (10 straight, 14 diagonal, no corner cutting) and a bucket queue,
//! from the passable cells within `escape.inflation` of the goal. Entering a cell whose
//! clearance lies within `escape.band` beyond the inflation costs up to 5× more, so that the
//! path keeps to the middle of a gap. The result has no local minima by construction: every
//! reached cell except the seeds has a neighbour with a lower cost. The middle goal is found
//! by steepest descent from the robot's cell, up to `apf.step_max` away, with the heading of
//! the segment to it; a descent that reaches a seed cell targets the goal pose itself.
//!
//! The field is recomputed when new cells were marked, at most once per `escape.replan`,
//! and right away when the robot's cell has no cost. The search is A* from the goal toward
//! the robot's cell (the octile distance to it is the heuristic, which no move beats). It
//! stops once the robot's cell is settled: a descent starts there and only enters cells of
//! lower cost. When the robot's cell is not passable (the robot stands inside the
//! inflation), the descent starts from the cheapest reached cell near it, so the search
//! goes on until the robot's neighbourhood is reached, with a margin that settles its
//! cells. A cell it reached but did not settle keeps a cost that a neighbour's settled one
//! gave it, so the field still has no local minima.

use super::Grid;
use crate::geometry::Point2;

/// Cost of a straight move, in tenths of a cell.
pub(super) const STRAIGHT: u32 = 10;
/// Cost of a diagonal move, in tenths of a cell.
pub(super) const DIAGONAL: u32 = 14;
/// The most a cell in the clearance band multiplies its entry cost by.
pub(super) const BAND_FACTOR: u32 = 5;
/// No cost yet.
pub(super) const UNSET: u32 = u32::MAX;
/// Neighbour offsets (dx, dy, cost): four straight, then four diagonal.
pub(super) const NEIGHBOURS: [(i32, i32, u32); 8] = [
    (1, 0, STRAIGHT),
    (-1, 0, STRAIGHT),
    (0, 1, STRAIGHT),
    (0, -1, STRAIGHT),
    (1, 1, DIAGONAL),
    (-1, 1, DIAGONAL),
    (1, -1, DIAGONAL),
    (-1, -1, DIAGONAL),
];

/// What a plan was computed from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct PlanInputs {
    /// The map's [`Grid::version`] then.
    pub(super) version: u64,
    /// The goal position (m).
    pub(super) goal: Point2<f64>,
    /// The robot's cell.
    pub(super) robot_cell: usize,
}

impl Grid {
    /// True once a plan was made.
    pub(in crate::escape) fn has_plan(&self) -> bool {
        self.plan.is_some()
    }

    /// The cost of entering cell `c` by a straight (`diagonal` false) or a diagonal move:
    /// the base cost, more inside the band ([`band_table`]).
    #[inline]
    pub(super) fn entry_cost(&self, c: usize, diagonal: bool) -> u32 {
        let beyond = self.clearance_mm[c].saturating_sub(self.inflation_mm);
        match self.band_costs.get(beyond as usize) {
            Some(costs) => costs[usize::from(diagonal)],
            None if diagonal => DIAGONAL,
            None => STRAIGHT,
        }
    }

    /// A diagonal move from `c` by (dx, dy) must not cut a blocked corner.
    pub(super) fn corner_free(&self, c: usize, dx: i32, dy: i32) -> bool {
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

    pub(super) fn search(&mut self, goal: Point2<f64>, robot_cell: usize) {
        self.cost.fill(UNSET);
        let max_edge = DIAGONAL * BAND_FACTOR;
        let nx = self.nx;
        let (rx, ry) = self.coords(robot_cell);
        // A* toward the robot: a cell is queued by its cost plus the octile distance to the
        // robot's cell, a lower bound of the rest that no move can beat (every entry costs
        // at least its base), so each popped cell's cost is final.
        let octile = |ix: usize, iy: usize| {
            let (dx, dy) = (ix.abs_diff(rx), iy.abs_diff(ry));
            let (lo, hi) = (dx.min(dy) as u32, dx.max(dy) as u32);
            DIAGONAL * lo + STRAIGHT * (hi - lo)
        };
        // Seeds: passable cells within the inflation of the goal, at their straight-line cost.
        let seed_reach = self.seed_reach_m();
        let k = (seed_reach / self.cell_m).ceil() as i32;
        let max_seed =
            (f64::from(k) * std::f64::consts::SQRT_2 * f64::from(STRAIGHT)).ceil() as u32;
        // A power of two, so that a key's slot is a mask; more than a key can rise in one
        // move (an entry plus the move's change of the distance) and than the seeds' keys
        // can differ (their costs, and distances to the robot of cells within k of the
        // goal's), so that the slots in use never wrap onto each other.
        let seed_spread = max_seed + DIAGONAL * 2 * k as u32;
        let ring = ((max_edge + DIAGONAL).max(seed_spread) as usize + 1).next_power_of_two();
        let slot_of = |key: u32| key as usize & (ring - 1);
        if self.buckets.len() != ring {
            self.buckets = vec![Vec::new(); ring];
        }
        for b in &mut self.buckets {
            b.clear();
        }
        let mut queued = 0usize;
        let mut first = UNSET;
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
                    let (ix, iy) = self.coords(c);
                    let key = cost + octile(ix, iy);
                    self.cost[c] = cost;
                    self.buckets[slot_of(key)].push(c as u32);
                    queued += 1;
                    first = first.min(key);
                }
            }
        }
        // Stop once the robot's cell is settled, or else once its neighbourhood is reached,
        // with a margin for the neighbourhood's cells (module docs).
        let settle_radius = self.entry_radius();
        let mut stop_at = UNSET;
        let mut current = first;
        while queued > 0 && current <= stop_at {
            let slot = slot_of(current);
            while let Some(c) = self.buckets[slot].pop() {
                queued -= 1;
                let c = c as usize;
                let (ix, iy) = self.coords(c);
                let here = self.cost[c];
                if here + octile(ix, iy) != current {
                    continue; // stale entry
                }
                if stop_at == UNSET
                    && ix.abs_diff(rx) <= settle_radius
                    && iy.abs_diff(ry) <= settle_radius
                {
                    stop_at = current + max_edge * settle_radius as u32;
                }
                if c == robot_cell {
                    // Its cost is final: the rest of this key's bucket, then stop.
                    stop_at = current;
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
                    let next = here + self.entry_cost(n, k >= 4);
                    if next < self.cost[n] {
                        self.cost[n] = next;
                        let (dx, dy) = (NEIGHBOURS[k].0 as isize, NEIGHBOURS[k].1 as isize);
                        let h = octile(ix.wrapping_add_signed(dx), iy.wrapping_add_signed(dy));
                        self.buckets[slot_of(next + h)].push(n as u32);
                        queued += 1;
                    }
                }
            }
            current += 1;
        }
    }

    /// The search starts from the passable cells this close to the goal: the inflation plus
    /// a cell (m).
    pub(super) fn seed_reach_m(&self) -> f64 {
        f64::from(self.inflation_mm) / 1000.0 + self.cell_m
    }

    /// How far (in cells) from the robot's cell a reached cell may serve as its entry.
    pub(super) fn entry_radius(&self) -> usize {
        (f64::from(self.inflation_mm) / 1000.0 / self.cell_m).ceil() as usize + 1
    }

    /// The cell the robot descends from: its own when reached, else the cheapest reached cell
    /// near it (the robot may stand inside the inflation). `None`: nothing near is reached.
    pub(super) fn entry(&self, robot_cell: usize) -> Option<(usize, u32)> {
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
    pub(in crate::escape) fn entry_at(&self, p: Point2<f64>) -> Option<(usize, u32)> {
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
    pub(super) fn is_seed(&self, c: usize) -> bool {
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
}

/// The entry costs of a straight and of a diagonal move into a cell whose clearance lies
/// `beyond` mm beyond the inflation, for each `beyond` in [0, `band_mm`): linear from
/// [`BAND_FACTOR`]× at the inflation edge to 1× at the band's outer edge, rounded down,
/// base + ⌊(BAND_FACTOR − 1)·base·(band − beyond) / band⌋. Each quotient is carried from
/// the previous one with its remainder, without a division per entry: a new goal builds a
/// new grid, and the band may be 5,000 mm.
pub(super) fn band_table(band_mm: u32) -> Vec<[u32; 2]> {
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
