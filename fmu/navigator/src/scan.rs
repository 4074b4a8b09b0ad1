//! Lidar scan → obstacles.
//!
//! Beam `i` (0-based here, `lidar.range[i+1]` in the FMU) lies at
//! `angle_min + i·angle_increment` in the lidar frame. A range is *no return* when it is
//! non-finite, below `range_min` or above `range_max`; such beams create no obstacle and
//! break clusters.
//!
//! # Clustering rule
//! Returns are mapped into the robot base frame through the lidar mount. Two returns of
//! *adjacent* beams belong to the same obstacle when the distance between their points is at
//! most `lidar.cluster_gap` (m). When the beams cover the full circle, the last beam is
//! adjacent to the first. Each cluster is represented by its nearest return to the base
//! origin, so that a wall counts once in the repulsive sum, not once per beam.

use crate::geometry::{Planar, Point2, Pose2, Vector2};
use crate::params::Lidar;

/// One obstacle: a cluster of returns, by two of its returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obstacle {
    /// The cluster's return nearest to the base origin, in the world frame (m): the APF's
    /// obstacle point (eqs. 8–9).
    pub point: Point2<f64>,
    /// Distance from the robot's base origin to `point` (m).
    pub distance_m: f64,
    /// The cluster's return nearest to the velocity filter's look-ahead point (base frame
    /// (`filter.lookahead`, 0)), in the world frame (m): the point its safety row keeps
    /// clear of. For a long cluster it differs from `point`.
    pub safety_point: Point2<f64>,
    /// Distance from the look-ahead point to `safety_point` (m).
    pub safety_distance_m: f64,
}

impl Obstacle {
    /// An obstacle of one return at world point `p`, seen from `pose` with the look-ahead
    /// `lookahead_m` (for tests and tools that place obstacles directly).
    pub fn at(p: Point2<f64>, pose: Pose2, lookahead_m: f64) -> Self {
        let q = pose.position();
        let (s, c) = pose.theta().sin_cos();
        let ahead = q + Vector2::new(c, s) * lookahead_m;
        Self {
            point: p,
            distance_m: (p - q).norm(),
            safety_point: p,
            safety_distance_m: (p - ahead).norm(),
        }
    }
}

/// Unit vectors of every beam in the base frame, cached for one lidar layout.
#[derive(Clone, Debug, Default)]
pub struct BeamTable {
    key: Option<(usize, u64, u64, u64, u64)>,
    /// Beam directions (cos, sin) of `mount.yaw + angle_min + i·increment`, base frame.
    dirs: Vec<Vector2<f64>>,
    /// True when the beams cover the full circle, so beam N−1 neighbours beam 0.
    wraps: bool,
}

impl BeamTable {
    /// Rebuilds the table when the layout changed; cheap when it did not.
    pub fn update(&mut self, beams: usize, lidar: &Lidar) {
        let key = (
            beams,
            lidar.angle_min_rad.to_bits(),
            lidar.angle_increment_rad.to_bits(),
            lidar.mount.cos.to_bits(),
            lidar.mount.sin.to_bits(),
        );
        if self.key == Some(key) {
            return;
        }
        self.dirs.clear();
        self.dirs.extend((0..beams).map(|i| {
            let a = lidar.mount.yaw() + lidar.angle_min_rad + i as f64 * lidar.angle_increment_rad;
            let (s, c) = a.sin_cos();
            Vector2::new(c, s)
        }));
        let span = beams as f64 * lidar.angle_increment_rad;
        self.wraps =
            beams > 2 && span >= 2.0 * std::f64::consts::PI - 0.5 * lidar.angle_increment_rad;
        self.key = Some(key);
    }

    /// Beam directions in the base frame, beam 0 first.
    pub fn dirs(&self) -> &[Vector2<f64>] {
        &self.dirs
    }
}

/// True when `a` is `b` bit for bit: the lidar's scan held between its updates.
pub fn same_scan(a: &[f64], b: &[f64]) -> bool {
    // Eight beams at a time, their bit differences or'ed without a branch, so that the
    // comparison runs in vector registers; a new scan usually differs in the first eight.
    const LANES: usize = 8;
    let differ = |x: &[f64], y: &[f64]| {
        x.iter()
            .zip(y)
            .fold(0u64, |acc, (p, q)| acc | (p.to_bits() ^ q.to_bits()))
            != 0
    };
    if a.len() != b.len() {
        return false;
    }
    let (a8, b8) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let (ra, rb) = (a8.remainder(), b8.remainder());
    !a8.zip(b8).any(|(x, y)| differ(x, y)) && !differ(ra, rb)
}

/// True when `r` (m) is a real return for this lidar.
#[inline]
pub fn is_return(r: f64, lidar: &Lidar) -> bool {
    r.is_finite() && r >= lidar.range_min_m && r <= lidar.range_max_m
}

/// Clusters the scan into obstacles (see the module docs for the rule).
///
/// `table` must have been updated for `ranges.len()` beams and this `lidar`. `pose` is where
/// the scan was taken; obstacles are written to `out` (cleared first) in its world frame.
/// `ahead` is the point each cluster's `safety_point` is nearest to, in the base frame of
/// `pose` (the filter's look-ahead point, `(filter.lookahead, 0)` when the robot is still
/// where it took the scan). Returns the distance from the base origin at `pose` to the
/// nearest return (m), or `lidar.range_max` when there is none.
///
/// [`Clusters::build`] then [`Clusters::place`]; a caller that sees the same scan again
/// keeps the [`Clusters`] and only places them.
pub fn extract_obstacles(
    ranges: &[f64],
    lidar: &Lidar,
    table: &BeamTable,
    pose: Pose2,
    ahead: Point2<f64>,
    out: &mut Vec<Obstacle>,
) -> f64 {
    let mut clusters = Clusters::default();
    clusters.build(ranges, lidar, table);
    clusters.place(pose, ahead, out)
}

/// The clusters of one scan in its base frame: what does not depend on where the
/// look-ahead point is. A scan held between lidar updates is clustered once and placed at
/// every step (only each cluster's safety point moves with the look-ahead point).
#[derive(Clone, Debug, Default)]
pub struct Clusters {
    /// Every return of every cluster, base frame (m), cluster after cluster.
    points: Vec<Point2<f64>>,
    /// The clusters in output order.
    spans: Vec<Span>,
    /// Squared distance from the base origin to the nearest return (m²); +∞ without one.
    nearest_d2: f64,
    /// `lidar.range_max` of the scan (m).
    range_max_m: f64,
}

/// One cluster: its return nearest to the base origin, and where its returns are in
/// [`Clusters::points`], in the order the safety point is searched (a cluster that wraps
/// past the last beam has two runs: the end of the scan, then its start).
#[derive(Clone, Copy, Debug)]
struct Span {
    near: Point2<f64>,
    near_d2: f64,
    runs: [(u32, u32); 2],
}

impl Clusters {
    /// Clusters `ranges` (module docs); `table` must have been updated for `ranges.len()`
    /// beams and this `lidar`.
    pub fn build(&mut self, ranges: &[f64], lidar: &Lidar, table: &BeamTable) {
        debug_assert_eq!(ranges.len(), table.dirs.len());
        self.points.clear();
        self.spans.clear();
        self.range_max_m = lidar.range_max_m;
        let gap2 = lidar.cluster_gap_m * lidar.cluster_gap_m;
        let mount = Point2::new(lidar.mount.x_m, lidar.mount.y_m);
        // The cluster being built: its nearest return and where its points began.
        let mut current: Option<(Point2<f64>, f64, u32)> = None;
        // True while the current cluster is the one that began at beam 0, which a full
        // circle may join to the last.
        let mut head_open = false;
        // True once that cluster closed: it is then `spans[0]`.
        let mut head = false;
        let mut prev: Option<Point2<f64>> = None;
        let mut nearest_d2 = f64::INFINITY;
        let close = |spans: &mut Vec<Span>, c: (Point2<f64>, f64, u32), end: usize| {
            spans.push(Span {
                near: c.0,
                near_d2: c.1,
                runs: [(c.2, end as u32), (0, 0)],
            });
        };
        for (i, (&r, &dir)) in ranges.iter().zip(&table.dirs).enumerate() {
            // `lidar.bridge`: a single beam without a return between two close returns
            // reads their mean (checked only here, where a beam without a return follows a
            // return).
            let r = if lidar.bridge
                && !is_return(r, lidar)
                && prev.is_some()
                && i + 1 < ranges.len()
                && is_return(ranges[i + 1], lidar)
                && (ranges[i - 1] - ranges[i + 1]).abs() <= lidar.cluster_gap_m
            {
                0.5 * (ranges[i - 1] + ranges[i + 1])
            } else {
                r
            };
            if !is_return(r, lidar) {
                if let Some(c) = current.take() {
                    head |= head_open;
                    head_open = false;
                    close(&mut self.spans, c, self.points.len());
                }
                prev = None;
                continue;
            }
            let p = mount + dir * r;
            let d2 = p.coords.norm_squared();
            nearest_d2 = nearest_d2.min(d2);
            match (prev, current.as_mut()) {
                (Some(q), Some(c)) if (p - q).norm_squared() <= gap2 => {
                    if d2 < c.1 {
                        (c.0, c.1) = (p, d2);
                    }
                }
                _ => {
                    if let Some(c) = current.take() {
                        head |= head_open;
                        close(&mut self.spans, c, self.points.len());
                    }
                    head_open = i == 0;
                    current = Some((p, d2, self.points.len() as u32));
                }
            }
            self.points.push(p);
            prev = Some(p);
        }
        // The scan ended inside a cluster. On a full circle it may continue at beam 0.
        if let Some(c) = current {
            close(&mut self.spans, c, self.points.len());
            let joins = !head_open
                && table.wraps
                && head
                && is_return(ranges[0], lidar)
                && prev.is_some_and(|q| {
                    (q - (mount + table.dirs[0] * ranges[0])).norm_squared() <= gap2
                });
            if joins {
                let first = self.spans.remove(0);
                let last = self.spans.last_mut().expect("the cluster just closed");
                if first.near_d2 < last.near_d2 {
                    (last.near, last.near_d2) = (first.near, first.near_d2);
                }
                last.runs[1] = first.runs[0];
            }
        }
        self.nearest_d2 = nearest_d2;
    }

    /// Writes the obstacles to `out` (cleared first) in the world frame of `pose`, where the
    /// scan was taken, each with its return nearest to `ahead` (base frame of `pose`) as its
    /// safety point; returns the distance from the base origin to the nearest return (m),
    /// or `lidar.range_max` when there is none.
    pub fn place(&self, pose: Pose2, ahead: Point2<f64>, out: &mut Vec<Obstacle>) -> f64 {
        out.clear();
        out.extend(self.spans.iter().map(|s| {
            // The first return with the smallest distance wins, in the order of the runs
            // (the first starts the search, so a NaN distance keeps it, as a running minimum
            // would). Indices, and the squared distance written out: the loop's cost.
            let d2 = |i: usize| {
                let (dx, dy) = (self.points[i].x - ahead.x, self.points[i].y - ahead.y);
                dx * dx + dy * dy
            };
            let first = s.runs[0].0 as usize;
            let (mut safe, mut safe_d2) = (first, d2(first));
            for &(a, b) in &s.runs {
                for i in a as usize..b as usize {
                    let d = d2(i);
                    if d < safe_d2 {
                        (safe, safe_d2) = (i, d);
                    }
                }
            }
            let safe = self.points[safe];
            Obstacle {
                point: pose.transform_point(&s.near),
                distance_m: s.near_d2.sqrt(),
                safety_point: pose.transform_point(&safe),
                safety_distance_m: safe_d2.sqrt(),
            }
        }));
        if self.nearest_d2.is_finite() {
            self.nearest_d2.sqrt()
        } else {
            self.range_max_m
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose2;
    use std::f64::consts::PI;

    #[test]
    fn a_held_scan_is_the_same_bit_for_bit_and_any_changed_beam_is_not() {
        let a: Vec<f64> = (0..363).map(|i| 0.5 + 0.01 * i as f64).collect();
        assert!(same_scan(&a, &a.clone()));
        for i in [0, 7, 8, 200, 359, 360, 362] {
            for v in [a[i] + 1e-12, -a[i], f64::NAN, f64::INFINITY] {
                let mut b = a.clone();
                b[i] = v;
                assert!(!same_scan(&a, &b), "beam {i} = {v}");
            }
        }
        let (zero, minus_zero) = (vec![0.0; 9], vec![-0.0; 9]);
        assert!(!same_scan(&zero, &minus_zero));
        let nan = vec![f64::NAN; 9];
        assert!(same_scan(&nan, &nan.clone()));
        assert!(!same_scan(&a, &a[..362]));
        assert!(same_scan(&[], &[]));
    }

    fn run(ranges: &[f64], lidar: &Lidar, pose: Pose2) -> (Vec<Obstacle>, f64) {
        let mut t = BeamTable::default();
        t.update(ranges.len(), lidar);
        let mut out = Vec::new();
        let d = extract_obstacles(ranges, lidar, &t, pose, Point2::new(0.1, 0.0), &mut out);
        (out, d)
    }

    #[test]
    fn no_return_beams_make_no_obstacle() {
        let lidar = Lidar::with_beams(8);
        let ranges = [
            f64::INFINITY,
            f64::NAN,
            -1.0,
            0.1,
            13.0,
            f64::NEG_INFINITY,
            0.0,
            12.5,
        ];
        let (obs, d) = run(&ranges, &lidar, Pose2::default());
        assert!(obs.is_empty());
        assert_eq!(d, lidar.range_max_m);
    }

    #[test]
    fn one_wall_is_one_obstacle_at_its_nearest_point() {
        // A wall x = 1 m in front of the robot, seen by beams within ±40°.
        let lidar = Lidar::with_beams(360);
        let ranges: Vec<f64> = (0..360)
            .map(|i| {
                let a = -PI + i as f64 * lidar.angle_increment_rad;
                if a.abs() <= 40f64.to_radians() {
                    1.0 / a.cos()
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        let (obs, d) = run(&ranges, &lidar, Pose2::default());
        assert_eq!(obs.len(), 1);
        assert!((obs[0].distance_m - 1.0).abs() < 1e-12);
        assert!((obs[0].point.x - 1.0).abs() < 1e-12 && obs[0].point.y.abs() < 1e-9);
        assert!((d - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_long_cluster_keeps_its_point_nearest_to_the_look_ahead_for_the_filter() {
        // A wall y = −0.35 m beside the robot, from x = −1 m to x = 1 m.
        let lidar = Lidar::with_beams(720);
        let ranges: Vec<f64> = (0..720)
            .map(|i| {
                let a = -PI + i as f64 * lidar.angle_increment_rad;
                let t = -0.35 / a.sin();
                let x = t * a.cos();
                if a.sin() < 0.0 && (-1.0..=1.0).contains(&x) {
                    t
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        let mut t = BeamTable::default();
        t.update(720, &lidar);
        let mut out = Vec::new();
        extract_obstacles(
            &ranges,
            &lidar,
            &t,
            Pose2::default(),
            Point2::new(0.3, 0.0),
            &mut out,
        );
        assert_eq!(out.len(), 1, "{out:?}");
        let o = out[0];
        assert!(
            o.point.x.abs() < 0.01 && (o.distance_m - 0.35).abs() < 1e-3,
            "{o:?}"
        );
        // Nearest to the look-ahead point (0.3, 0): the wall point below it.
        assert!((o.safety_point.x - 0.3).abs() < 0.01, "{o:?}");
        assert!((o.safety_distance_m - 0.35).abs() < 1e-3, "{o:?}");
    }

    #[test]
    fn cluster_across_the_seam_of_a_full_scan_is_merged() {
        // Beam 0 points backwards (−π); an obstacle behind the robot spans the seam.
        let lidar = Lidar::with_beams(360);
        let mut ranges = vec![f64::INFINITY; 360];
        for i in (0..5).chain(355..360) {
            ranges[i] = 2.0;
        }
        ranges[1] = 1.95;
        ranges[2] = 1.9;
        ranges[3] = 1.95;
        ranges[100] = 3.0; // a separate post
        let (obs, _) = run(&ranges, &lidar, Pose2::default());
        assert_eq!(obs.len(), 2, "{obs:?}");
        let back = obs.iter().find(|o| o.point.x < 0.0).unwrap();
        assert!((back.distance_m - 1.9).abs() < 1e-12);
    }

    #[test]
    fn far_apart_returns_are_separate_obstacles() {
        let lidar = Lidar::with_beams(4); // beams at −π, −π/2, 0, π/2
        let (obs, d) = run(&[1.0, 2.0, 3.0, 4.0], &lidar, Pose2::default());
        assert_eq!(obs.len(), 4);
        assert_eq!(d, 1.0);
    }

    #[test]
    fn mount_and_pose_carry_returns_into_the_world_frame() {
        let mut lidar = Lidar::with_beams(4);
        lidar.mount = crate::params::Mount::new(0.1, 0.0, PI / 2.0); // rotated left, 10 cm ahead
        // Beam at angle 0 in the lidar frame points along base +y.
        let ranges = [f64::INFINITY, f64::INFINITY, 1.0, f64::INFINITY];
        let pose = pose2(2.0, 3.0, PI); // robot faces −x
        let (obs, d) = run(&ranges, &lidar, pose);
        assert_eq!(obs.len(), 1);
        // Base frame point (0.1, 1.0) → world (2 − 0.1, 3 − 1).
        assert!((obs[0].point.x - 1.9).abs() < 1e-12, "{obs:?}");
        assert!((obs[0].point.y - 2.0).abs() < 1e-12);
        assert!((d - (0.01f64 + 1.0).sqrt()).abs() < 1e-12);
    }
}

#[cfg(test)]
mod bridge_tests {
    use super::*;

    #[test]
    fn a_dropped_beam_does_not_split_an_obstacle_and_a_real_gap_does() {
        let mut lidar = Lidar::with_beams(360);
        let mut t = BeamTable::default();
        t.update(360, &lidar);
        let inf = f64::INFINITY;
        let mut wall = vec![inf; 360];
        for r in &mut wall[170..191] {
            *r = 1.0;
        }
        let mut out = Vec::new();
        let count = |ranges: &[f64], lidar: &Lidar, out: &mut Vec<Obstacle>| {
            extract_obstacles(
                ranges,
                lidar,
                &t,
                Pose2::default(),
                Point2::new(0.3, 0.0),
                out,
            );
            out.len()
        };
        assert_eq!(count(&wall, &lidar, &mut out), 1);
        let mut dropped = wall.clone();
        dropped[180] = inf;
        assert_eq!(count(&dropped, &lidar, &mut out), 1, "bridged");
        let mut gap = dropped.clone();
        gap[181] = inf;
        assert_eq!(count(&gap, &lidar, &mut out), 2, "two beams: a gap");
        lidar.bridge = false;
        assert_eq!(count(&dropped, &lidar, &mut out), 2, "lidar.bridge off");
    }
}
