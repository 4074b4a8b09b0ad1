//! The clearance transform: each cell's distance from its centre to the nearest occupied
//! cell's centre (mm), known within `escape.inflation` + `escape.band` (farther cells hold
//! `u32::MAX`). A newly occupied cell stamps its neighbourhood at once; a freed cell marks
//! the transform stale, and it is recomputed from every occupied cell before the next plan
//! or clearance query.

use super::Grid;

impl Grid {
    /// [`Grid::refresh`], then the grid.
    pub(in crate::escape) fn refreshed(&mut self) -> &Self {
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

    /// Lowers the clearance of every cell within the stamp's reach of the occupied cell `c`.
    pub(super) fn stamp_clearance(&mut self, c: usize) {
        let (ix, iy) = self.coords(c);
        let (ix, iy) = (ix as i64, iy as i64);
        let (nx, ny) = (self.nx as i64, self.ny as i64);
        for row in &self.stamp {
            let y = iy + i64::from(row.dy);
            if !(0..ny).contains(&y) {
                continue;
            }
            // The row's run, cut to the grid.
            let first = ix + i64::from(row.dx);
            let (lo, hi) = (first.max(0), (first + row.len as i64).min(nx));
            if lo >= hi {
                continue;
            }
            let at = y as usize * self.nx;
            let slots = &mut self.clearance_mm[at + lo as usize..at + hi as usize];
            let skip = row.start + (lo - first) as usize;
            for (slot, &d) in slots.iter_mut().zip(&self.stamp_mm[skip..]) {
                *slot = (*slot).min(d);
            }
        }
    }
}
