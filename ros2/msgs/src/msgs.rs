//! The ROS 2 messages the node speaks, field by field as their IDL declares them, so that
//! serde and the CDR encoding ros2-client uses put every field where an rclcpp node expects
//! it: the same order, the same widths (`float32` is `f32`, `float64` is `f64`), strings and
//! sequences with their length prefixes, fixed arrays without one.
//!
//! Units follow REP 103: metres, radians, seconds; angles counter-clockwise.

use serde::{Deserialize, Serialize};

/// `builtin_interfaces/msg/Time`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds since the epoch (s).
    pub sec: i32,
    /// Nanoseconds past `sec` (ns), below 10⁹.
    pub nanosec: u32,
}

impl Time {
    /// The time from seconds since the epoch (s).
    pub fn from_secs_f64(t_s: f64) -> Self {
        let sec = t_s.floor();
        let nanosec = ((t_s - sec) * 1e9).round().min(999_999_999.0);
        Self {
            sec: sec as i32,
            nanosec: nanosec as u32,
        }
    }

    /// Seconds since the epoch (s).
    pub fn as_secs_f64(self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }

    /// The system clock now, as ROS stamps it.
    pub fn now() -> Self {
        let d = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        Self {
            sec: i32::try_from(d.as_secs()).unwrap_or(i32::MAX),
            nanosec: d.subsec_nanos(),
        }
    }
}

/// `std_msgs/msg/Header`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// When the data was acquired.
    pub stamp: Time,
    /// The frame the data is expressed in.
    pub frame_id: String,
}

/// `geometry_msgs/msg/Point` (m).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// z (m).
    pub z: f64,
}

/// `geometry_msgs/msg/Vector3`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    /// x component (m/s for a linear velocity, rad/s for an angular one).
    pub x: f64,
    /// y component.
    pub y: f64,
    /// z component.
    pub z: f64,
}

/// `geometry_msgs/msg/Quaternion`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    /// The identity rotation (the IDL's default w = 1).
    fn default() -> Self {
        Self::from_yaw(0.0)
    }
}

impl Quaternion {
    /// A rotation by `yaw_rad` (rad) about z.
    pub fn from_yaw(yaw_rad: f64) -> Self {
        let (s, c) = (0.5 * yaw_rad).sin_cos();
        Self {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }
    }

    /// The yaw (rad) in (−π, π] of this rotation's x axis projected onto the plane (the
    /// z-y-x Euler yaw), or `None` for a quaternion that is not finite or has norm zero.
    /// The quaternion need not be normalised.
    pub fn yaw(&self) -> Option<f64> {
        let Self { x, y, z, w } = *self;
        let n2 = x * x + y * y + z * z + w * w;
        if !n2.is_finite() || n2 < 1e-12 {
            return None;
        }
        let siny = 2.0 * (w * z + x * y);
        let cosy = n2 - 2.0 * (y * y + z * z);
        if siny == 0.0 && cosy == 0.0 {
            // x axis along ±z: no planar heading.
            return None;
        }
        Some(siny.atan2(cosy))
    }
}

/// `geometry_msgs/msg/Pose`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position (m).
    pub position: Point,
    /// Orientation.
    pub orientation: Quaternion,
}

impl Pose {
    /// A planar pose: at (x (m), y (m)), turned by `yaw_rad` (rad) about z.
    pub fn planar(x_m: f64, y_m: f64, yaw_rad: f64) -> Self {
        Self {
            position: Point {
                x: x_m,
                y: y_m,
                z: 0.0,
            },
            orientation: Quaternion::from_yaw(yaw_rad),
        }
    }
}

/// `geometry_msgs/msg/PoseStamped`: what RViz's "2D Goal Pose" tool sends.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}

/// A row-major 6 × 6 covariance, `float64[36]`: a fixed array, serialised without a length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Covariance(pub [f64; 36]);

impl Default for Covariance {
    fn default() -> Self {
        Self([0.0; 36])
    }
}

impl Serialize for Covariance {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeTuple;
        let mut t = s.serialize_tuple(36)?;
        for v in &self.0 {
            t.serialize_element(v)?;
        }
        t.end()
    }
}

impl<'de> Deserialize<'de> for Covariance {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Covariance;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("36 float64 values")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<Covariance, A::Error> {
                let mut c = [0.0; 36];
                for (i, v) in c.iter_mut().enumerate() {
                    *v = a
                        .next_element()?
                        .ok_or_else(|| serde::de::Error::invalid_length(i, &self))?;
                }
                Ok(Covariance(c))
            }
        }
        d.deserialize_tuple(36, V)
    }
}

/// `geometry_msgs/msg/PoseWithCovariance`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// The pose.
    pub pose: Pose,
    /// Its covariance (x, y, z, rotations about x, y, z).
    pub covariance: Covariance,
}

/// `geometry_msgs/msg/Twist`: what `/cmd_vel` carries.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity (m/s); x forward.
    pub linear: Vector3,
    /// Angular velocity (rad/s); z counter-clockwise.
    pub angular: Vector3,
}

impl Twist {
    /// A planar command: forward speed `v_m_s` (m/s) and yaw rate `omega_rad_s` (rad/s).
    pub fn planar(v_m_s: f64, omega_rad_s: f64) -> Self {
        Self {
            linear: Vector3 {
                x: v_m_s,
                ..Vector3::default()
            },
            angular: Vector3 {
                z: omega_rad_s,
                ..Vector3::default()
            },
        }
    }
}

/// `geometry_msgs/msg/TwistWithCovariance`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    /// The twist.
    pub twist: Twist,
    /// Its covariance.
    pub covariance: Covariance,
}

/// `nav_msgs/msg/Odometry`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    /// Stamp, and the frame of the pose (the odometry frame, e.g. `odom`).
    pub header: Header,
    /// The frame of the twist (the base, e.g. `base_footprint`).
    pub child_frame_id: String,
    /// Pose in `header.frame_id`.
    pub pose: PoseWithCovariance,
    /// Twist in `child_frame_id`.
    pub twist: TwistWithCovariance,
}

/// `sensor_msgs/msg/LaserScan`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LaserScan {
    /// Stamp of the first beam, and the lidar's frame.
    pub header: Header,
    /// Angle of the first beam (rad).
    pub angle_min: f32,
    /// Angle of the last beam (rad).
    pub angle_max: f32,
    /// Angle between beams (rad).
    pub angle_increment: f32,
    /// Time between beams (s).
    pub time_increment: f32,
    /// Time between scans (s).
    pub scan_time: f32,
    /// Shortest valid range (m).
    pub range_min: f32,
    /// Longest valid range (m).
    pub range_max: f32,
    /// Ranges (m); outside [range_min, range_max], inf or NaN: no return.
    pub ranges: Vec<f32>,
    /// Intensities (device units); may be empty.
    pub intensities: Vec<f32>,
}

/// `std_msgs/msg/Int32`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Int32 {
    /// The value.
    pub data: i32,
}

/// `std_msgs/msg/Float64`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Float64 {
    /// The value.
    pub data: f64,
}

/// `rcl_interfaces/msg/ParameterValue`: one of nine types, named by `type_` (the
/// `rcl_interfaces/msg/ParameterType` constants: 1 bool, 2 integer, 3 double, 4 string).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ParameterValue {
    /// Which field holds the value (0: not set).
    pub type_: u8,
    /// The value of a bool.
    pub bool_value: bool,
    /// The value of an integer.
    pub integer_value: i64,
    /// The value of a double.
    pub double_value: f64,
    /// The value of a string.
    pub string_value: String,
    /// The value of a byte array.
    pub byte_array_value: Vec<u8>,
    /// The value of a bool array.
    pub bool_array_value: Vec<bool>,
    /// The value of an integer array.
    pub integer_array_value: Vec<i64>,
    /// The value of a double array.
    pub double_array_value: Vec<f64>,
    /// The value of a string array.
    pub string_array_value: Vec<String>,
}

/// `rcl_interfaces/msg/Parameter`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Parameter {
    /// Its name.
    pub name: String,
    /// Its value.
    pub value: ParameterValue,
}

/// `rcl_interfaces/msg/ParameterEvent`: what a node's parameters became, on
/// `/parameter_events`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ParameterEvent {
    /// When.
    pub stamp: Time,
    /// The node's fully qualified name.
    pub node: String,
    /// Parameters declared.
    pub new_parameters: Vec<Parameter>,
    /// Parameters set.
    pub changed_parameters: Vec<Parameter>,
    /// Parameters undeclared.
    pub deleted_parameters: Vec<Parameter>,
}

/// `std_msgs/msg/String`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Text {
    /// The text.
    pub data: String,
}

/// `rosgraph_msgs/msg/Clock`: simulated time, as a simulator publishes it on `/clock`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Clock {
    /// The simulated time now.
    pub clock: Time,
}

/// `builtin_interfaces/msg/Duration`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Duration {
    /// Whole seconds (s).
    pub sec: i32,
    /// Nanoseconds past `sec` (ns), below 10⁹.
    pub nanosec: u32,
}

/// `std_msgs/msg/ColorRGBA`: each channel in [0, 1].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ColorRgba {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Opacity.
    pub a: f32,
}

/// `visualization_msgs/msg/UVCoordinate`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UvCoordinate {
    /// u.
    pub u: f32,
    /// v.
    pub v: f32,
}

/// `sensor_msgs/msg/CompressedImage`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CompressedImage {
    /// Stamp and frame.
    pub header: Header,
    /// The image format, e.g. `png`.
    pub format: String,
    /// The compressed image.
    pub data: Vec<u8>,
}

/// `visualization_msgs/msg/MeshFile`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MeshFile {
    /// The file's name.
    pub filename: String,
    /// Its contents.
    pub data: Vec<u8>,
}

/// `visualization_msgs/msg/Marker`, in the layout of ROS 2 Iron and later (Jazzy, Kilted):
/// with the texture, UV and mesh-file fields.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Marker {
    /// Stamp and frame.
    pub header: Header,
    /// The namespace: with `id`, what the marker replaces.
    pub ns: String,
    /// Its id in `ns`.
    pub id: i32,
    /// [`Marker::ARROW`], [`Marker::SPHERE_LIST`], [`Marker::LINE_STRIP`], …
    pub r#type: i32,
    /// [`Marker::ADD`] or [`Marker::DELETE`].
    pub action: i32,
    /// Its pose in `header.frame_id`.
    pub pose: Pose,
    /// Its size (m) (an arrow from points: shaft diameter, head diameter, head length).
    pub scale: Vector3,
    /// Its colour.
    pub color: ColorRgba,
    /// How long it stays without a new one; zero: until replaced.
    pub lifetime: Duration,
    /// Re-transformed into its frame each frame.
    pub frame_locked: bool,
    /// The points of a list, strip or arrow (m).
    pub points: Vec<Point>,
    /// Per-point colours.
    pub colors: Vec<ColorRgba>,
    /// Texture resource.
    pub texture_resource: String,
    /// Texture.
    pub texture: CompressedImage,
    /// Texture coordinates.
    pub uv_coordinates: Vec<UvCoordinate>,
    /// Text of a text marker.
    pub text: String,
    /// Mesh resource.
    pub mesh_resource: String,
    /// Mesh file.
    pub mesh_file: MeshFile,
    /// Use the mesh's own materials.
    pub mesh_use_embedded_materials: bool,
}

impl Marker {
    /// An arrow.
    pub const ARROW: i32 = 0;
    /// A sphere per point.
    pub const SPHERE_LIST: i32 = 7;
    /// A line through the points.
    pub const LINE_STRIP: i32 = 4;
    /// Add or replace.
    pub const ADD: i32 = 0;
    /// Remove the marker of this `ns` and `id`.
    pub const DELETE: i32 = 2;
}

/// `visualization_msgs/msg/MarkerArray`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MarkerArray {
    /// The markers.
    pub markers: Vec<Marker>,
}

/// `nav_msgs/msg/Path`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Path {
    /// Stamp and frame.
    pub header: Header,
    /// The poses along it.
    pub poses: Vec<PoseStamped>,
}

/// The ROS type (package, name) of each message, as `MessageTypeName::new` takes it, and
/// its `ros2msg` definition, as `ros2 bag record` writes it into an MCAP schema: the type's
/// own fields, then each type it uses once, after a line of `=` and `MSG: package/Type`.
pub trait RosType {
    /// Package and type name, e.g. `("sensor_msgs", "LaserScan")`.
    const TYPE: (&'static str, &'static str);
    /// The `ros2msg` definition.
    const DEFINITION: &'static str;
}

/// The full name `package/msg/Type` of `M`, as MCAP schemas and rosbag2 name it.
pub fn type_name<M: RosType>() -> String {
    format!("{}/msg/{}", M::TYPE.0, M::TYPE.1)
}

/// The fields of each type, as its `.msg` file declares them.
macro_rules! fields {
    (Time) => { "int32 sec\nuint32 nanosec\n" };
    (Duration) => { "int32 sec\nuint32 nanosec\n" };
    (Header) => { "builtin_interfaces/Time stamp\nstring frame_id\n" };
    (Point) => { "float64 x\nfloat64 y\nfloat64 z\n" };
    (Vector3) => { "float64 x\nfloat64 y\nfloat64 z\n" };
    (Quaternion) => { "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n" };
    (Pose) => { "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n" };
    (PoseStamped) => { "std_msgs/Header header\ngeometry_msgs/Pose pose\n" };
    (PoseWithCovariance) => { "geometry_msgs/Pose pose\nfloat64[36] covariance\n" };
    (Twist) => { "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n" };
    (TwistWithCovariance) => { "geometry_msgs/Twist twist\nfloat64[36] covariance\n" };
    (Odometry) => {
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n\
         geometry_msgs/TwistWithCovariance twist\n"
    };
    (LaserScan) => {
        "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\n\
         float32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\n\
         float32[] ranges\nfloat32[] intensities\n"
    };
    (Int32) => { "int32 data\n" };
    (Float64) => { "float64 data\n" };
    (ParameterValue) => {
        "uint8 type\nbool bool_value\nint64 integer_value\nfloat64 double_value\n\
         string string_value\nbyte[] byte_array_value\nbool[] bool_array_value\n\
         int64[] integer_array_value\nfloat64[] double_array_value\nstring[] string_array_value\n"
    };
    (Parameter) => { "string name\nrcl_interfaces/ParameterValue value\n" };
    (ParameterEvent) => {
        "builtin_interfaces/Time stamp\nstring node\nrcl_interfaces/Parameter[] new_parameters\n\
         rcl_interfaces/Parameter[] changed_parameters\nrcl_interfaces/Parameter[] deleted_parameters\n"
    };
    (String) => { "string data\n" };
    (Clock) => { "builtin_interfaces/Time clock\n" };
    (ColorRGBA) => { "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n" };
    (UVCoordinate) => { "float32 u\nfloat32 v\n" };
    (CompressedImage) => { "std_msgs/Header header\nstring format\nuint8[] data\n" };
    (MeshFile) => { "string filename\nuint8[] data\n" };
    (Marker) => {
        "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n\
         geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n\
         builtin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\n\
         std_msgs/ColorRGBA[] colors\nstring texture_resource\nsensor_msgs/CompressedImage texture\n\
         visualization_msgs/UVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\n\
         visualization_msgs/MeshFile mesh_file\nbool mesh_use_embedded_materials\n"
    };
    (MarkerArray) => { "visualization_msgs/Marker[] markers\n" };
    (Path) => { "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n" };
}

/// One type a definition uses: a separator line, `MSG: package/Type`, its fields.
macro_rules! dep {
    ($pkg:literal $ty:ident) => {
        concat!(
            "================================================================================\nMSG: ",
            $pkg,
            "/",
            stringify!($ty),
            "\n",
            fields!($ty)
        )
    };
}

/// The types a `std_msgs/Header` or a `geometry_msgs/Pose` field brings along.
macro_rules! deps {
    (Header) => {
        concat!(dep!("std_msgs" Header), dep!("builtin_interfaces" Time))
    };
    (Pose) => {
        concat!(
            dep!("geometry_msgs" Pose),
            dep!("geometry_msgs" Point),
            dep!("geometry_msgs" Quaternion)
        )
    };
}

impl RosType for LaserScan {
    const TYPE: (&'static str, &'static str) = ("sensor_msgs", "LaserScan");
    const DEFINITION: &'static str = concat!(fields!(LaserScan), deps!(Header));
}
impl RosType for Odometry {
    const TYPE: (&'static str, &'static str) = ("nav_msgs", "Odometry");
    const DEFINITION: &'static str = concat!(
        fields!(Odometry),
        deps!(Header),
        dep!("geometry_msgs" PoseWithCovariance),
        deps!(Pose),
        dep!("geometry_msgs" TwistWithCovariance),
        dep!("geometry_msgs" Twist),
        dep!("geometry_msgs" Vector3)
    );
}
impl RosType for PoseStamped {
    const TYPE: (&'static str, &'static str) = ("geometry_msgs", "PoseStamped");
    const DEFINITION: &'static str = concat!(fields!(PoseStamped), deps!(Header), deps!(Pose));
}
impl RosType for Twist {
    const TYPE: (&'static str, &'static str) = ("geometry_msgs", "Twist");
    const DEFINITION: &'static str = concat!(fields!(Twist), dep!("geometry_msgs" Vector3));
}
impl RosType for Int32 {
    const TYPE: (&'static str, &'static str) = ("std_msgs", "Int32");
    const DEFINITION: &'static str = fields!(Int32);
}
impl RosType for MarkerArray {
    const TYPE: (&'static str, &'static str) = ("visualization_msgs", "MarkerArray");
    const DEFINITION: &'static str = concat!(
        fields!(MarkerArray),
        dep!("visualization_msgs" Marker),
        deps!(Header),
        deps!(Pose),
        dep!("geometry_msgs" Vector3),
        dep!("std_msgs" ColorRGBA),
        dep!("builtin_interfaces" Duration),
        dep!("sensor_msgs" CompressedImage),
        dep!("visualization_msgs" UVCoordinate),
        dep!("visualization_msgs" MeshFile)
    );
}
impl RosType for Path {
    const TYPE: (&'static str, &'static str) = ("nav_msgs", "Path");
    const DEFINITION: &'static str = concat!(
        fields!(Path),
        deps!(Header),
        dep!("geometry_msgs" PoseStamped),
        deps!(Pose)
    );
}
impl RosType for Clock {
    const TYPE: (&'static str, &'static str) = ("rosgraph_msgs", "Clock");
    const DEFINITION: &'static str = concat!(fields!(Clock), dep!("builtin_interfaces" Time));
}
impl RosType for Float64 {
    const TYPE: (&'static str, &'static str) = ("std_msgs", "Float64");
    const DEFINITION: &'static str = fields!(Float64);
}
impl RosType for ParameterEvent {
    const TYPE: (&'static str, &'static str) = ("rcl_interfaces", "ParameterEvent");
    const DEFINITION: &'static str = concat!(
        fields!(ParameterEvent),
        dep!("builtin_interfaces" Time),
        dep!("rcl_interfaces" Parameter),
        dep!("rcl_interfaces" ParameterValue)
    );
}
impl RosType for Text {
    const TYPE: (&'static str, &'static str) = ("std_msgs", "String");
    const DEFINITION: &'static str = fields!(String);
}
