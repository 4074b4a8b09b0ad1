//! The grid in the navigator's memory bytes: its geometry, every touched cell's evidence
//! and closure, and the last plan's costs. A loaded grid is checked against the parameter
//! table's bounds, so that corrupt bytes cannot ask for huge tables.

use super::plan::{PlanInputs, UNSET};
use super::{EVIDENCE_FULL, Grid, MAX_CELLS};
use crate::geometry::Point2;
use crate::memory::{MemoryError, ReadExt, Reader, Writer};
use crate::params::table::spec;
use crate::params::{Range, Spec};

impl Grid {
    /// Appends the grid (geometry, each touched cell's evidence, the plan and its cost
    /// field) to `w`. The clearance is not stored: [`Grid::load`] recomputes it.
    pub(in crate::escape) fn save(&self, w: &mut Writer<'_>) {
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
    pub(in crate::escape) fn load(r: &mut Reader<'_>) -> Result<Self, MemoryError> {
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
