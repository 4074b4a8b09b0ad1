//! The robot's published facts, declared once: the navigator's default parameters and the
//! plant model both read them from here. SI units, REP 103 frames.
//!
//! Sources: the Kobuki's user guide and protocol specification (geometry, the built-in
//! speed and acceleration limiter, 2578.33 encoder ticks per wheel turn, feedback every
//! 20 ms) and the RPLidar A2 datasheet (0.15–12 m, 10 Hz scans).

/// The Kobuki base.
pub mod base {
    use std::f64::consts::PI;

    /// Wheel radius (m).
    pub const WHEEL_RADIUS_M: f64 = 0.035;
    /// Distance between the wheels (m).
    pub const WHEEL_SEPARATION_M: f64 = 0.230;
    /// Body radius (m).
    pub const BODY_RADIUS_M: f64 = 0.178;
    /// Largest linear speed (m/s).
    pub const V_MAX_M_S: f64 = 0.7;
    /// Largest angular speed, 180 °/s (rad/s).
    pub const OMEGA_MAX_RAD_S: f64 = PI;
    /// Largest wheel speed (rad/s).
    pub const WHEEL_MAX_RAD_S: f64 = 20.0;
    /// The built-in limiter's largest |dv/dt| (m/s²).
    pub const ACCEL_M_S2: f64 = 0.5;
    /// The built-in limiter's largest |dω/dt| (rad/s²).
    pub const ALPHA_RAD_S2: f64 = 3.5;
    /// Encoder ticks per wheel turn.
    pub const TICKS_PER_TURN: f64 = 2578.33;
    /// Time between two feedback messages (odometry) (s).
    pub const FEEDBACK_PERIOD_S: f64 = 0.02;
}

/// The RPLidar A2.
pub mod lidar {
    /// Closer hits are no return (m).
    pub const RANGE_MIN_M: f64 = 0.15;
    /// Farther hits are no return (m).
    pub const RANGE_MAX_M: f64 = 12.0;
    /// Time between two scans, 10 Hz (s).
    pub const SCAN_PERIOD_S: f64 = 0.1;
}
