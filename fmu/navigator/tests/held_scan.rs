//! A scan held between lidar updates (the same ranges, bit for bit, at a later step) is
//! placed where it was taken, not at the robot's later pose; the safety rows' point follows
//! the robot; and an FMU state saved between the two steps continues identically.

use navigator::geometry::{Point2, Pose2, pose2};
use navigator::{Navigator, Params};

const BEAMS: usize = 360;

/// A post ahead of a robot at the origin facing +x: beam 180 (beam i at −π + i·2π/360 in
/// the lidar frame, so straight ahead) returns 0.9 m, its neighbours 0.91 m.
fn post_ahead() -> Vec<f64> {
    let mut r = vec![f64::INFINITY; BEAMS];
    r[179] = 0.91;
    r[180] = 0.9;
    r[181] = 0.91;
    r
}

fn nearest_point(nav: &Navigator) -> (f64, f64) {
    let o = nav
        .obstacles()
        .iter()
        .min_by(|a, b| a.distance_m.total_cmp(&b.distance_m))
        .expect("the post");
    (o.point.x, o.point.y)
}

#[test]
fn a_held_scan_stays_where_it_was_taken() {
    let goal = pose2(5.0, 0.0, 0.0);
    let mut nav = Navigator::new(Params::with_beams(BEAMS)).unwrap();
    let scan = post_ahead();
    nav.step(Pose2::default(), goal, &scan, 0.05);
    let taken = nearest_point(&nav);
    assert!(
        (taken.0 - 0.9).abs() < 1e-12 && taken.1.abs() < 1e-12,
        "{taken:?}"
    );

    // The robot has turned by 0.3 rad and moved; the lidar has not turned yet.
    let later = pose2(0.05, 0.01, 0.3);
    let mut saved = Vec::new();
    nav.save(&mut saved);
    nav.step(later, goal, &scan, 0.05);
    assert_eq!(
        nearest_point(&nav),
        taken,
        "the held scan is where it was taken"
    );
    // The safety point is the post's return nearest the look-ahead point of the new pose,
    // at the distance from that point.
    let o = nav.obstacles()[0];
    let ahead = later.transform_point(&Point2::new(0.1, 0.0));
    let d = (o.safety_point - ahead).norm();
    assert!(
        (d - o.safety_distance_m).abs() < 1e-12,
        "{d} vs {}",
        o.safety_distance_m
    );

    // A restored state knows where the held scan was taken.
    let mut fresh = Navigator::new(Params::with_beams(BEAMS)).unwrap();
    fresh.load(&saved).unwrap();
    fresh.step(later, goal, &scan, 0.05);
    assert_eq!(nearest_point(&fresh), taken);
    assert_eq!(fresh.obstacles(), nav.obstacles());

    // A new scan (other bits) is taken at the pose of its step.
    let mut next = scan;
    next[179] = 0.92;
    nav.step(later, goal, &next, 0.05);
    let at = later.transform_point(&Point2::new(0.9, 0.0));
    let moved = nearest_point(&nav);
    assert!(
        (moved.0 - at.x).abs() < 1e-12 && (moved.1 - at.y).abs() < 1e-12,
        "{moved:?} vs {at:?}"
    );
}

/// A seeded scan of walls and posts, with a wall across beam 0 so that a cluster wraps past
/// the last beam, single missing beams (bridged) and a few dropped ones.
fn cluttered() -> Vec<f64> {
    let mut r: Vec<f64> = (0..BEAMS)
        .map(|i| {
            let a = -std::f64::consts::PI + i as f64 * std::f64::consts::TAU / BEAMS as f64;
            // A wall x = −1.2 m behind the robot (beam 0 looks backwards), posts at the sides.
            if a.cos() < -0.5 {
                -1.2 / a.cos()
            } else if (a - 1.2).abs() < 0.08 || (a + 0.7).abs() < 0.05 {
                0.8 + 0.3 * a.sin().abs()
            } else {
                f64::INFINITY
            }
        })
        .collect();
    for i in [3, 97, 150, 301, 355] {
        r[i] = f64::INFINITY;
    }
    r
}

#[test]
fn a_held_scan_is_clustered_once_and_placed_as_a_fresh_one_would_be() {
    let goal = pose2(5.0, 0.5, 0.0);
    let scan = cluttered();
    let mut params = Params::with_beams(BEAMS);
    let mut nav = Navigator::new(params).unwrap();
    nav.step(Pose2::default(), goal, &scan, 0.05);
    let wraps = nav.obstacles().len();
    assert!(wraps >= 3, "walls and posts: {wraps} obstacles");
    // Each later step sees the same scan from another pose; a navigator restored from the
    // state before the step clusters it anew and must agree bit for bit, and so must one
    // whose lidar settings changed between the steps.
    for k in 1..8 {
        let mut saved = Vec::new();
        nav.save(&mut saved);
        let pose = pose2(0.03 * f64::from(k), 0.01 * f64::from(k), 0.2 * f64::from(k));
        if k == 5 {
            params.lidar.cluster_gap_m *= 0.5;
            nav.set_params(params).unwrap();
        }
        let out = nav.step(pose, goal, &scan, 0.05);
        let mut fresh = Navigator::new(params).unwrap();
        fresh.load(&saved).unwrap();
        let again = fresh.step(pose, goal, &scan, 0.05);
        assert_eq!(nav.obstacles(), fresh.obstacles(), "step {k}");
        assert_eq!(format!("{out:?}"), format!("{again:?}"), "step {k}");
    }
    assert_ne!(
        nav.obstacles().len(),
        wraps,
        "a smaller cluster gap splits clusters: the settings change was seen"
    );
}
