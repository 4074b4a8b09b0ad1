//! How far the simulated robot is from perfect: the ideal profile (exact ranges, odometry
//! whose only error is encoder quantisation), or a realistic Kobuki with an RPLidar A2.
//!
//! | Quantity | Ideal | Realistic | Source |
//! |---|---|---|---|
//! | lidar range noise, 1σ | 0 | 1 % of the range + 3 mm | A2 datasheet: resolution below 1 % of the range; the 3 mm are our assumption |
//! | beams that return nothing | 0 | 3 %, drawn per beam and scan | our assumption (dark, glossy or grazing surfaces) |
//! | odometry distance scale error, 1σ per run | 0 | 1 % | our assumption (wheel wear, tyre pressure, load) |
//! | odometry heading | encoders | the gyro: the true turn plus a per-run bias | the Kobuki fuses its factory-calibrated gyro for heading |
//! | gyro bias, 1σ per run | — | 0.0005 rad/s | our assumption |
//! | latency, command to wheels | 0 | one control period | our assumption (driver and serial link) |
//!
//! Motor lag, the base's acceleration limiter, quantised encoders and the 10 Hz held scan
//! are part of both profiles. Every draw comes from the run's seed. Not modelled: the
//! sweep's own motion distortion (each scan is cast from one pose).

use crate::lidar::LidarSpec;
use crate::plant::KobukiParams;

/// The robot's profile.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Profile {
    /// Exact ranges; odometry with encoder quantisation only; no latency.
    #[default]
    Ideal,
    /// The realistic Kobuki and RPLidar A2 of the module table.
    Realistic,
}

/// Relative lidar range noise of the realistic profile, 1σ (1).
pub const LIDAR_NOISE_REL: f64 = 0.01;
/// Absolute lidar range noise of the realistic profile, 1σ (m).
pub const LIDAR_NOISE_ABS_M: f64 = 0.003;
/// Share of beams without a return in the realistic profile (1).
pub const LIDAR_DROPOUT: f64 = 0.03;
/// Per-run odometry distance scale error of the realistic profile, 1σ (1).
pub const ODOM_SCALE_STD: f64 = 0.01;
/// Per-run gyro bias of the realistic profile, 1σ (rad/s).
pub const GYRO_BIAS_STD_RAD_S: f64 = 0.0005;
/// Control periods between a command and the wheels in the realistic profile.
pub const LATENCY_PERIODS: usize = 1;

impl Profile {
    /// The profile by name: `ideal` or `realistic`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "ideal" => Some(Self::Ideal),
            "realistic" => Some(Self::Realistic),
            _ => None,
        }
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ideal => "ideal",
            Self::Realistic => "realistic",
        }
    }

    /// Sets the plant's and the lidar's errors and seeds for one run with `seed`. The
    /// ideal profile leaves the settings as they are, seeds included.
    pub fn apply(self, seed: u64, plant: &mut KobukiParams, lidar: &mut LidarSpec) {
        if self == Self::Ideal {
            return;
        }
        plant.odom_scale_std = ODOM_SCALE_STD;
        plant.gyro_heading = true;
        plant.gyro_bias_std_rad_s = GYRO_BIAS_STD_RAD_S;
        plant.seed = mix(seed, 1);
        lidar.noise_std_m = LIDAR_NOISE_ABS_M;
        lidar.noise_rel = LIDAR_NOISE_REL;
        lidar.dropout = LIDAR_DROPOUT;
        lidar.seed = mix(seed, 2);
    }

    /// Control periods between a command and the wheels.
    pub fn latency_periods(self) -> usize {
        match self {
            Self::Ideal => 0,
            Self::Realistic => LATENCY_PERIODS,
        }
    }
}

/// The wheel commands on their way to the wheels: each reaches them a fixed number of
/// control periods after it was sent, and the wheels get zero before the first one arrives.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CommandDelay {
    in_flight: std::collections::VecDeque<[f64; 2]>,
}

impl CommandDelay {
    /// A delay of `periods` control periods, with zeros in flight.
    pub fn new(periods: usize) -> Self {
        Self {
            in_flight: std::iter::repeat_n([0.0; 2], periods).collect(),
        }
    }

    /// The delay in control periods.
    pub fn periods(&self) -> usize {
        self.in_flight.len()
    }

    /// Sends `command` (left, right (rad/s)); returns the one that reaches the wheels now.
    pub fn pass(&mut self, command: [f64; 2]) -> [f64; 2] {
        self.in_flight.push_back(command);
        self.in_flight.pop_front().expect("the command just sent")
    }

    /// The commands in flight, oldest first, as numbers (for FMU state serialisation).
    pub fn save(&self) -> Vec<f64> {
        self.in_flight.iter().flatten().copied().collect()
    }

    /// Restores [`CommandDelay::save`]; false when `v` has an odd length.
    pub fn load(&mut self, v: &[f64]) -> bool {
        if !v.len().is_multiple_of(2) {
            return false;
        }
        self.in_flight = v.chunks_exact(2).map(|w| [w[0], w[1]]).collect();
        true
    }
}

/// Independent seeds for the parts of one run (SplitMix64 of the run seed and the part).
pub fn mix(seed: u64, part: u64) -> u64 {
    let mut z = seed
        .wrapping_add(part.wrapping_mul(0x9e37_79b9_7f4a_7c15))
        .wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_read_back_and_the_ideal_profile_changes_nothing() {
        for p in [Profile::Ideal, Profile::Realistic] {
            assert_eq!(Profile::from_name(p.name()), Some(p));
        }
        assert_eq!(Profile::from_name("perfect"), None);
        let (mut k, mut l) = (KobukiParams::default(), LidarSpec::rplidar_a2(360));
        Profile::Ideal.apply(7, &mut k, &mut l);
        assert_eq!(
            (k, l),
            (KobukiParams::default(), LidarSpec::rplidar_a2(360))
        );
        Profile::Realistic.apply(7, &mut k, &mut l);
        assert_ne!(k.seed, l.seed);
        let (mut k2, mut l2) = (KobukiParams::default(), LidarSpec::rplidar_a2(360));
        Profile::Realistic.apply(8, &mut k2, &mut l2);
        assert_ne!(k.seed, k2.seed, "another run, other draws");
    }
}
