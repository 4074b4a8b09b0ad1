//! What RViz shows of a tick: the navigator's [`View`] as a `visualization_msgs/MarkerArray`
//! (`~/markers`) and, while escaping, its planned path as a `nav_msgs/Path` (`~/plan`), all
//! in the odometry frame.
//!
//! The markers, each a namespace of its own:
//! - `obstacles`: a sphere at each obstacle point the potential field used;
//! - `forces`: arrows from the robot, id 0 attractive (green), 1 repulsive (red), 2 total
//!   (blue), each the FMU's force vector drawn in metres;
//! - `middle_goal`: an arrow at the current middle goal, along its heading;
//! - `plan`: a line from the robot along the planned path, while escaping; deleted when not.

use crate::msgs::{
    ColorRgba, Duration, Header, Marker, MarkerArray, Path, Point, Pose, PoseStamped, Vector3,
};

pub use navigator_interface::stepper::View;

/// The marker namespaces, in the order of the array.
pub const NAMESPACES: [&str; 4] = ["obstacles", "forces", "middle_goal", "plan"];

const fn color(r: f32, g: f32, b: f32) -> ColorRgba {
    ColorRgba { r, g, b, a: 0.9 }
}

fn point(x: f64, y: f64) -> Point {
    Point { x, y, z: 0.0 }
}

/// The markers of `view`, with the robot at `robot` (x, y (m), yaw (rad)) and the middle
/// goal `mid` (x, y (m), θ (rad)); `header` stamps each, and each lives `lifetime_s` (s)
/// unless replaced, so that a stopped node's markers fade.
pub fn marker_array(
    view: &View,
    robot: (f64, f64, f64),
    mid: (f64, f64, f64),
    header: &Header,
    lifetime_s: f64,
) -> MarkerArray {
    let lifetime = Duration {
        sec: lifetime_s.floor() as i32,
        nanosec: ((lifetime_s - lifetime_s.floor()) * 1e9) as u32,
    };
    let base = |ns: &str, id: i32, r#type: i32| Marker {
        header: header.clone(),
        ns: ns.into(),
        id,
        r#type,
        action: Marker::ADD,
        lifetime,
        ..Marker::default()
    };
    let mut markers = Vec::with_capacity(6);
    markers.push(Marker {
        points: view.obstacles.iter().map(|&(x, y)| point(x, y)).collect(),
        scale: Vector3 {
            x: 0.08,
            y: 0.08,
            z: 0.08,
        },
        color: color(1.0, 0.55, 0.0),
        ..base(NAMESPACES[0], 0, Marker::SPHERE_LIST)
    });
    for (id, (f, c)) in [
        (view.attractive, color(0.1, 0.8, 0.1)),
        (view.repulsive, color(0.9, 0.1, 0.1)),
        (view.total, color(0.1, 0.3, 1.0)),
    ]
    .into_iter()
    .enumerate()
    {
        markers.push(Marker {
            points: vec![point(robot.0, robot.1), point(robot.0 + f.0, robot.1 + f.1)],
            scale: Vector3 {
                x: 0.03,
                y: 0.07,
                z: 0.1,
            },
            color: c,
            ..base(NAMESPACES[1], id as i32, Marker::ARROW)
        });
    }
    markers.push(Marker {
        pose: Pose::planar(mid.0, mid.1, mid.2),
        scale: Vector3 {
            x: 0.3,
            y: 0.05,
            z: 0.05,
        },
        color: color(0.6, 0.2, 0.8),
        ..base(NAMESPACES[2], 0, Marker::ARROW)
    });
    if view.plan.is_empty() {
        markers.push(Marker {
            action: Marker::DELETE,
            ..base(NAMESPACES[3], 0, Marker::LINE_STRIP)
        });
    } else {
        markers.push(Marker {
            points: std::iter::once(point(robot.0, robot.1))
                .chain(view.plan.iter().map(|&(x, y)| point(x, y)))
                .collect(),
            scale: Vector3 {
                x: 0.03,
                ..Vector3::default()
            },
            color: color(0.0, 0.8, 0.8),
            ..base(NAMESPACES[3], 0, Marker::LINE_STRIP)
        });
    }
    MarkerArray { markers }
}

/// The planned path as a `nav_msgs/Path`: the robot, then each point, headed along the
/// segment to the next (the last keeps the heading before it). Empty when not escaping.
pub fn plan_path(view: &View, robot: (f64, f64, f64), header: &Header) -> Path {
    let mut pts = Vec::with_capacity(view.plan.len() + 1);
    if !view.plan.is_empty() {
        pts.push((robot.0, robot.1));
        pts.extend(view.plan.iter().copied());
    }
    let mut heading = robot.2;
    let poses = (0..pts.len())
        .map(|i| {
            if let Some(n) = pts.get(i + 1) {
                let (dx, dy) = (n.0 - pts[i].0, n.1 - pts[i].1);
                if dx != 0.0 || dy != 0.0 {
                    heading = dy.atan2(dx);
                }
            }
            PoseStamped {
                header: header.clone(),
                pose: Pose::planar(pts[i].0, pts[i].1, heading),
            }
        })
        .collect();
    Path {
        header: header.clone(),
        poses,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view(plan: Vec<(f64, f64)>) -> View {
        View {
            attractive: (1.0, 0.5),
            repulsive: (-0.25, 0.0),
            total: (0.75, 0.5),
            obstacles: vec![(1.0, 2.0), (3.0, -1.0)],
            plan,
        }
    }

    #[test]
    fn every_namespace_is_there_and_the_arrows_start_at_the_robot() {
        let h = Header {
            frame_id: "odom".into(),
            ..Header::default()
        };
        let a = marker_array(&view(vec![]), (1.0, 1.0, 0.0), (2.0, 1.0, 0.5), &h, 0.6);
        let ns: Vec<&str> = a.markers.iter().map(|m| m.ns.as_str()).collect();
        assert_eq!(
            ns,
            [
                "obstacles",
                "forces",
                "forces",
                "forces",
                "middle_goal",
                "plan"
            ]
        );
        assert_eq!(a.markers[0].points.len(), 2);
        let total = &a.markers[3];
        assert_eq!(total.points[0], point(1.0, 1.0));
        assert_eq!(total.points[1], point(1.75, 1.5));
        assert_eq!(a.markers[5].action, Marker::DELETE, "no plan: deleted");
        assert!(a.markers.iter().all(|m| m.header.frame_id == "odom"));
        assert_eq!(
            (a.markers[0].lifetime.sec, a.markers[0].lifetime.nanosec),
            (0, 600_000_000)
        );
    }

    #[test]
    fn the_plan_starts_at_the_robot_and_heads_along_its_segments() {
        let h = Header::default();
        let v = view(vec![(1.0, 0.0), (1.0, 1.0)]);
        let p = plan_path(&v, (0.0, 0.0, 3.0), &h);
        assert_eq!(p.poses.len(), 3);
        let yaw = |i: usize| p.poses[i].pose.orientation.yaw().unwrap();
        assert!(yaw(0).abs() < 1e-12);
        assert!((yaw(1) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((yaw(2) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(
            plan_path(&view(vec![]), (0.0, 0.0, 0.0), &h)
                .poses
                .is_empty()
        );
        let a = marker_array(&v, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), &h, 1.0);
        assert_eq!(a.markers[5].points.len(), 3);
    }
}
