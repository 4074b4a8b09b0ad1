//! The clearance transform: each cell's distance from its centre to the nearest occupied
//! cell's centre [mm], known within `escape.inflation` + `escape.band` (farther cells hold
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
}
