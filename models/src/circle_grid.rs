//! A uniform grid of circles by the cell of their centre, visited in rings around a point:
//! the ray caster's sweep and the world's distance index both take circles nearest first
//! from it.

/// The circles bucketed by the cell of their centre on a uniform grid, so that a scan can
/// visit them nearest cells first, and skip a cell, or a circle, that nearer hits already
/// hide. Cell `iy·nx + ix` holds `circles[start[c]..start[c + 1]]`.
#[derive(Clone, Debug, Default)]
pub(crate) struct CircleGrid {
    /// Lower-left corner of cell (0, 0) (m).
    pub(crate) x0: f64,
    /// …
    pub(crate) y0: f64,
    /// Cell side (m).
    pub(crate) cell: f64,
    /// Cells along x.
    pub(crate) nx: usize,
    /// Cells along y.
    pub(crate) ny: usize,
    /// Where each cell's run of `circles` starts, and one past the last cell's end.
    pub(crate) start: Vec<u32>,
    /// The circles (x, y, r) (m), in cell order.
    pub(crate) circles: Vec<(f64, f64, f64)>,
    /// The largest radius (m).
    pub(crate) r_max: f64,
}

impl CircleGrid {
    /// The grid of `circles` with cells of `cell_m` (m), or coarser for a world wider than
    /// 2048 cells.
    pub(crate) fn new(circles: &[(f64, f64, f64)], cell_m: f64) -> Self {
        if circles.is_empty() {
            return Self::default();
        }
        let fold = |f: fn(f64, f64) -> f64, init: f64, k: fn(&(f64, f64, f64)) -> f64| {
            circles.iter().map(k).fold(init, f)
        };
        let (x0, y0) = (
            fold(f64::min, f64::INFINITY, |c| c.0),
            fold(f64::min, f64::INFINITY, |c| c.1),
        );
        let (x1, y1) = (
            fold(f64::max, f64::NEG_INFINITY, |c| c.0),
            fold(f64::max, f64::NEG_INFINITY, |c| c.1),
        );
        // At most 2¹¹ + 1 cells a side (about 4 million, 16 MB of offsets): a world wider
        // than 2048 cells gets coarser cells, never a huge grid.
        let cell = cell_m.max((x1 - x0).max(y1 - y0) / 2048.0);
        let nx = ((x1 - x0) / cell).floor() as usize + 1;
        let ny = ((y1 - y0) / cell).floor() as usize + 1;
        let cell_of = |c: &(f64, f64, f64)| {
            let ix = (((c.0 - x0) / cell).floor() as usize).min(nx - 1);
            let iy = (((c.1 - y0) / cell).floor() as usize).min(ny - 1);
            iy * nx + ix
        };
        let mut order: Vec<usize> = (0..circles.len()).collect();
        order.sort_by_key(|&i| (cell_of(&circles[i]), i));
        let mut start = vec![0u32; nx * ny + 1];
        for c in circles {
            start[cell_of(c) + 1] += 1;
        }
        for i in 0..nx * ny {
            start[i + 1] += start[i];
        }
        Self {
            x0,
            y0,
            cell,
            nx,
            ny,
            start,
            circles: order.iter().map(|&i| circles[i]).collect(),
            r_max: fold(f64::max, 0.0, |c| c.2),
        }
    }

    /// The cell (ix, iy) of point (x, y) (m), which may lie off the grid, and the first and
    /// last rings around it that hold grid cells: ring k holds the cells k cells away
    /// (Chebyshev), and no circle of ring k comes nearer to the point than
    /// [`CircleGrid::ring_floor_m`].
    #[inline(always)]
    pub(crate) fn rings_around(&self, x: f64, y: f64) -> ((i64, i64), i64, i64) {
        let cx = ((x - self.x0) / self.cell).floor() as i64;
        let cy = ((y - self.y0) / self.cell).floor() as i64;
        let (nx, ny) = (self.nx as i64, self.ny as i64);
        let k_min = (-cx).max(cx - (nx - 1)).max(-cy).max(cy - (ny - 1)).max(0);
        let k_max = cx.max(nx - 1 - cx).max(cy).max(ny - 1 - cy).max(k_min);
        ((cx, cy), k_min, k_max)
    }

    /// The grid cells (ix, iy) of ring `k` around cell (cx, cy): its bottom and top rows,
    /// then its left and right columns between them.
    #[inline(always)]
    pub(crate) fn ring(&self, (cx, cy): (i64, i64), k: i64) -> impl Iterator<Item = (i64, i64)> {
        let (nx, ny) = (self.nx as i64, self.ny as i64);
        let (xlo, xhi) = ((cx - k).max(0), (cx + k).min(nx - 1));
        let (ylo, yhi) = ((cy - k + 1).max(0), (cy + k - 1).min(ny - 1));
        // (a row, its y or a column's x, the cells' first and last x or y); ring 0 is its
        // one cell.
        [
            (true, cy - k, xlo, xhi),
            (true, cy + k, if k > 0 { xlo } else { xhi + 1 }, xhi),
            (false, cx - k, ylo, yhi),
            (false, cx + k, ylo, yhi),
        ]
        .into_iter()
        .filter(move |&(row, at, _, _)| (0..if row { ny } else { nx }).contains(&at))
        .flat_map(|(row, at, lo, hi)| (lo..=hi).map(move |v| if row { (v, at) } else { (at, v) }))
    }

    /// The circles (x, y, r) (m) of cell (ix, iy).
    #[inline(always)]
    pub(crate) fn cell(&self, ix: i64, iy: i64) -> &[(f64, f64, f64)] {
        let c = iy as usize * self.nx + ix as usize;
        &self.circles[self.start[c] as usize..self.start[c + 1] as usize]
    }

    /// No circle of ring `k` ([`CircleGrid::rings_around`]) comes nearer to the point than
    /// this (m): (k − 1)·cell − r_max.
    #[inline(always)]
    pub(crate) fn ring_floor_m(&self, k: i64) -> f64 {
        (k - 1) as f64 * self.cell - self.r_max
    }

    /// Every circle (x, y, r) (m), in cell order.
    pub(crate) fn all(&self) -> &[(f64, f64, f64)] {
        &self.circles
    }

    /// True when the grid holds no circle.
    pub(crate) fn is_empty(&self) -> bool {
        self.circles.is_empty()
    }
}
