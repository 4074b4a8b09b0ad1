//! Local-minimum escape: trap detection, and a navigation function on an occupancy grid
//! built from the robot's own scans.
//!
//! The plain potential field has spurious minima: among obstacles the attractive and
//! repulsive forces cancel, and the robot stops or oscillates short of the goal. This module
//! detects such a trap and drives the robot out of it with middle goals taken from a
//! navigation function, so that the polar law and the velocity filter stay as they are.
//!
//! The map and the navigation function are the `grid` module's; this module is the mode
//! machine.
//!
//! **The map is built when it is read.** Outside an escape nothing reads the map's evidence,
//! so the scans wait, in order, and are mapped when an escape begins, when the state is
//! saved, or when [`PENDING_MAX_RANGES`] ranges wait. Mapped later, each scan gives the
//! same cells the same evidence as mapped at once: the map is the same bit for bit, and a
//! run that never escapes never maps. The step that begins an escape maps the scans of
//! up to that many ranges.
//!
//! # Trap detection and the modes
//! * **Plain:** the paper's method. A trap is declared when the best goal distance has not
//!   shrunk by `stuck.progress` for `escape.window` (the progress tracker restarts with a new
//!   goal and in the final rotation) while a return lies within [`trap_reach_m`]: where no
//!   obstacle acts on the field or the filter, slow progress is no trap.
//! * **Escaping** (`status.code` 4): middle goals from the navigation function. Control
//!   returns to the plain field when the goal distance is `escape.leave` below the best one
//!   at the trap *and* the straight segment to the goal is free on the map (every sample has
//!   at least `robot.radius` of clearance).
//! * **Unreachable** (`status.code` 2): with the current map no passable path joins the
//!   robot to the goal, e.g. a goal inside an obstacle, even with the passages this escape
//!   closed itself opened again. The robot brakes to a stop.
//! * **Budget spent** (`status.code` 2): more than `escape.budget` spent escaping for this
//!   goal. The robot brakes to a stop.
//!
//! # Why it arrives, and what that assumes
//! *Escaping* is planning with the free-space assumption on a finite grid (Stentz 1994;
//! Koenig, Tovey & Smirnov 2003). The robot follows a shortest path of the optimistic map;
//! either it reaches the goal, or it sees an occupied cell on that path and the map changes.
//! Each return to the plain field happens at a goal distance `escape.leave` below the
//! previous trap's best, so there can be only finitely many, and the last episode either
//! arrives in the plain field or ends in an escape. In the plain field a stall with a
//! return within the trap's reach is a trap. Out of every return's reach the field is the
//! attractive one alone and the filter's safety rows cannot hold the robot, so the polar
//! law's convergence (the paper's) brings it toward the goal, and no stall lasts there.
//!
//! The map is not a set that only grows: a cell that later beams see through loses its
//! evidence and is cleared ([`Grid`]), so that noisy returns and obstacles smeared by
//! drifting odometry do not close passages that are open. The completeness argument of the
//! growing map (finitely many additions, so the search ends) therefore holds under an
//! assumption: **the evidence settles**, i.e. after some time each cell's occupancy stops
//! changing. That is the case when odometry is consistent with the world (a static world,
//! bounded noise, a surface hit in every scan stays occupied); with drift it
//! holds between the moments the drift moves an obstacle's image by a cell. With
//! `escape.clear_depth` 0 no beam clears, so the evidence only grows and settles whatever
//! the drift (closed passages are another matter, below). Where it does
//! not hold, `escape.budget` bounds the time spent escaping: the escape ends in arrival, an
//! unreachable goal, or a stop when the budget is spent, never in endless motion. Cells the
//! escape closes itself (a passage the robot could not pass) are not cleared by beams. When
//! they leave no route, they are all opened again and the robot tries those passages once
//! more, before the goal is called unreachable, which the map's evidence alone decides. With
//! a noisy lidar a passage that blocked the robot once can let it through from another
//! approach. Closing can therefore cycle, and `escape.budget` is what ends a cycle that
//! never gets through. The argument holds on the grid: passages narrower than
//! twice the inflation are closed, and the robot stays inside the grid box.

mod grid;

pub use grid::{Grid, MAX_CELLS};

use crate::due;
use crate::geometry::{Planar, Point2, Pose2, direction, pose2, wrap_angle};
use crate::memory::{MemoryError, ReadExt, Reader, Writer};
use crate::params::{EscapeParams, Lidar, Params};
use crate::scan::{BeamTable, is_return};

/// The most ranges that wait to be mapped outside an escape (8 bytes each): 364 scans of
/// 360 beams, 36 s of an RPLidar A2 at 10 Hz.
pub const PENDING_MAX_RANGES: usize = 1 << 17;

/// How near the nearest return must be for a lack of progress to be a trap (m): within
/// Q*, where the repulsive field acts, or where the velocity filter can hold the robot back
/// (`filter.d_safe` from the look-ahead point, measured from the lidar). Farther out the
/// plain field is the attractive one alone, whose only minimum is the goal, and the filter
/// leaves the robot free, so slow progress there (turning from rest, a slow final approach)
/// is no trap.
pub fn trap_reach_m(params: &Params) -> f64 {
    let filter_m = params.filter.d_safe_m
        + params.filter.lookahead_m
        + Point2::new(params.lidar.mount.x_m, params.lidar.mount.y_m)
            .coords
            .norm();
    params.gains.q_star_m.max(filter_m)
}

/// Which behaviour is in charge.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(u8)]
pub enum Mode {
    /// The paper's potential field.
    #[default]
    Plain = 0,
    /// Middle goals from the navigation function.
    Escaping = 1,
    /// No passable path to the goal on the map.
    Unreachable = 2,
    /// `escape.budget` spent for this goal.
    BudgetSpent = 3,
}

impl Mode {
    fn from_u8(v: u8) -> Option<Self> {
        Some(match v {
            0 => Self::Plain,
            1 => Self::Escaping,
            2 => Self::Unreachable,
            3 => Self::BudgetSpent,
            _ => return None,
        })
    }
}

/// The progress tracker's view of this step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// The current distance to the goal (m).
    pub goal_distance_m: f64,
    /// The best goal distance since the tracker last restarted (m).
    pub best_distance_m: f64,
    /// Time since the best goal distance last shrank by `stuck.progress` (s).
    pub since_progress_s: f64,
    /// Distance from where the scan was taken to its nearest return (m)
    /// (`lidar.range_max` without one).
    pub nearest_obstacle_m: f64,
}

/// The navigator's clock at this step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clock {
    /// Time at the end of this step, since the navigator's start (s).
    pub time_s: f64,
    /// This step's length (s).
    pub h_s: f64,
}

/// What the escape asks of the navigator this step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Decision {
    /// Use the plain field's middle goal.
    Plain,
    /// Drive to this target; `true` when it is the goal pose itself.
    Target(Pose2, bool),
    /// Brake to a stop: the goal is unreachable or the budget is spent.
    Stop,
}

/// The escape's memory: the map for the current goal and the mode.
#[derive(Clone, Debug, Default)]
pub struct Escape {
    grid: Option<Grid>,
    /// The goal position the grid was built for (m).
    goal: Point2<f64>,
    mode: Mode,
    /// Best goal distance when the current escape began (m).
    entry_best_m: f64,
    /// Time spent escaping for this goal (s).
    escaping_s: f64,
    /// Time of the last plan (s).
    planned_at_s: f64,
    /// Escape episodes for this goal.
    episodes: u32,
    /// Where the robot was when it last moved while escaping (m): by `stuck.progress`, or
    /// turned so far that its rim moved by as much.
    anchor: Point2<f64>,
    /// Its heading there (rad).
    anchor_theta_rad: f64,
    /// When it was there (s).
    anchor_s: f64,
    /// Passages closed because the robot could not pass them.
    closed: u32,
    /// The serial number of the last scan mapped (the navigator's count of scans): a scan
    /// held between lidar updates is mapped once, at the pose it was taken from, not again
    /// from later poses.
    mapped: Option<u64>,
    /// Scans taken for the map and not yet in it (module docs).
    pending: Pending,
}

/// Scans waiting to be mapped, oldest first.
#[derive(Clone, Debug, Default)]
struct Pending {
    /// The scans' ranges, one scan after the other (m). Room for [`PENDING_MAX_RANGES`] is
    /// reserved when the first scan waits, so the buffer never grows by steps, and one run
    /// after another (a navigator each) reuses the same memory instead of touching new pages.
    ranges: Vec<f64>,
    scans: Vec<PendingScan>,
    /// Beam directions for the scans' layouts.
    table: BeamTable,
}

/// One waiting scan: where it was taken and the settings to map it with.
#[derive(Clone, Copy, Debug)]
struct PendingScan {
    /// Beams of the scan in [`Pending::ranges`].
    beams: usize,
    /// The odometry pose the scan was taken at.
    pose: Pose2,
    lidar: Lidar,
    /// How far its returns and its clearing reach.
    reach: MapReach,
}

/// How far a scan is mapped: returns up to `escape.map_range`, cells cleared up to
/// `escape.clear_depth` in front of them.
#[derive(Clone, Copy, Debug)]
pub struct MapReach {
    /// Returns beyond this are not mapped (m).
    pub range_m: f64,
    /// A beam clears the cells up to this far in front of its return (m).
    pub clear_depth_m: f64,
}

impl MapReach {
    /// The reach the escape's settings give.
    pub fn of(p: &EscapeParams) -> Self {
        Self {
            range_m: p.map_range_m,
            clear_depth_m: p.clear_depth_m,
        }
    }
}

impl Pending {
    /// Queues a scan.
    fn push(&mut self, ranges: &[f64], pose: Pose2, lidar: &Lidar, reach: MapReach) {
        if self.ranges.capacity() == 0 {
            self.ranges.reserve_exact(PENDING_MAX_RANGES);
        }
        self.ranges.extend_from_slice(ranges);
        self.scans.push(PendingScan {
            beams: ranges.len(),
            pose,
            lidar: *lidar,
            reach,
        });
    }

    /// Maps every waiting scan onto `grid`, oldest first, and forgets them.
    fn apply(&mut self, grid: &mut Grid) {
        Self::map_onto(&self.ranges, &self.scans, &mut self.table, grid);
        self.ranges.clear();
        self.scans.clear();
    }

    /// Maps the scans `scans`, whose ranges follow one another in `ranges`, onto `grid`,
    /// oldest first, with `table` for their beam directions.
    fn map_onto(ranges: &[f64], scans: &[PendingScan], table: &mut BeamTable, grid: &mut Grid) {
        let mut at = 0;
        for s in scans {
            table.update(s.beams, &s.lidar);
            let r = &ranges[at..at + s.beams];
            map_returns(grid, r, &s.lidar, table, s.pose, s.reach);
            at += s.beams;
        }
    }
}

/// Marks the returns of one scan taken at `pose` on `grid` (module docs of [`grid`]):
/// each return and the cells its beam crosses, and the segment between two adjacent returns
/// of one cluster.
fn map_returns(
    grid: &mut Grid,
    ranges: &[f64],
    lidar: &Lidar,
    table: &BeamTable,
    pose: Pose2,
    reach: MapReach,
) {
    let (s, c) = pose.heading_sin_cos();
    let to_world =
        |p: Point2<f64>| Point2::new(pose.x() + c * p.x - s * p.y, pose.y() + s * p.x + c * p.y);
    let mount = Point2::new(lidar.mount.x_m, lidar.mount.y_m);
    let origin = grid.beam_origin(to_world(mount));
    let gap2 = lidar.cluster_gap_m * lidar.cluster_gap_m;
    let mut prev: Option<Point2<f64>> = None;
    for (&r, &dir) in ranges.iter().zip(table.dirs()) {
        if !is_return(r, lidar) || r > reach.range_m {
            prev = None;
            continue;
        }
        let p = mount + dir * r;
        let w = to_world(p);
        grid.observe_from(&origin, w, reach.clear_depth_m);
        if let Some(q) = prev {
            let d2 = (p - q).norm_squared();
            if d2 <= gap2 && d2 > grid.cell_m() * grid.cell_m() {
                let wq = to_world(q);
                let n = (d2.sqrt() / (0.5 * grid.cell_m())).ceil() as usize;
                for i in 1..n {
                    grid.mark(wq + (w - wq) * (i as f64 / n as f64));
                }
            }
        }
        prev = Some(p);
    }
}

impl Escape {
    /// The current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The map, once a goal has been seen, without the scans still waiting to be mapped
    /// ([`Escape::flush`]).
    pub fn grid(&self) -> Option<&Grid> {
        self.grid.as_ref()
    }

    /// Maps the scans that wait (module docs).
    pub fn flush(&mut self) {
        if let Some(grid) = self.grid.as_mut() {
            self.pending.apply(grid);
        }
    }

    /// The planned path while escaping: `from` (e.g. the current middle goal), then the
    /// navigation function's steepest descent from it in steps of up to `spacing_m` (m),
    /// into `out` until the goal's cells are reached or `out` is full. Returns the number of
    /// points written: 0 unless the mode is [`Mode::Escaping`].
    pub fn path(&self, from: Point2<f64>, spacing_m: f64, out: &mut [Point2<f64>]) -> usize {
        let Some(grid) = self.grid.as_ref() else {
            return 0;
        };
        if self.mode != Mode::Escaping || out.is_empty() {
            return 0;
        }
        let mut n = 0;
        let mut p = from;
        out[n] = p;
        n += 1;
        while n < out.len() {
            let Some((q, reached)) = grid.descend(p, spacing_m) else {
                break;
            };
            if q == p {
                break;
            }
            out[n] = q;
            n += 1;
            p = q;
            if reached {
                break;
            }
        }
        n
    }

    /// Escape episodes for the current goal.
    pub fn episodes(&self) -> u32 {
        self.episodes
    }

    /// Passages closed for the current goal because the robot stalled in them.
    pub fn closed(&self) -> u32 {
        self.closed
    }

    /// Ends an escape (the final rotation has begun).
    pub fn settle(&mut self) {
        if self.mode == Mode::Escaping {
            self.mode = Mode::Plain;
        }
    }

    /// Forgets the map and the mode.
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Starts a new map when the goal position moved by more than a cell, and returns to the
    /// plain field when the goal changed at all (`new_goal`).
    pub fn track_goal(
        &mut self,
        robot: Point2<f64>,
        goal: Point2<f64>,
        new_goal: bool,
        p: &EscapeParams,
    ) {
        let rebuild = self.grid.is_none() || (goal - self.goal).norm() > p.cell_m;
        if !rebuild && !new_goal {
            return;
        }
        // A kept map keeps the scans that wait for it.
        let (grid, pending) = if rebuild {
            (Some(Grid::new(robot, goal, p)), Pending::default())
        } else {
            (self.grid.take(), std::mem::take(&mut self.pending))
        };
        *self = Self {
            grid,
            goal,
            pending,
            ..Self::default()
        };
    }

    /// Marks the returns of scan number `serial` (module docs), taken at `pose`, unless
    /// it is mapped already, as far as `reach` says. Outside an escape the scan waits to be
    /// mapped (module docs).
    pub fn map_scan(
        &mut self,
        ranges: &[f64],
        serial: u64,
        lidar: &Lidar,
        table: &BeamTable,
        pose: Pose2,
        reach: MapReach,
    ) {
        let Some(grid) = self.grid.as_mut() else {
            return;
        };
        if self.mapped == Some(serial) {
            return;
        }
        self.mapped = Some(serial);
        let waits = &mut self.pending;
        let now = self.mode == Mode::Escaping || ranges.len() > PENDING_MAX_RANGES;
        if now || waits.ranges.len() + ranges.len() > PENDING_MAX_RANGES {
            waits.apply(grid);
        }
        if now {
            map_returns(grid, ranges, lidar, table, pose, reach);
        } else {
            waits.push(ranges, pose, lidar, reach);
        }
    }

    /// Chooses this step's behaviour from where the robot is (`pose`, `goal`), how the
    /// progress tracker sees it, and the step's clock.
    pub fn decide(
        &mut self,
        pose: Pose2,
        goal: Pose2,
        progress: Progress,
        clock: Clock,
        params: &Params,
    ) -> Decision {
        let Progress {
            goal_distance_m: goal_m,
            best_distance_m: best_m,
            since_progress_s,
            nearest_obstacle_m,
        } = progress;
        let Clock { time_s, h_s } = clock;
        let p = &params.escape;
        let progress_m = params.planner.stuck_progress_m;
        let robot_radius_m = params.robot.radius_m;
        let step_max_m = params.planner.step_max_m;
        let q = pose.position();
        let Some(grid) = self.grid.as_mut() else {
            return Decision::Plain;
        };
        match self.mode {
            Mode::Unreachable | Mode::BudgetSpent => return Decision::Stop,
            Mode::Plain => {
                if !due(since_progress_s, p.window_s)
                    || nearest_obstacle_m > trap_reach_m(params)
                    || grid.cell_of(q).is_none()
                {
                    return Decision::Plain;
                }
                self.pending.apply(grid);
                self.mode = Mode::Escaping;
                self.entry_best_m = best_m;
                self.episodes += 1;
                self.anchor = q;
                self.anchor_theta_rad = pose.theta();
                self.anchor_s = time_s;
            }
            Mode::Escaping => {
                self.escaping_s += h_s;
                if self.escaping_s > p.budget_s {
                    self.mode = Mode::BudgetSpent;
                    return Decision::Stop;
                }
                if goal_m < self.entry_best_m - p.leave_m
                    && grid
                        .refreshed()
                        .segment_clear(q, goal.position(), robot_radius_m)
                {
                    self.mode = Mode::Plain;
                    return Decision::Plain;
                }
                if grid.cell_of(q).is_none() {
                    // Outside the map the field cannot help: back to the plain field.
                    self.mode = Mode::Plain;
                    return Decision::Plain;
                }
                // Turning in place is motion too: the rim of the body moves by r·Δθ.
                let turned_m =
                    robot_radius_m * wrap_angle(pose.theta() - self.anchor_theta_rad).abs();
                if (q - self.anchor).norm() > progress_m || turned_m > progress_m {
                    self.anchor = q;
                    self.anchor_theta_rad = pose.theta();
                    self.anchor_s = time_s;
                } else if due(time_s - self.anchor_s, p.stall_s) {
                    // The robot cannot pass where the route leads (the velocity filter keeps
                    // more clearance than the map): close that passage and plan again.
                    if let Some((at, _)) = grid.descend(q, grid.inflation_m()) {
                        grid.close(at);
                        self.closed += 1;
                    }
                    self.anchor_s = time_s;
                    self.planned_at_s = f64::NEG_INFINITY;
                }
            }
        }
        let replan_due = due(time_s - self.planned_at_s, p.replan_s);
        if !grid.has_plan() || grid.entry_at(q).is_none() || (!grid.fresh() && replan_due) {
            grid.plan(goal.position(), q);
            self.planned_at_s = time_s;
        }
        let mut route = grid.descend(q, step_max_m);
        if route.is_none() && !grid.fresh() {
            grid.plan(goal.position(), q);
            self.planned_at_s = time_s;
            route = grid.descend(q, step_max_m);
        }
        if route.is_none() && grid.reopen() {
            // No route with the passages this escape closed: try them again, before the goal
            // is called unreachable on the evidence alone.
            self.closed = 0;
            grid.plan(goal.position(), q);
            self.planned_at_s = time_s;
            route = grid.descend(q, step_max_m);
        }
        match route {
            None => {
                self.mode = Mode::Unreachable;
                Decision::Stop
            }
            Some((_, true)) if goal_m <= step_max_m => Decision::Target(goal, true),
            Some((t, _)) => {
                let d = t - q;
                let heading = if d.norm() > 0.0 {
                    direction(d)
                } else {
                    pose.theta()
                };
                Decision::Target(pose2(t.x, t.y, heading), false)
            }
        }
    }

    /// Appends the escape's memory to `w`.
    pub fn save(&self, w: &mut Writer<'_>) {
        w.u8(self.mode as u8);
        w.f64(self.goal.x);
        w.f64(self.goal.y);
        w.f64(self.entry_best_m);
        w.f64(self.escaping_s);
        w.f64(self.planned_at_s);
        w.u64(u64::from(self.episodes));
        w.f64(self.anchor.x);
        w.f64(self.anchor.y);
        w.f64(self.anchor_theta_rad);
        w.f64(self.anchor_s);
        w.u64(u64::from(self.closed));
        match self.mapped {
            Some(n) => {
                w.u8(1);
                w.u64(n);
            }
            None => w.u8(0),
        }
        match &self.grid {
            Some(g) if !self.pending.scans.is_empty() => {
                // The state holds the whole map: a copy with the waiting scans mapped.
                let mut g = g.clone();
                let waits = &self.pending;
                Pending::map_onto(
                    &waits.ranges,
                    &waits.scans,
                    &mut waits.table.clone(),
                    &mut g,
                );
                w.u8(1);
                g.save(w);
            }
            Some(g) => {
                w.u8(1);
                g.save(w);
            }
            None => w.u8(0),
        }
    }

    /// Reads memory written by [`Escape::save`].
    pub fn load(r: &mut Reader<'_>) -> Result<Self, MemoryError> {
        let mode = Mode::from_u8(r.u8()?).ok_or(MemoryError::Invalid("escape mode"))?;
        let goal = Point2::new(r.f64()?, r.f64()?);
        let entry_best_m = r.f64()?;
        let escaping_s = r.f64()?;
        let planned_at_s = r.f64()?;
        let episodes = r.u64_as_u32("escape episode count out of range")?;
        let anchor = Point2::new(r.f64()?, r.f64()?);
        let anchor_theta_rad = r.f64()?;
        let anchor_s = r.f64()?;
        let closed = r.u64_as_u32("escape closed count out of range")?;
        let mapped = match r.u8()? {
            0 => None,
            1 => Some(r.u64()?),
            _ => return Err(MemoryError::Invalid("escape mapped-scan flag")),
        };
        let grid = match r.u8()? {
            0 => None,
            1 => Some(Grid::load(r)?),
            _ => return Err(MemoryError::Invalid("escape grid flag")),
        };
        Ok(Self {
            grid,
            goal,
            mode,
            entry_best_m,
            escaping_s,
            planned_at_s,
            episodes,
            anchor,
            anchor_theta_rad,
            anchor_s,
            closed,
            mapped,
            pending: Pending::default(),
        })
    }
}

#[cfg(test)]
mod tests;
