//! The robot's published facts, declared once: the navigator's default parameters and the
//! plant model both read them from here. SI units, REP 103 frames. Beside them, the laws
//! that every part shares: the angle wrap ([`angle`]) and the differential drive's
//! kinematics ([`drive`]).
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

/// Angles in the plane (rad), counter-clockwise positive (REP 103).
pub mod angle {
    use std::f64::consts::{PI, TAU};

    /// `a` (rad) wrapped into (−π, π]. An angle already there comes back unchanged, bit for
    /// bit; others are moved by whole turns.
    #[inline]
    pub fn wrap(a: f64) -> f64 {
        if a > -PI && a <= PI {
            return a;
        }
        let w = a.rem_euclid(TAU); // [0, 2π)
        if w > PI { w - TAU } else { w }
    }

    /// `a` (rad) wrapped into [0, 2π): a direction as a fraction of a turn.
    #[inline]
    pub fn wrap_positive(a: f64) -> f64 {
        let w = a.rem_euclid(TAU);
        // rem_euclid rounds a tiny negative angle up to 2π itself.
        if w >= TAU { 0.0 } else { w }
    }
}

/// The differential drive's kinematics: the body twist of two wheel speeds and back, for a
/// base of wheel radius r (m) and wheel separation L (m): v = r(ω_l + ω_r)/2,
/// ω = r(ω_r − ω_l)/L, and ω_l,r = (v ∓ ωL/2)/r.
pub mod drive {
    /// The wheel speeds (left, right) (rad/s) that drive the twist `v_m_s` (m/s),
    /// `omega_rad_s` (rad/s).
    #[inline]
    pub fn wheel_speeds(
        radius_m: f64,
        separation_m: f64,
        v_m_s: f64,
        omega_rad_s: f64,
    ) -> (f64, f64) {
        let half = 0.5 * separation_m * omega_rad_s;
        ((v_m_s - half) / radius_m, (v_m_s + half) / radius_m)
    }

    /// The body twist (v (m/s), ω (rad/s)) of the wheel speeds `left`, `right` (rad/s); of
    /// wheel turns (rad), the same law gives the distance (m) and the turn (rad).
    #[inline]
    pub fn twist(radius_m: f64, separation_m: f64, left: f64, right: f64) -> (f64, f64) {
        (
            0.5 * radius_m * (left + right),
            radius_m * (right - left) / separation_m,
        )
    }
}
