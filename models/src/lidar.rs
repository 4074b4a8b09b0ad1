//! The RPLidar A2: N beams over 360°, 0.15–12 m, inf for no return, seeded range noise
//! (absolute plus relative to the range) and dropped beams, a mount pose, and scans at
//! 10 Hz held between scans.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::raycast::RayCaster;

/// The sensor's layout and behaviour; every field carries its unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LidarSpec {
    /// Number of beams.
    pub beams: usize,
    /// Angle of beam 1 in the lidar frame (rad).
    pub angle_min_rad: f64,
    /// Angle between beams (rad).
    pub angle_increment_rad: f64,
    /// Shortest range (m); closer hits read inf.
    pub range_min_m: f64,
    /// Longest range (m); farther hits read inf.
    pub range_max_m: f64,
    /// Standard deviation of the range noise, absolute part (m).
    pub noise_std_m: f64,
    /// Standard deviation of the range noise, part relative to the range (1): a return at
    /// d m has σ = `noise_std_m` + `noise_rel`·d.
    pub noise_rel: f64,
    /// Probability that a beam with a return reads none (1).
    pub dropout: f64,
    /// Lidar frame in the base frame: x, y (m), yaw (rad).
    pub mount: (f64, f64, f64),
    /// Time between scans (s) (RPLidar A2: 10 Hz).
    pub scan_period_s: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl LidarSpec {
    /// The RPLidar A2 with `beams` beams from −π.
    pub fn rplidar_a2(beams: usize) -> Self {
        Self {
            beams,
            angle_min_rad: -std::f64::consts::PI,
            angle_increment_rad: 2.0 * std::f64::consts::PI / beams as f64,
            range_min_m: kobuki::lidar::RANGE_MIN_M,
            range_max_m: kobuki::lidar::RANGE_MAX_M,
            noise_std_m: 0.0,
            noise_rel: 0.0,
            dropout: 0.0,
            mount: (0.0, 0.0, 0.0),
            scan_period_s: kobuki::lidar::SCAN_PERIOD_S,
            seed: 0,
        }
    }
}

/// A lidar with its held scan.
#[derive(Clone, Debug)]
pub struct Lidar {
    /// Settings.
    pub spec: LidarSpec,
    beams: Beams,
    ranges: Vec<f64>,
    next_scan_s: f64,
    rng: ChaCha8Rng,
}

impl Lidar {
    /// A lidar that scans at its first [`Lidar::update`].
    pub fn new(spec: LidarSpec) -> Self {
        Self {
            beams: Beams::new(&spec),
            spec,
            ranges: vec![f64::INFINITY; spec.beams],
            next_scan_s: f64::NEG_INFINITY,
            rng: ChaCha8Rng::seed_from_u64(spec.seed),
        }
    }

    /// The dynamic state as numbers (held scan, next scan time, noise position).
    pub fn save(&self) -> Vec<f64> {
        let pos = self.rng.get_word_pos();
        let mut v = self.ranges.clone();
        v.extend([
            self.next_scan_s,
            f64::from_bits(pos as u64),
            f64::from_bits((pos >> 64) as u64),
        ]);
        v
    }

    /// Restores [`Lidar::save`]; false when `v` has the wrong length.
    pub fn load(&mut self, v: &[f64]) -> bool {
        let n = self.spec.beams;
        if v.len() != n + 3 {
            return false;
        }
        self.ranges.copy_from_slice(&v[..n]);
        self.next_scan_s = v[n];
        self.rng
            .set_word_pos(u128::from(v[n + 1].to_bits()) | (u128::from(v[n + 2].to_bits()) << 64));
        true
    }

    /// The held scan (m).
    pub fn ranges(&self) -> &[f64] {
        &self.ranges
    }

    /// Scans when a scan is due at time `t_s` (s) from the robot pose (x, y (m), θ (rad)).
    /// Returns true when a new scan was taken.
    pub fn update(&mut self, caster: &RayCaster, pose: (f64, f64, f64), t_s: f64) -> bool {
        if t_s + 1e-9 < self.next_scan_s {
            return false;
        }
        self.next_scan_s = if self.next_scan_s.is_finite() {
            self.next_scan_s + self.spec.scan_period_s
        } else {
            t_s + self.spec.scan_period_s
        };
        scan_into(
            &self.spec,
            &mut self.beams,
            caster,
            pose,
            &mut self.ranges,
            &mut self.rng,
        );
        true
    }
}

/// The beam directions of a layout: (cos, sin) in the lidar frame, mount yaw included,
/// computed once; and a buffer for their world-frame turn, reused by every scan.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Beams {
    lidar_frame: Vec<(f64, f64)>,
    world_frame: Vec<(f64, f64)>,
}

impl Beams {
    /// The directions of `spec`'s beams.
    pub fn new(spec: &LidarSpec) -> Self {
        let lidar_frame: Vec<(f64, f64)> = (0..spec.beams)
            .map(|i| {
                let (s, c) =
                    (spec.mount.2 + spec.angle_min_rad + i as f64 * spec.angle_increment_rad)
                        .sin_cos();
                (c, s)
            })
            .collect();
        Self {
            world_frame: lidar_frame.clone(),
            lidar_frame,
        }
    }
}

/// One scan from pose (x, y, θ) into `out` (`spec.beams` values), with `beams` made by
/// [`Beams::new`] for this `spec`.
pub fn scan_into(
    spec: &LidarSpec,
    beams: &mut Beams,
    caster: &RayCaster,
    pose: (f64, f64, f64),
    out: &mut [f64],
    rng: &mut ChaCha8Rng,
) {
    let (s, c) = pose.2.sin_cos();
    let (mx, my, myaw) = spec.mount;
    let ox = pose.0 + c * mx - s * my;
    let oy = pose.1 + s * mx + c * my;
    for (w, &(bc, bs)) in beams.world_frame.iter_mut().zip(&beams.lidar_frame) {
        *w = (c * bc - s * bs, s * bc + c * bs);
    }
    caster.scan(
        (ox, oy),
        pose.2 + myaw + spec.angle_min_rad,
        spec.angle_increment_rad,
        &beams.world_frame,
        spec.range_max_m,
        out,
    );
    let noisy = spec.noise_std_m > 0.0 || spec.noise_rel > 0.0;
    let unit = Normal::new(0.0, 1.0).expect("unit normal");
    for r in out.iter_mut() {
        let mut d = *r;
        if noisy && d.is_finite() {
            d += (spec.noise_std_m + spec.noise_rel * d) * unit.sample(rng);
        }
        if spec.dropout > 0.0 && d.is_finite() && rng.r#gen::<f64>() < spec.dropout {
            d = f64::INFINITY;
        }
        *r = if d.is_finite() && d >= spec.range_min_m && d <= spec.range_max_m {
            d
        } else {
            f64::INFINITY
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::World;

    #[test]
    fn scans_are_held_between_periods_and_follow_the_mount() {
        let w = World::of_circles("w", &[(2.0, 0.0, 0.5)]);
        let rc = RayCaster::new(&w);
        let mut spec = LidarSpec::rplidar_a2(360);
        spec.mount = (0.5, 0.0, 0.0);
        let mut l = Lidar::new(spec);
        assert!(l.update(&rc, (0.0, 0.0, 0.0), 0.0));
        assert!(
            (l.ranges()[180] - 1.0).abs() < 1e-12,
            "beam 181 looks forward, from the mount"
        );
        assert!(l.ranges()[0].is_infinite());
        assert!(!l.update(&rc, (0.5, 0.0, 0.0), 0.05), "held until 0.1 s");
        assert!(l.update(&rc, (0.5, 0.0, 0.0), 0.1));
        assert!((l.ranges()[180] - 0.5).abs() < 1e-12);
        assert!(l.update(&rc, (0.9, 0.0, 0.0), 0.2));
        assert!(
            l.ranges()[180].is_infinite(),
            "0.1 m is below range_min: no return"
        );
    }
}

#[cfg(test)]
mod profile_tests {
    use super::*;
    use crate::plant::KobukiParams;
    use crate::profile::Profile;
    use crate::world::{Shape, World};

    #[test]
    fn the_realistic_lidar_is_noisy_in_proportion_and_drops_beams() {
        // Inside a circle of radius 5 m: every beam returns at exactly 5 m.
        let w = World {
            name: "ring".into(),
            shapes: (0..720)
                .map(|i| {
                    let a = i as f64 * std::f64::consts::TAU / 720.0;
                    Shape::Circle {
                        x: 5.2 * a.cos(),
                        y: 5.2 * a.sin(),
                        r: 0.2,
                    }
                })
                .collect(),
        };
        let rc = RayCaster::new(&w);
        let mut ideal = Lidar::new(LidarSpec::rplidar_a2(360));
        ideal.update(&rc, (0.0, 0.0, 0.0), 0.0);
        let (mut k, mut spec) = (KobukiParams::default(), LidarSpec::rplidar_a2(360));
        Profile::Realistic.apply(5, &mut k, &mut spec);
        let mut l = Lidar::new(spec);
        let (mut dropped, mut err2, mut n) = (0, 0.0, 0);
        for scan in 0..50 {
            l.update(&rc, (0.0, 0.0, 0.0), scan as f64 * 0.1);
            for (r, exact) in l.ranges().iter().zip(ideal.ranges()) {
                assert!(exact.is_finite());
                if r.is_infinite() {
                    dropped += 1;
                } else {
                    err2 += (r - exact).powi(2);
                    n += 1;
                }
            }
        }
        let share = dropped as f64 / (50.0 * 360.0);
        assert!((share - 0.03).abs() < 0.006, "dropped {share}");
        // σ = 3 mm + 1 % of about 5 m, so about 5.3 cm.
        let sigma = (err2 / n as f64).sqrt();
        assert!((sigma - 0.053).abs() < 0.006, "σ = {sigma}");
        let again = {
            let mut m = Lidar::new(spec);
            m.update(&rc, (0.0, 0.0, 0.0), 0.0);
            m.ranges().to_vec()
        };
        let mut first = Lidar::new(spec);
        first.update(&rc, (0.0, 0.0, 0.0), 0.0);
        assert_eq!(first.ranges(), &again[..], "seeded");
    }
}
