//! Tests of the grid: the map, the navigation function and the codec.

use super::plan::{BAND_FACTOR, DIAGONAL, NEIGHBOURS, STRAIGHT, UNSET, band_table};
use super::*;
use crate::memory::{Reader, Writer};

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
fn a_beam_clears_only_the_cells_within_the_clearing_depth_of_its_end() {
    // Noisy returns 0.5, 1.5 and 2.5 m along a beam that returns at 3.05 m; it stops
    // clearing a cell short of its return, at 2.95 m.
    let lidar = Point2::new(0.0, 0.05);
    let wall = Point2::new(3.05, 0.05);
    let noise = [0.5, 1.5, 2.5].map(|x| Point2::new(x, 0.05));
    let cleared = |depth_m: f64| {
        let mut g = Grid::new(Point2::new(0.0, 0.0), Point2::new(4.0, 0.0), &params());
        for p in noise {
            g.mark(p);
        }
        for _ in 0..3 {
            g.observe_from(&g.beam_origin(lidar), wall, depth_m);
        }
        assert!(g.occupied[g.cell_of(wall).unwrap()], "the return is marked");
        noise.map(|p| !g.occupied[g.cell_of(p).unwrap()])
    };
    assert_eq!(cleared(0.0), [false; 3], "depth 0: the map only grows");
    assert_eq!(cleared(0.6), [false, false, true]);
    assert_eq!(cleared(1.6), [false, true, true]);
    assert_eq!(cleared(12.0), [true; 3]);
    // A depth longer than the beam is the whole beam, as `Grid::pass` clears it, bit for bit.
    let whole = |deep: bool| {
        let mut g = Grid::new(Point2::new(0.0, 0.0), Point2::new(4.0, 0.0), &params());
        for p in noise {
            g.mark(p);
        }
        for k in 0..40 {
            let to = Point2::new(3.05, -1.0 + 0.05 * f64::from(k));
            if deep {
                g.observe_from(&g.beam_origin(lidar), to, 12.0);
            } else {
                g.pass(lidar, to);
                g.mark(to);
            }
        }
        (g.evidence, g.occupied)
    };
    assert_eq!(whole(true), whole(false));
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

/// Every cell's cost to `goal` by Dijkstra over the whole grid, from the same seeds by the
/// same moves: the reference the A* search is held to.
fn costs_by_dijkstra(g: &Grid, goal: Point2<f64>) -> Vec<u32> {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let mut cost = vec![UNSET; g.cost.len()];
    let mut heap = BinaryHeap::new();
    for (c, seed) in cost.iter_mut().enumerate() {
        let d = (g.centre(c) - goal).norm();
        if d <= g.seed_reach_m() && g.passable(c) {
            *seed = (d / g.cell_m * f64::from(STRAIGHT)).round() as u32;
            heap.push(Reverse((*seed, c)));
        }
    }
    while let Some(Reverse((k, c))) = heap.pop() {
        if k != cost[c] {
            continue;
        }
        for (i, &(dx, dy, _)) in NEIGHBOURS.iter().enumerate() {
            let Some(n) = g.offset(c, dx, dy) else {
                continue;
            };
            if !g.passable(n) || !g.corner_free(c, dx, dy) {
                continue;
            }
            let next = k + g.entry_cost(n, i >= 4);
            if next < cost[n] {
                cost[n] = next;
                heap.push(Reverse((next, n)));
            }
        }
    }
    cost
}

#[test]
fn a_plan_gives_a_passable_robot_cell_its_shortest_cost() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let goal = Point2::new(4.0, 0.0);
    let mut g = Grid::new(Point2::new(0.0, 0.0), goal, &params());
    for _ in 0..120 {
        g.mark(Point2::new(
            rng.gen_range(0.5..3.5),
            rng.gen_range(-2.0..2.0),
        ));
    }
    let reference = costs_by_dijkstra(&g, goal);
    let mut planned = 0;
    for _ in 0..300 {
        let robot = Point2::new(rng.gen_range(-2.0..6.0), rng.gen_range(-2.5..2.5));
        let Some(c) = g.cell_of(robot) else {
            continue;
        };
        if !g.passable(c) {
            continue;
        }
        g.plan(goal, robot);
        assert_eq!(g.cost[c], reference[c], "robot at {robot:?}");
        // Cells the search reached but did not settle hold upper bounds.
        assert!((0..g.cost.len()).all(|n| g.cost[n] >= reference[n]));
        planned += usize::from(reference[c] != UNSET);
    }
    assert!(planned > 200, "only {planned} robot cells had a route");
}

/// Each cell's clearance by brute force: the distance to the nearest occupied cell's centre
/// (mm), as the stamp rounds it, or `u32::MAX` beyond `inflation + band`.
fn clearance_by_brute_force(g: &Grid) -> Vec<u32> {
    let reach = g.inflation_mm + g.band_mm;
    let occupied: Vec<(i64, i64)> = (0..g.occupied.len())
        .filter(|&c| g.occupied[c])
        .map(|c| ((c % g.nx) as i64, (c / g.nx) as i64))
        .collect();
    (0..g.occupied.len())
        .map(|c| {
            let (x, y) = ((c % g.nx) as i64, (c / g.nx) as i64);
            occupied
                .iter()
                .map(|&(ox, oy)| {
                    let d2 = ((x - ox).pow(2) + (y - oy).pow(2)) as f64;
                    (d2.sqrt() * g.cell_m * 1000.0).round() as u32
                })
                .filter(|&d| d <= reach)
                .min()
                .unwrap_or(u32::MAX)
        })
        .collect()
}

#[test]
fn the_clearance_is_the_distance_to_the_nearest_occupied_cell_up_to_the_grid_edges() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    // A small grid, so that most stamps are cut by its edges.
    let p = EscapeParams {
        margin_m: 0.3,
        ..EscapeParams::default()
    };
    let mut g = Grid::new(Point2::new(0.0, 0.0), Point2::new(1.5, 0.8), &p);
    for _ in 0..25 {
        g.mark(Point2::new(
            rng.gen_range(-0.3..1.8),
            rng.gen_range(-0.3..1.1),
        ));
    }
    assert_eq!(
        g.clearance_mm,
        clearance_by_brute_force(&g),
        "stamped as marked"
    );
    // Beams that clear some of the cells, then the refresh from every occupied cell.
    let marked = g.occupied_count();
    for _ in 0..10 {
        let to = Point2::new(rng.gen_range(-0.3..1.8), rng.gen_range(-0.3..1.1));
        for _ in 0..EVIDENCE_FULL {
            g.pass(Point2::new(0.75, -0.25), to);
        }
    }
    g.refresh();
    assert!(
        (1..marked).contains(&g.occupied_count()),
        "some cells were freed"
    );
    assert_eq!(g.clearance_mm, clearance_by_brute_force(&g), "refreshed");
}

#[test]
fn a_cells_coordinates_are_its_remainder_and_quotient_by_the_row() {
    for nx in [
        1,
        2,
        3,
        7,
        10,
        99,
        1000,
        1023,
        4097,
        MAX_CELLS / 3,
        MAX_CELLS,
    ] {
        let g = Grid::with_geometry(Point2::origin(), 0.1, nx, MAX_CELLS / nx, 200, 300);
        // Every cell of small rows; the first and last cells of each row of large ones.
        let cells: Vec<usize> = if nx <= 4097 {
            (0..MAX_CELLS)
                .step_by(if nx < 100 { 1 } else { 7 })
                .collect()
        } else {
            (0..MAX_CELLS / nx)
                .flat_map(|y| [y * nx, y * nx + nx - 1])
                .collect()
        };
        for c in cells {
            assert_eq!(g.coords(c), (c % nx, c / nx), "cell {c}, rows of {nx}");
        }
    }
}
