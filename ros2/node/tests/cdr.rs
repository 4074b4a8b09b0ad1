//! The messages through the CDR adapter ros2-client writes and reads them with: byte for byte
//! as the ROS 2 IDL lays them out (classic CDR, little endian: each primitive aligned to its
//! size, strings as a u32 length with the NUL counted, sequences as a u32 count, fixed arrays
//! bare), and back.

use byteorder::LittleEndian;
use ros2_client::dds::rustdds::no_key::{DeserializerAdapter, SerializerAdapter};
use ros2_client::dds::rustdds::{
    CDRDeserializerAdapter, CDRSerializerAdapter, RepresentationIdentifier,
};

use ros2_node::msgs::{
    Covariance, Header, Int32, LaserScan, Odometry, Point, Pose, PoseStamped, Quaternion, Text,
    Time, Twist, Vector3,
};

fn encode<M: serde::Serialize>(m: &M) -> Vec<u8> {
    CDRSerializerAdapter::<M, LittleEndian>::to_bytes(m)
        .expect("encodes")
        .to_vec()
}

fn decode<M: serde::de::DeserializeOwned + 'static>(b: &[u8]) -> M {
    CDRDeserializerAdapter::<M>::from_bytes(b, RepresentationIdentifier::CDR_LE).expect("decodes")
}

/// A byte buffer written field by field, with CDR's alignment.
#[derive(Default)]
struct Cdr(Vec<u8>);

impl Cdr {
    fn align(&mut self, n: usize) -> &mut Self {
        while !self.0.len().is_multiple_of(n) {
            self.0.push(0);
        }
        self
    }
    fn i32(&mut self, v: i32) -> &mut Self {
        self.align(4).0.extend(v.to_le_bytes());
        self
    }
    fn u32(&mut self, v: u32) -> &mut Self {
        self.align(4).0.extend(v.to_le_bytes());
        self
    }
    fn f32(&mut self, v: f32) -> &mut Self {
        self.align(4).0.extend(v.to_le_bytes());
        self
    }
    fn f64(&mut self, v: f64) -> &mut Self {
        self.align(8).0.extend(v.to_le_bytes());
        self
    }
    fn string(&mut self, s: &str) -> &mut Self {
        self.u32(s.len() as u32 + 1);
        self.0.extend(s.as_bytes());
        self.0.push(0);
        self
    }
    fn header(&mut self, h: &Header) -> &mut Self {
        self.i32(h.stamp.sec)
            .u32(h.stamp.nanosec)
            .string(&h.frame_id)
    }
    fn pose(&mut self, p: &Pose) -> &mut Self {
        let (a, q) = (p.position, p.orientation);
        self.f64(a.x)
            .f64(a.y)
            .f64(a.z)
            .f64(q.x)
            .f64(q.y)
            .f64(q.z)
            .f64(q.w)
    }
    fn twist(&mut self, t: &Twist) -> &mut Self {
        let (l, a) = (t.linear, t.angular);
        self.f64(l.x).f64(l.y).f64(l.z).f64(a.x).f64(a.y).f64(a.z)
    }
    fn covariance(&mut self, c: &Covariance) -> &mut Self {
        for v in c.0 {
            self.f64(v);
        }
        self
    }
}

fn header(frame: &str) -> Header {
    Header {
        stamp: Time {
            sec: 1_765_000_000,
            nanosec: 123_456_789,
        },
        frame_id: frame.into(),
    }
}

fn covariance(k: f64) -> Covariance {
    let mut c = [0.0; 36];
    for (i, v) in c.iter_mut().enumerate() {
        *v = k + i as f64;
    }
    Covariance(c)
}

#[test]
fn laser_scan_is_laid_out_as_its_idl() {
    let m = LaserScan {
        header: header("laser"),
        angle_min: -3.1,
        angle_max: 3.1,
        angle_increment: 0.0087,
        time_increment: 1e-4,
        scan_time: 0.1,
        range_min: 0.15,
        range_max: 12.0,
        ranges: vec![1.5, f32::INFINITY, 0.0],
        intensities: vec![47.0, 0.0, 3.0],
    };
    let mut e = Cdr::default();
    e.header(&m.header);
    for v in [
        m.angle_min,
        m.angle_max,
        m.angle_increment,
        m.time_increment,
        m.scan_time,
    ] {
        e.f32(v);
    }
    e.f32(m.range_min).f32(m.range_max).u32(3);
    for v in &m.ranges {
        e.f32(*v);
    }
    e.u32(3);
    for v in &m.intensities {
        e.f32(*v);
    }
    let bytes = encode(&m);
    assert_eq!(bytes, e.0);
    // "laser" takes 4 + 6 bytes after the stamp; angle_min is aligned to offset 20.
    assert_eq!(&bytes[20..24], &(-3.1f32).to_le_bytes());
    assert_eq!(decode::<LaserScan>(&bytes), m);
}

#[test]
fn odometry_is_laid_out_as_its_idl() {
    let mut m = Odometry {
        header: header("odom"),
        child_frame_id: "base_footprint".into(),
        ..Odometry::default()
    };
    m.pose.pose = Pose {
        position: Point {
            x: 1.25,
            y: -2.5,
            z: 0.0,
        },
        orientation: Quaternion::from_yaw(0.7),
    };
    m.pose.covariance = covariance(100.0);
    m.twist.twist = Twist::planar(0.3, -0.2);
    m.twist.covariance = covariance(200.0);
    let mut e = Cdr::default();
    e.header(&m.header)
        .string(&m.child_frame_id)
        .pose(&m.pose.pose)
        .covariance(&m.pose.covariance)
        .twist(&m.twist.twist)
        .covariance(&m.twist.covariance);
    let bytes = encode(&m);
    assert_eq!(bytes, e.0);
    // Header 17 bytes, child_frame_id from 20 to 39, the pose's doubles from 40; two
    // 36-double covariances: 720 bytes in all.
    assert_eq!(bytes.len(), 720);
    assert_eq!(&bytes[40..48], &1.25f64.to_le_bytes());
    let back = decode::<Odometry>(&bytes);
    assert_eq!(back, m);
    assert!((back.pose.pose.orientation.yaw().unwrap() - 0.7).abs() < 1e-12);
}

#[test]
fn pose_stamped_twist_and_std_msgs_are_laid_out_as_their_idl() {
    let m = PoseStamped {
        header: header("map"),
        pose: Pose {
            position: Point {
                x: 4.0,
                y: 0.5,
                z: 0.0,
            },
            orientation: Quaternion::from_yaw(-1.0),
        },
    };
    let mut e = Cdr::default();
    e.header(&m.header).pose(&m.pose);
    let bytes = encode(&m);
    assert_eq!(bytes, e.0);
    assert_eq!(
        bytes.len(),
        16 + 56,
        "the pose's doubles start at 16, after 12 + 4 bytes"
    );
    assert_eq!(decode::<PoseStamped>(&bytes), m);

    let t = Twist {
        linear: Vector3 {
            x: 0.5,
            y: 0.0,
            z: 0.0,
        },
        angular: Vector3 {
            x: 0.0,
            y: 0.0,
            z: -1.25,
        },
    };
    let mut e = Cdr::default();
    e.twist(&t);
    assert_eq!(encode(&t), e.0);
    assert_eq!(decode::<Twist>(&encode(&t)), t);

    let mut e = Cdr::default();
    e.i32(-16);
    assert_eq!(encode(&Int32 { data: -16 }), e.0);
    let s = Text {
        data: "braking: no scan".into(),
    };
    let mut e = Cdr::default();
    e.string(&s.data);
    assert_eq!(encode(&s), e.0);
    assert_eq!(decode::<Text>(&encode(&s)), s);
}

#[test]
fn yaw_comes_from_any_scaled_quaternion_and_none_from_a_degenerate_one() {
    for yaw in [-3.0, -1.0, 0.0, 0.5, 3.1] {
        let mut q = Quaternion::from_yaw(yaw);
        assert!((q.yaw().unwrap() - yaw).abs() < 1e-12);
        q.z *= 3.0;
        q.w *= 3.0;
        assert!((q.yaw().unwrap() - yaw).abs() < 1e-12, "scaled");
    }
    let zero = Quaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 0.0,
    };
    assert_eq!(zero.yaw(), None);
    let nan = Quaternion {
        w: f64::NAN,
        ..Quaternion::default()
    };
    assert_eq!(nan.yaw(), None);
    // Time round trip.
    let t = Time::from_secs_f64(1_765_000_000.25);
    assert_eq!((t.sec, t.nanosec), (1_765_000_000, 250_000_000));
}
