//! The node's topic names.

/// The topic names (absolute or relative ROS names).
#[derive(Clone, Debug)]
pub struct Topics {
    /// `sensor_msgs/msg/LaserScan` in.
    pub scan: String,
    /// `nav_msgs/msg/Odometry` in.
    pub odom: String,
    /// `geometry_msgs/msg/PoseStamped` in.
    pub goal: String,
    /// `geometry_msgs/msg/Twist` out; the Kobuki driver listens on `/commands/velocity`.
    pub cmd_vel: String,
    /// `std_msgs/msg/Int32` out: the FMU's `status.code`, or the node's brake code.
    pub status: String,
    /// `std_msgs/msg/Int32` out: the FMU's `filter.status`, −1 while braked.
    pub filter_status: String,
    /// `std_msgs/msg/String` out: "driving", or why the robot is braked.
    pub status_text: String,
    /// `geometry_msgs/msg/PoseStamped` out: the current middle goal, for RViz.
    pub middle_goal: String,
    /// `visualization_msgs/msg/MarkerArray` out: what the navigator sees ([`crate::markers`]).
    pub markers: String,
    /// `nav_msgs/msg/Path` out: the planned path while escaping.
    pub plan: String,
}

impl Default for Topics {
    fn default() -> Self {
        Self {
            scan: "/scan".into(),
            odom: "/odom".into(),
            goal: "/goal_pose".into(),
            cmd_vel: "/cmd_vel".into(),
            status: "/navigator/status".into(),
            filter_status: "/navigator/filter_status".into(),
            status_text: "/navigator/status_text".into(),
            middle_goal: "/navigator/middle_goal".into(),
            markers: "/kobuki_navigator/markers".into(),
            plan: "/kobuki_navigator/plan".into(),
        }
    }
}
