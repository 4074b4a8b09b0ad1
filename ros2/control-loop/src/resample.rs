//! From a `LaserScan` of any geometry onto the FMU's beams, by angle.
//!
//! The FMU's beam j (0-based) points at `fmu.angle_min + j·fmu.angle_increment` in the lidar
//! frame; its bin is the half-open sector of one increment centred there. Every beam of the
//! scan falls into the bin nearest its angle (angles wrap at 2π), and a bin takes the nearest
//! return among its beams: nearer is the safe choice when a finer scan has two beams in one
//! bin. A bin that no beam falls into, because the scan is coarser than the FMU, takes the
//! scan beam nearest in angle when that beam lies within one scan increment of the bin's
//! centre; otherwise (outside the scan's field of view) it has no return.
//!
//! A range is no return when it is not finite or lies outside the scan's own
//! [range_min, range_max]. A bin without a return gets `f64::INFINITY`, which the FMU reads as
//! no return.

use std::f64::consts::TAU;

use ros2_msgs::msgs::LaserScan;

pub use navigator_interface::stepper::Beams;

/// Why a scan cannot be used. Each names the field, its value and what is valid.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ScanError {
    /// No ranges at all.
    #[error("LaserScan.ranges is empty: a scan needs at least one beam")]
    Empty,
    /// A geometry field that is not finite, or an increment of zero.
    #[error("LaserScan.{field} = {value} is invalid: valid is a finite number{extra}")]
    Field {
        /// The field's name.
        field: &'static str,
        /// Its value.
        value: f32,
        /// What else it must satisfy.
        extra: &'static str,
    },
    /// `ranges` does not have the length `angle_min`, `angle_max` and `angle_increment` give.
    #[error(
        "LaserScan.ranges has {len} values, but angle_min {angle_min}, angle_max {angle_max} and \
         angle_increment {angle_increment} give {expected} beams (valid: {expected} ± 1)"
    )]
    Length {
        /// `ranges.len()`.
        len: usize,
        /// The count the geometry gives.
        expected: usize,
        /// The fields.
        angle_min: f32,
        /// …
        angle_max: f32,
        /// …
        angle_increment: f32,
    },
    /// The scan spans more than one turn.
    #[error("LaserScan spans {span_rad} rad over {len} beams: valid is at most one turn (2π)")]
    Span {
        /// |len · increment| (rad).
        span_rad: f64,
        /// `ranges.len()`.
        len: usize,
    },
    /// `intensities` is neither empty nor as long as `ranges`.
    #[error(
        "LaserScan.intensities has {intensities} values: valid is 0 or {ranges}, as many as ranges"
    )]
    Intensities {
        /// Its length.
        intensities: usize,
        /// `ranges.len()`.
        ranges: usize,
    },
}

/// A precomputed map from one scan geometry onto the FMU's beams. Build it once per
/// geometry ([`Resampler::fits`] tells whether a scan still has it).
#[derive(Clone, Debug)]
pub struct Resampler {
    key: (usize, u32, u32),
    /// For each scan beam, its FMU bin.
    bin_of: Vec<usize>,
    /// For each FMU bin that no scan beam falls into: the nearest scan beam, if within one
    /// scan increment.
    fill: Vec<(usize, usize)>,
    count: usize,
}

/// A scan beam outside the FMU's sector.
const NO_BIN: usize = usize::MAX;

use kobuki::angle::wrap_positive as wrap;

/// The unsigned angle between two directions (rad), in [0, π].
fn angle_between(a: f64, b: f64) -> f64 {
    let d = wrap(a - b);
    d.min(TAU - d)
}

/// Checks a scan's geometry and lengths.
pub fn check(scan: &LaserScan) -> Result<(), ScanError> {
    let n = scan.ranges.len();
    if n == 0 {
        return Err(ScanError::Empty);
    }
    for (field, value) in [
        ("angle_min", scan.angle_min),
        ("angle_max", scan.angle_max),
        ("range_min", scan.range_min),
        ("range_max", scan.range_max),
    ] {
        if !value.is_finite() {
            return Err(ScanError::Field {
                field,
                value,
                extra: "",
            });
        }
    }
    let inc = scan.angle_increment;
    if !inc.is_finite() || (inc == 0.0 && n > 1) {
        return Err(ScanError::Field {
            field: "angle_increment",
            value: inc,
            extra: ", not zero",
        });
    }
    if n > 1 {
        let expected_f = f64::from(scan.angle_max - scan.angle_min) / f64::from(inc) + 1.0;
        let expected = expected_f.round().max(0.0) as usize;
        if !(expected_f.is_finite() && (expected_f - n as f64).abs() <= 1.5) {
            return Err(ScanError::Length {
                len: n,
                expected,
                angle_min: scan.angle_min,
                angle_max: scan.angle_max,
                angle_increment: inc,
            });
        }
        let span = (n as f64 - 1.0) * f64::from(inc).abs();
        if span > TAU + f64::from(inc).abs() * 0.5 {
            return Err(ScanError::Span {
                span_rad: span,
                len: n,
            });
        }
    }
    if !scan.intensities.is_empty() && scan.intensities.len() != n {
        return Err(ScanError::Intensities {
            intensities: scan.intensities.len(),
            ranges: n,
        });
    }
    Ok(())
}

impl Resampler {
    /// The map for `scan`'s geometry onto `beams`. The scan must have passed [`check`].
    pub fn new(scan: &LaserScan, beams: Beams) -> Self {
        let n = scan.ranges.len();
        let (a0, inc) = (f64::from(scan.angle_min), f64::from(scan.angle_increment));
        let nb = beams.count;
        let binw = beams.angle_increment_rad;
        // Offset of an angle from the FMU's first beam, in bins, wrapped to [0, N·w).
        let bin_pos = |a: f64| wrap(a - beams.angle_min_rad) / binw;
        // The FMU's beams cover a full turn (the default), or a sector: a scan beam outside
        // the sector has no bin.
        let full_turn = (nb as f64 * binw - TAU).abs() < 1e-6;
        let bin_of: Vec<usize> = (0..n)
            .map(|k| {
                let b = bin_pos(a0 + k as f64 * inc).round() as usize;
                match (b < nb, full_turn) {
                    (true, _) => b,
                    (false, true) => b % nb,
                    (false, false) => NO_BIN,
                }
            })
            .collect();
        let mut hit = vec![false; nb];
        for &b in bin_of.iter().filter(|&&b| b != NO_BIN) {
            hit[b] = true;
        }
        let mut fill = Vec::new();
        if n > 1 {
            for (j, _) in hit.iter().enumerate().filter(|(_, h)| !**h) {
                let centre = beams.angle_min_rad + j as f64 * binw;
                // The nearest scan beam: its index from the wrapped offset to the first beam.
                let off = wrap((centre - a0) * inc.signum()) / inc.abs();
                // The two scan beams around the centre, and beam 0 for a centre just before
                // the first beam of a full turn.
                let nearest = [off.floor(), off.ceil(), 0.0]
                    .into_iter()
                    .filter(|&k| k < n as f64)
                    .map(|k| (k as usize, angle_between(a0 + k * inc, centre)))
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                if let Some((k, _)) = nearest.filter(|&(_, d)| d <= inc.abs()) {
                    fill.push((j, k));
                }
            }
        }
        Self {
            key: Self::key_of(scan),
            bin_of,
            fill,
            count: nb,
        }
    }

    fn key_of(scan: &LaserScan) -> (usize, u32, u32) {
        (
            scan.ranges.len(),
            scan.angle_min.to_bits(),
            scan.angle_increment.to_bits(),
        )
    }

    /// True when `scan` has the geometry this map was built for.
    pub fn fits(&self, scan: &LaserScan) -> bool {
        self.key == Self::key_of(scan)
    }

    /// Writes the FMU's ranges (m) for `scan` into `out` (length: the FMU's beam count).
    pub fn apply(&self, scan: &LaserScan, out: &mut [f64]) {
        debug_assert_eq!(out.len(), self.count);
        out.fill(f64::INFINITY);
        let valid = |r: f32| {
            (r.is_finite() && r >= scan.range_min && r <= scan.range_max).then_some(f64::from(r))
        };
        for (&b, &r) in self.bin_of.iter().zip(&scan.ranges) {
            if b == NO_BIN {
                continue;
            }
            if let Some(r) = valid(r).filter(|&r| r < out[b]) {
                out[b] = r;
            }
        }
        for &(j, k) in &self.fill {
            if let Some(r) = valid(scan.ranges[k]) {
                out[j] = r;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::PI;

    fn fmu360() -> Beams {
        Beams {
            count: 360,
            angle_min_rad: -std::f64::consts::PI,
            angle_increment_rad: TAU / 360.0,
        }
    }

    fn scan(n: usize, angle_min: f32, inc: f32, f: impl Fn(f64) -> f32) -> LaserScan {
        LaserScan {
            angle_min,
            angle_max: angle_min + inc * (n - 1) as f32,
            angle_increment: inc,
            range_min: 0.15,
            range_max: 12.0,
            ranges: (0..n)
                .map(|k| f(f64::from(angle_min) + k as f64 * f64::from(inc)))
                .collect(),
            ..LaserScan::default()
        }
    }

    /// The range of a wall 2 m ahead along x: 2/cos(a) within ±60°, else no return.
    fn wall(a: f64) -> f32 {
        let a = kobuki::angle::wrap(a);
        if a.abs() < 60f64.to_radians() {
            (2.0 / a.cos()) as f32
        } else {
            f32::INFINITY
        }
    }

    #[test]
    fn a_720_beam_scan_from_zero_lands_on_the_360_beam_fmu_by_angle() {
        // The RPLidar A2 driver's 720 beams, starting at 0 instead of −π.
        let s = scan(720, 0.0, PI / 360.0, wall);
        check(&s).unwrap();
        let r = Resampler::new(&s, fmu360());
        let mut out = vec![0.0; 360];
        r.apply(&s, &mut out);
        for (j, &got) in out.iter().enumerate() {
            let centre = -std::f64::consts::PI + j as f64 * TAU / 360.0;
            if centre.abs() < 59f64.to_radians() {
                // The nearer of the two beams in the bin: the one farther from ahead, at
                // most half a degree off the centre... both lie within ±0.5°.
                let expect = 2.0 / centre.cos();
                assert!(
                    (got - expect).abs() < 2.0 * (0.5f64.to_radians().tan()) * expect,
                    "beam {j} at {centre}: {got} vs {expect}"
                );
                assert!(got <= expect + 1e-6, "nearest of the bin's beams, beam {j}");
            } else if centre.abs() > 61f64.to_radians() {
                assert_eq!(got, f64::INFINITY, "beam {j} at {centre} rad");
            }
        }
        // Straight ahead (FMU beam 181, index 180): exactly the scan's beam 0 and the beam
        // at −0.5°, both 2 m and 2/cos(0.5°): the nearer.
        assert_eq!(out[180], 2.0);
    }

    #[test]
    fn a_clockwise_scan_and_a_coarse_scan_map_by_angle() {
        // Clockwise: angle_min π, increment −1°.
        let s = scan(360, PI, -(PI / 180.0), wall);
        check(&s).unwrap();
        let mut out = vec![0.0; 360];
        Resampler::new(&s, fmu360()).apply(&s, &mut out);
        assert!((out[180] - 2.0).abs() < 1e-6, "{}", out[180]);
        assert!((out[200] - 2.0 / 20f64.to_radians().cos()).abs() < 1e-4);
        // 180 beams of 2°: every other FMU bin is filled from the nearest beam.
        let s = scan(180, -PI, 2.0 * PI / 180.0, wall);
        let mut out = vec![0.0; 360];
        Resampler::new(&s, fmu360()).apply(&s, &mut out);
        assert!(out[170..190].iter().all(|r| r.is_finite()));
        assert!((out[181] - out[180]).abs() < 0.01 || (out[181] - out[182]).abs() < 0.01);
    }

    #[test]
    fn a_partial_field_of_view_leaves_the_rest_without_returns() {
        // ±45° at 0.5°.
        let s = scan(181, -PI / 4.0, PI / 360.0, |_| 3.0);
        let mut out = vec![0.0; 360];
        Resampler::new(&s, fmu360()).apply(&s, &mut out);
        for (j, &r) in out.iter().enumerate() {
            let deg = j as f64 - 180.0;
            if deg.abs() <= 45.0 {
                assert_eq!(r, 3.0, "beam {j}");
            } else if deg.abs() > 46.0 {
                assert_eq!(r, f64::INFINITY, "beam {j}");
            }
        }
    }

    #[test]
    fn no_returns_are_inf_nan_and_out_of_range_values() {
        let mut s = scan(360, -PI, PI / 180.0, |_| 1.0);
        s.ranges[180] = f32::INFINITY;
        s.ranges[181] = f32::NAN;
        s.ranges[182] = 0.1; // below range_min
        s.ranges[183] = 13.0; // above range_max
        s.ranges[184] = 0.0; // the SDK's invalid measurement
        let mut out = vec![0.0; 360];
        Resampler::new(&s, fmu360()).apply(&s, &mut out);
        assert!(
            out[180..185].iter().all(|r| *r == f64::INFINITY),
            "{:?}",
            &out[178..187]
        );
        assert_eq!(out[179], 1.0);
        assert_eq!(out[185], 1.0);
    }

    #[test]
    fn malformed_scans_are_rejected_with_the_field_and_the_value() {
        let good = scan(360, -PI, PI / 180.0, |_| 1.0);
        let mut s = good.clone();
        s.ranges.clear();
        assert_eq!(check(&s), Err(ScanError::Empty));
        let mut s = good.clone();
        s.angle_increment = 0.0;
        let e = check(&s).unwrap_err().to_string();
        assert!(e.contains("angle_increment = 0"), "{e}");
        let mut s = good.clone();
        s.angle_min = f32::NAN;
        assert!(
            check(&s)
                .unwrap_err()
                .to_string()
                .contains("angle_min = NaN")
        );
        let mut s = good.clone();
        s.ranges.truncate(300);
        let e = check(&s).unwrap_err().to_string();
        assert!(
            e.contains("300 values") && e.contains("give 360 beams"),
            "{e}"
        );
        let mut s = good.clone();
        s.intensities = vec![1.0; 10];
        assert!(
            check(&s)
                .unwrap_err()
                .to_string()
                .contains("intensities has 10")
        );
        // The usual off-by-one of drivers (angle_max one beam short) passes.
        let mut s = good;
        s.angle_max -= s.angle_increment;
        check(&s).unwrap();
    }

    #[test]
    fn a_scan_geometry_is_recognised() {
        let s = scan(720, 0.0, PI / 360.0, wall);
        let r = Resampler::new(&s, fmu360());
        assert!(r.fits(&s));
        assert!(!r.fits(&scan(720, 0.1, PI / 360.0, wall)));
        assert!(!r.fits(&scan(360, 0.0, PI / 180.0, wall)));
    }
}
