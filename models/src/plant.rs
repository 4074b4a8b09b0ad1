//! The Kobuki base: wheel dynamics, exact arc motion, and wheel-encoder odometry.
//!
//! Per plant sub-step of length dt:
//! 1. the commanded wheel speeds are saturated at `wheel_max`;
//! 2. each wheel follows its command through a first-order motor lag with time constant τ,
//!    ω ← ω_cmd + (ω − ω_cmd)·e^(−dt/τ);
//! 3. the base's built-in acceleration limiter bounds the change of (v, ω) to a·dt, α·dt;
//! 4. the wheel speeds are saturated again;
//! 5. the base moves along the exact arc of those constant wheel speeds.
//!
//! Odometry is computed as the real robot does: encoder ticks (2578.33 per wheel turn,
//! optionally quantised) read every 20 ms, each wheel's travel optionally scaled by a
//! seeded slip factor, integrated as an arc. Optionally (the realistic profile) the
//! travelled distance carries a per-run scale error and the heading comes from the gyro:
//! the true turn plus a per-run bias. Ground truth and odometry are kept apart.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use kobuki::base;

use crate::DiffDrive;

/// Plant settings; every field carries its unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KobukiParams {
    /// Wheel radius (m).
    pub wheel_radius_m: f64,
    /// Wheel separation (m).
    pub wheel_separation_m: f64,
    /// Body radius, for collisions (m).
    pub radius_m: f64,
    /// Motor lag time constant τ (s); 0 means none.
    pub motor_time_constant_s: f64,
    /// Wheel speed saturation (rad/s).
    pub wheel_max_rad_s: f64,
    /// Built-in limiter, |dv/dt| (m/s²).
    pub accel_m_s2: f64,
    /// Built-in limiter, |dω/dt| (rad/s²).
    pub alpha_rad_s2: f64,
    /// Encoder ticks per wheel turn.
    pub ticks_per_turn: f64,
    /// When true, odometry sees whole ticks only.
    pub quantize_encoders: bool,
    /// Odometry update period (s).
    pub feedback_period_s: f64,
    /// Standard deviation of each wheel's relative slip, drawn per feedback period (1).
    pub slip_std: f64,
    /// Per-run error of the odometry's distance scale, 1σ (1): the run draws a factor
    /// 1 + N(0, σ).
    pub odom_scale_std: f64,
    /// When true, odometry takes its heading from the gyro (the true turn plus a bias),
    /// not from the encoders.
    pub gyro_heading: bool,
    /// Per-run gyro bias, 1σ (rad/s): the run draws one bias from N(0, σ).
    pub gyro_bias_std_rad_s: f64,
    /// Seed of the slip noise and the per-run draws.
    pub seed: u64,
    /// Largest plant integration step (s).
    pub substep_s: f64,
}

impl Default for KobukiParams {
    fn default() -> Self {
        Self {
            wheel_radius_m: base::WHEEL_RADIUS_M,
            wheel_separation_m: base::WHEEL_SEPARATION_M,
            radius_m: base::BODY_RADIUS_M,
            motor_time_constant_s: 0.03,
            wheel_max_rad_s: base::WHEEL_MAX_RAD_S,
            accel_m_s2: base::ACCEL_M_S2,
            alpha_rad_s2: base::ALPHA_RAD_S2,
            ticks_per_turn: base::TICKS_PER_TURN,
            quantize_encoders: true,
            feedback_period_s: base::FEEDBACK_PERIOD_S,
            slip_std: 0.0,
            odom_scale_std: 0.0,
            gyro_heading: false,
            gyro_bias_std_rad_s: 0.0,
            seed: 0,
            substep_s: 0.005,
        }
    }
}

/// The simulated Kobuki.
#[derive(Clone, Debug)]
pub struct Kobuki {
    /// Settings.
    pub params: KobukiParams,
    /// True pose.
    pub pose: DiffDrive,
    /// Odometry pose, updated every feedback period.
    pub odom: DiffDrive,
    /// Actual wheel speeds (left, right) (rad/s).
    pub wheel_rad_s: [f64; 2],
    /// Encoder wheel angles since start (left, right) (rad), slip included.
    encoder_rad: [f64; 2],
    /// Encoder angles at the last odometry update (rad).
    last_read_rad: [f64; 2],
    /// Time since start (s).
    pub time_s: f64,
    next_feedback_s: f64,
    /// True body rotation since start, as a gyro integrates it (rad).
    turned_rad: f64,
    /// `turned_rad` at the last odometry update (rad).
    last_turned_rad: f64,
    /// This run's odometry distance scale (1).
    pub odom_scale: f64,
    /// This run's gyro bias (rad/s).
    pub gyro_bias_rad_s: f64,
    rng: ChaCha8Rng,
}

impl Kobuki {
    /// A robot at `start` (x, y (m), θ (rad)).
    pub fn new(params: KobukiParams, start: (f64, f64, f64)) -> Self {
        let pose = DiffDrive::new(start.0, start.1, start.2);
        let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
        // The per-run draws come first, and only when asked for, so that a run without
        // them draws the same slip sequence as a plant that has no per-run draws.
        let mut draw = |std: f64| {
            if std > 0.0 {
                std * Normal::new(0.0, 1.0).expect("unit normal").sample(&mut rng)
            } else {
                0.0
            }
        };
        let odom_scale = 1.0 + draw(params.odom_scale_std);
        let gyro_bias_rad_s = draw(params.gyro_bias_std_rad_s);
        Self {
            params,
            pose,
            odom: pose,
            wheel_rad_s: [0.0; 2],
            encoder_rad: [0.0; 2],
            last_read_rad: [0.0; 2],
            time_s: 0.0,
            next_feedback_s: params.feedback_period_s,
            turned_rad: 0.0,
            last_turned_rad: 0.0,
            odom_scale,
            gyro_bias_rad_s,
            rng,
        }
    }

    /// The dynamic state as numbers (for FMU state serialisation); see [`Kobuki::load`].
    pub fn save(&self) -> Vec<f64> {
        let pos = self.rng.get_word_pos();
        vec![
            self.pose.x,
            self.pose.y,
            self.pose.theta,
            self.odom.x,
            self.odom.y,
            self.odom.theta,
            self.wheel_rad_s[0],
            self.wheel_rad_s[1],
            self.encoder_rad[0],
            self.encoder_rad[1],
            self.last_read_rad[0],
            self.last_read_rad[1],
            self.time_s,
            self.next_feedback_s,
            f64::from_bits(pos as u64),
            f64::from_bits((pos >> 64) as u64),
            self.turned_rad,
            self.last_turned_rad,
            self.odom_scale,
            self.gyro_bias_rad_s,
        ]
    }

    /// Restores [`Kobuki::save`]; false when `v` has the wrong length.
    pub fn load(&mut self, v: &[f64]) -> bool {
        if v.len() != 20 {
            return false;
        }
        self.pose = DiffDrive::new(v[0], v[1], v[2]);
        self.odom = DiffDrive::new(v[3], v[4], v[5]);
        self.wheel_rad_s = [v[6], v[7]];
        self.encoder_rad = [v[8], v[9]];
        self.last_read_rad = [v[10], v[11]];
        self.time_s = v[12];
        self.next_feedback_s = v[13];
        self.rng
            .set_word_pos(u128::from(v[14].to_bits()) | (u128::from(v[15].to_bits()) << 64));
        self.turned_rad = v[16];
        self.last_turned_rad = v[17];
        self.odom_scale = v[18];
        self.gyro_bias_rad_s = v[19];
        true
    }

    /// Body twist (v (m/s), ω (rad/s)) of wheel speeds.
    fn twist(&self, w: [f64; 2]) -> (f64, f64) {
        let p = &self.params;
        kobuki::drive::twist(p.wheel_radius_m, p.wheel_separation_m, w[0], w[1])
    }

    /// Advances by `dt_s` (s) with commanded wheel speeds (left, right) (rad/s).
    pub fn advance(&mut self, cmd_rad_s: [f64; 2], dt_s: f64) {
        let n = (dt_s / self.params.substep_s).ceil().max(1.0) as usize;
        let h = dt_s / n as f64;
        // The motor lag's decay over one substep, the same for every substep.
        let tau_s = self.params.motor_time_constant_s;
        let decay = if tau_s > 0.0 { (-h / tau_s).exp() } else { 0.0 };
        for _ in 0..n {
            self.substep(cmd_rad_s, h, decay);
        }
    }

    /// One substep of `h` (s); `decay` is the motor lag's exp(−h/τ) (1).
    fn substep(&mut self, cmd: [f64; 2], h: f64, decay: f64) {
        let p = self.params;
        let sat = |w: f64| {
            if w.is_finite() {
                w.clamp(-p.wheel_max_rad_s, p.wheel_max_rad_s)
            } else {
                0.0
            }
        };
        let cmd = [sat(cmd[0]), sat(cmd[1])];
        let lagged = [0, 1].map(|i| cmd[i] + (self.wheel_rad_s[i] - cmd[i]) * decay);
        let (v0, w0) = self.twist(self.wheel_rad_s);
        let (v1, w1) = self.twist(lagged);
        let v = v0 + (v1 - v0).clamp(-p.accel_m_s2 * h, p.accel_m_s2 * h);
        let w = w0 + (w1 - w0).clamp(-p.alpha_rad_s2 * h, p.alpha_rad_s2 * h);
        let (left, right) =
            kobuki::drive::wheel_speeds(p.wheel_radius_m, p.wheel_separation_m, v, w);
        let wheels = [sat(left), sat(right)];
        self.wheel_rad_s = wheels;
        let (v, w) = self.twist(wheels);
        self.pose.advance_twist(v, w, h);
        self.turned_rad += w * h;
        for (e, wi) in self.encoder_rad.iter_mut().zip(wheels) {
            *e += wi * h;
        }
        self.time_s += h;
        if self.time_s + 1e-12 >= self.next_feedback_s {
            self.next_feedback_s += p.feedback_period_s;
            self.read_encoders();
        }
    }

    /// One odometry update from the encoders.
    fn read_encoders(&mut self) {
        let p = self.params;
        let per_tick = 2.0 * std::f64::consts::PI / p.ticks_per_turn;
        let read = |a: f64| {
            if p.quantize_encoders {
                (a / per_tick).floor() * per_tick
            } else {
                a
            }
        };
        let now = [read(self.encoder_rad[0]), read(self.encoder_rad[1])];
        let mut d = [
            now[0] - self.last_read_rad[0],
            now[1] - self.last_read_rad[1],
        ];
        self.last_read_rad = now;
        if p.slip_std > 0.0 {
            let n = Normal::new(0.0, p.slip_std).expect("slip_std is finite and > 0");
            for di in &mut d {
                *di *= 1.0 + n.sample(&mut self.rng);
            }
        }
        let (mut ds, mut dth) =
            kobuki::drive::twist(p.wheel_radius_m, p.wheel_separation_m, d[0], d[1]);
        if p.odom_scale_std > 0.0 {
            ds *= self.odom_scale;
        }
        if p.gyro_heading {
            dth =
                self.turned_rad - self.last_turned_rad + self.gyro_bias_rad_s * p.feedback_period_s;
        }
        self.last_turned_rad = self.turned_rad;
        // The travel over the period as an arc: v = ds/T, ω = dθ/T over T = 1.
        self.odom.advance_twist(ds, dth, 1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wheel_lag_and_limits_shape_the_response() {
        let mut k = Kobuki::new(KobukiParams::default(), (0.0, 0.0, 0.0));
        k.advance([100.0, 100.0], 0.1); // saturated at 20 rad/s, accel-limited
        let (v, _) = kobuki::drive::twist(
            base::WHEEL_RADIUS_M,
            base::WHEEL_SEPARATION_M,
            k.wheel_rad_s[0],
            k.wheel_rad_s[1],
        );
        assert!(v <= 0.5 * 0.1 + 1e-12, "accel limit: v = {v}");
        k.advance([100.0, 100.0], 5.0);
        assert!((k.wheel_rad_s[0] - 20.0).abs() < 1e-9, "wheel saturation");
    }

    #[test]
    fn odometry_tracks_truth_without_slip_and_drifts_with_it() {
        let mut k = Kobuki::new(KobukiParams::default(), (1.0, 2.0, 0.5));
        for _ in 0..200 {
            k.advance([8.0, 10.0], 0.05);
        }
        let e = (k.pose.x - k.odom.x).hypot(k.pose.y - k.odom.y);
        assert!(e < 0.01, "quantisation error only: {e}");
        let p = KobukiParams {
            slip_std: 0.05,
            seed: 9,
            ..KobukiParams::default()
        };
        let mut s = Kobuki::new(p, (1.0, 2.0, 0.5));
        for _ in 0..200 {
            s.advance([8.0, 10.0], 0.05);
        }
        assert_eq!(
            (s.pose.x, s.pose.y),
            (k.pose.x, k.pose.y),
            "slip changes odometry, not truth"
        );
        assert!((s.odom.x - k.odom.x).hypot(s.odom.y - k.odom.y) > 1e-3);
    }
}

#[cfg(test)]
mod profile_tests {
    use super::*;
    use crate::lidar::LidarSpec;
    use crate::profile::Profile;

    fn drive(p: KobukiParams, cmd: [f64; 2], seconds: f64) -> Kobuki {
        let mut k = Kobuki::new(p, (0.0, 0.0, 0.0));
        for _ in 0..(seconds / 0.05).round() as usize {
            k.advance(cmd, 0.05);
        }
        k
    }

    #[test]
    fn the_realistic_odometry_scales_distance_and_drifts_in_heading_per_run() {
        let mut seen_scale = Vec::new();
        for seed in 1..=20 {
            let (mut p, mut l) = (KobukiParams::default(), LidarSpec::rplidar_a2(360));
            Profile::Realistic.apply(seed, &mut p, &mut l);
            // Straight at 0.35 m/s for 10 s: the odometry's distance is off by its scale.
            let k = drive(p, [10.0, 10.0], 10.0);
            let truth = k.pose.x.hypot(k.pose.y);
            let odom = k.odom.x.hypot(k.odom.y);
            assert!((odom / truth - k.odom_scale).abs() < 2e-3, "seed {seed}");
            seen_scale.push(k.odom_scale);
            // Standing still, the gyro heading drifts at the bias; the truth does not move.
            let still = drive(p, [0.0, 0.0], 20.0);
            assert_eq!(still.pose.theta, 0.0);
            let drift = still.odom.theta / 20.0;
            assert!((drift - still.gyro_bias_rad_s).abs() < 1e-9, "seed {seed}");
            assert!(still.gyro_bias_rad_s.abs() < 5.0 * 0.0005);
        }
        let mean = seen_scale.iter().sum::<f64>() / 20.0;
        let spread = seen_scale.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / 19.0;
        assert!((mean - 1.0).abs() < 0.01 && spread.sqrt() > 0.003 && spread.sqrt() < 0.02);
        // The same seed draws the same run.
        let (mut a, mut l) = (KobukiParams::default(), LidarSpec::rplidar_a2(360));
        Profile::Realistic.apply(3, &mut a, &mut l);
        let (x, y) = (drive(a, [8.0, 9.0], 3.0), drive(a, [8.0, 9.0], 3.0));
        assert_eq!(x.odom, y.odom);
    }

    #[test]
    fn the_ideal_profile_draws_nothing_new() {
        let p = KobukiParams {
            slip_std: 0.05,
            seed: 9,
            ..KobukiParams::default()
        };
        let k = Kobuki::new(p, (0.0, 0.0, 0.0));
        assert_eq!((k.odom_scale, k.gyro_bias_rad_s), (1.0, 0.0));
    }
}
