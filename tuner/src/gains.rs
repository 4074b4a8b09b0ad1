//! The six tuned gains: their file format, their bounds, and the transform that makes every
//! point of the search space a stable gain set.
//!
//! # Decision vector and bounds
//! The searches work on z ∈ ℝ⁶, unbounded. Each coordinate maps onto its interval by the
//! logistic function σ(z) = 1/(1 + e^(−z)):
//!
//! | z | gain | interval (the Kobuki's defaults) |
//! |---|---|---|
//! | z₀ | kρ (1/s) | [0.1, v_max / goal.tolerance] = [0.1, 23.3] |
//! | z₁ | kα − kρ (1/s) | [0.05, 4] |
//! | z₂ | kβ (1/s) | [−1.5, −0.001] |
//! | z₃ | ζ (1) | [0.05, 3] |
//! | z₄ | η (m³) | [0.0001, 3] |
//! | z₅ | Q* (m) | [robot.radius + filter.d_safe, 2.5] = [0.478, 2.5] |
//!
//! The polar law's stability conditions (kρ > 0, kβ < 0, kα > kρ) therefore hold at every
//! point, by the transform, not by a penalty: kα is searched as the margin kα − kρ.
//!
//! These are the default intervals ([`coordinates`], which says why each end is where it
//! is); a [`Space`] may set others, which must keep every point valid
//! ([`Space::with_bound`]).

use std::path::Path;

use navigator::Params;
use navigator::params::Gains;
use navigator::params::table::spec;
use serde::de::{self, MapAccess, Visitor};
use serde::ser::SerializeMap;

/// The six gains, read and written as `gains.json` holds them: an object of the gains by
/// their FMU parameter names ([`NAMES`]), in that order. Names, values and checks come
/// from the navigator's parameter table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainsFile(pub Gains);

/// A gains file that cannot be read or holds bad gains. Each names the file and the line.
#[derive(Debug, thiserror::Error)]
pub enum GainsError {
    /// The file cannot be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Not a gains object (the message carries line and column).
    #[error("{path}:{line}:{column}: {source}", line = source.line(), column = source.column())]
    Json {
        /// The file.
        path: std::path::PathBuf,
        /// What serde_json found.
        source: serde_json::Error,
    },
    /// A gain outside its range or the stability conditions.
    #[error("{path}:{line}: field `{field}`: {source}", field = source.name)]
    Invalid {
        /// The file.
        path: std::path::PathBuf,
        /// The field's line.
        line: usize,
        /// The parameter's complaint.
        source: navigator::ParamError,
    },
}

/// The FMU parameter names, in decision-vector order.
pub const NAMES: [&str; 6] = navigator::params::GAINS;

/// The unit of a gain as the parameter table declares it; "" for a pure number.
pub fn unit(name: &str) -> &'static str {
    navigator::params::table::spec(name)
        .and_then(|s| s.unit())
        .unwrap_or("")
}

/// One coordinate of the search space: the gain it sets and its interval. `margin`: the
/// coordinate is the gain's margin above kρ (kα − kρ), which keeps kα > kρ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coordinate {
    /// The gain's FMU parameter name.
    pub name: &'static str,
    /// The interval's lower end, in the gain's unit.
    pub lo: f64,
    /// The interval's upper end.
    pub hi: f64,
    /// Searched as the margin above kρ.
    pub margin: bool,
}

/// The smallest η of the default box (m³): the repulsive field may be all but off, never
/// off (η > 0).
pub const ETA_MIN: f64 = 1e-4;
/// The kβ nearest 0 of the default box (1/s): the final-heading term may be all but off,
/// never off or reversed (kβ < 0).
pub const K_BETA_MAX: f64 = -1e-3;

/// The coordinates of z, in [`NAMES`] order (module docs), for a robot with parameters `p`:
///
/// - kρ up to v_max / `goal.tolerance`: beyond it, v = kρρ is at v_max for every target the
///   robot still drives to, so a larger kρ changes nothing;
/// - Q* from `robot.radius` + `filter.d_safe`: the field reaches past the distance the
///   velocity filter keeps, so that it acts before the filter must;
/// - η from [`ETA_MIN`] and kβ up to [`K_BETA_MAX`]: their signs are the physics, how small
///   they may get is the search's to find;
/// - kα − kρ in [0.05, 4] 1/s, kβ from −1.5 1/s, ζ in [0.05, 3], η and Q* up to 3 m³ and
///   2.5 m: the reach of the search.
pub fn coordinates(p: &Params) -> [Coordinate; 6] {
    let c = |name: &'static str, lo: f64, hi: f64, margin: bool| Coordinate {
        name,
        lo,
        hi,
        margin,
    };
    [
        c(
            NAMES[0],
            0.1,
            p.limits.v_max_m_s / p.planner.goal_tolerance_m,
            false,
        ),
        c(NAMES[1], 0.05, 4.0, true),
        c(NAMES[2], -1.5, K_BETA_MAX, false),
        c(NAMES[3], 0.05, 3.0, false),
        c(NAMES[4], ETA_MIN, 3.0, false),
        c(NAMES[5], p.robot.radius_m + p.filter.d_safe_m, 2.5, false),
    ]
}

impl GainsFile {
    /// The navigator's defaults.
    pub fn defaults() -> Self {
        Self(Gains::default())
    }

    /// The values in [`NAMES`] order, read through the parameter table.
    pub fn values(&self) -> [f64; 6] {
        let p = self.apply(Params::default());
        NAMES.map(|n| spec(n).expect("every gain is a parameter").value(&p))
    }

    /// The gains with these values in [`NAMES`] order, set through the parameter table.
    pub fn from_values(values: [f64; 6]) -> Self {
        let mut p = Params::default();
        for (n, v) in NAMES.iter().zip(values) {
            spec(n)
                .expect("every gain is a parameter")
                .set_value(&mut p, v);
        }
        Self(p.gains)
    }

    /// (name, value) pairs in [`NAMES`] order.
    pub fn named(&self) -> Vec<(String, f64)> {
        NAMES
            .iter()
            .zip(self.values())
            .map(|(n, v)| (n.to_string(), v))
            .collect()
    }

    /// `base` with these gains.
    pub fn apply(&self, base: Params) -> Params {
        Params {
            gains: self.0,
            ..base
        }
    }

    /// Reads and checks a gains file. Errors name the file, the line and the field.
    pub fn load(path: &Path) -> Result<Self, GainsError> {
        let text = std::fs::read_to_string(path).map_err(|source| GainsError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses and checks the text of a gains file found at `path`.
    pub fn parse(text: &str, path: &Path) -> Result<Self, GainsError> {
        let g: Self = serde_json::from_str(text).map_err(|source| GainsError::Json {
            path: path.to_path_buf(),
            source,
        })?;
        let p = g.apply(Params::default());
        p.validate().map_err(|source| GainsError::Invalid {
            path: path.to_path_buf(),
            line: field_line(text, source.name).unwrap_or(1),
            source,
        })?;
        Ok(g)
    }

    /// The JSON text, one gain per line.
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("plain numbers serialise");
        s.push('\n');
        s
    }
}

/// The search space: the interval of each coordinate of z (module docs). The default is
/// [`coordinates`] of the default robot; `tune --bounds` narrows or widens an interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Space(pub [Coordinate; 6]);

impl Default for Space {
    fn default() -> Self {
        Space(coordinates(&Params::default()))
    }
}

impl Space {
    /// This space with the coordinate of gain `name` on [`lo`, `hi`] (for `k_alpha`: the
    /// margin kα − kρ). Every point of the new interval must be a valid gain: kρ, the margin,
    /// ζ, η and Q* above 0, kβ below 0.
    pub fn with_bound(mut self, name: &str, lo: f64, hi: f64) -> Result<Self, String> {
        let c =
            self.0.iter_mut().find(|c| c.name == name).ok_or_else(|| {
                format!("--bounds `{name}`: valid names are {}", NAMES.join(", "))
            })?;
        let what = if c.margin { "k_alpha - k_rho" } else { name };
        // A gain keeps the sign of its default interval: kβ below 0, the others above.
        let negative = c.hi < 0.0;
        let valid = if negative {
            lo.is_finite() && hi < 0.0
        } else {
            lo > 0.0 && hi.is_finite()
        };
        let ordered = lo < hi; // false for NaN too
        if !ordered || !valid {
            let range = if negative { "< 0" } else { "> 0" };
            return Err(format!(
                "--bounds {name}={lo}:{hi} is invalid: valid is LO < HI, both finite and {what} {range}"
            ));
        }
        (c.lo, c.hi) = (lo, hi);
        Ok(self)
    }

    /// True when this is the default space.
    pub fn is_default(&self) -> bool {
        *self == Space::default()
    }

    /// The point of the search space that maps to `g` (clamped into the bounds).
    pub fn to_z(&self, g: &GainsFile) -> [f64; 6] {
        let v = g.values();
        let mut z = [0.0; 6];
        for (i, c) in self.0.iter().enumerate() {
            let x = if c.margin { v[i] - v[0] } else { v[i] };
            let u = ((x - c.lo) / (c.hi - c.lo)).clamp(1e-6, 1.0 - 1e-6);
            z[i] = (u / (1.0 - u)).ln();
        }
        z
    }

    /// The gains at point `z` of the search space (module docs).
    pub fn from_z(&self, z: &[f64]) -> GainsFile {
        let x = self
            .0
            .iter()
            .zip(z)
            .map(|(c, z)| c.lo + (c.hi - c.lo) / (1.0 + (-z).exp()));
        let mut v = [0.0; 6];
        for ((i, c), x) in self.0.iter().enumerate().zip(x) {
            v[i] = if c.margin { v[0] + x } else { x };
        }
        GainsFile::from_values(v)
    }

    /// The coordinates of `g` within `share` of the interval's width from one of its ends:
    /// (the coordinate, its value, the end it is near). A tuned gain there says that the
    /// optimum may lie beyond the box.
    pub fn near_bounds(&self, g: &GainsFile, share: f64) -> Vec<(Coordinate, f64, f64)> {
        let v = g.values();
        self.0
            .iter()
            .enumerate()
            .filter_map(|(i, c)| {
                let x = if c.margin { v[i] - v[0] } else { v[i] };
                let near = share * (c.hi - c.lo);
                if x - c.lo <= near {
                    Some((*c, x, c.lo))
                } else if c.hi - x <= near {
                    Some((*c, x, c.hi))
                } else {
                    None
                }
            })
            .collect()
    }
}

impl Coordinate {
    /// The coordinate's name in words: the gain's, or `k_alpha - k_rho` for the margin.
    pub fn label(&self) -> String {
        if self.margin {
            format!("{} - {}", self.name, NAMES[0])
        } else {
            self.name.to_string()
        }
    }
}

impl serde::Serialize for GainsFile {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(NAMES.len()))?;
        for (n, v) in NAMES.iter().zip(self.values()) {
            m.serialize_entry(n, &v)?;
        }
        m.end()
    }
}

impl<'de> serde::Deserialize<'de> for GainsFile {
    /// Every gain by its name, once; no other field.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Fields;
        impl<'de> Visitor<'de> for Fields {
            type Value = GainsFile;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(
                    f,
                    "an object of the six gains by name: {}",
                    NAMES.join(", ")
                )
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<GainsFile, A::Error> {
                let mut values = [None; 6];
                while let Some(key) = map.next_key::<String>()? {
                    let i = NAMES
                        .iter()
                        .position(|n| *n == key)
                        .ok_or_else(|| de::Error::unknown_field(&key, &NAMES))?;
                    if values[i].is_some() {
                        return Err(de::Error::duplicate_field(NAMES[i]));
                    }
                    values[i] = Some(map.next_value::<f64>()?);
                }
                let mut out = [0.0; 6];
                for (i, v) in values.into_iter().enumerate() {
                    out[i] = v.ok_or_else(|| de::Error::missing_field(NAMES[i]))?;
                }
                Ok(GainsFile::from_values(out))
            }
        }
        d.deserialize_map(Fields)
    }
}

/// The 1-based line on which `"name"` first appears as a key.
fn field_line(text: &str, name: &str) -> Option<usize> {
    let key = format!("\"{name}\"");
    text.lines().position(|l| l.contains(&key)).map(|i| i + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_coordinates_are_the_gains_and_only_k_alpha_is_a_margin_over_k_rho() {
        let coordinates = coordinates(&Params::default());
        assert_eq!(coordinates.map(|c| c.name), NAMES);
        assert_eq!(
            NAMES[0], "k_rho",
            "the margin is taken over the first coordinate"
        );
        for c in coordinates {
            assert_eq!(c.margin, c.name == "k_alpha", "{}", c.name);
            assert!(c.lo < c.hi, "{}", c.name);
        }
    }

    #[test]
    fn every_point_of_the_search_space_is_a_stable_gain_set() {
        for k in -40..=40 {
            let z = [
                f64::from(k) * 0.9,
                -f64::from(k),
                3.0,
                -7.0,
                0.0,
                f64::from(k),
            ];
            let g = Space::default().from_z(&z);
            g.apply(Params::default()).validate().unwrap();
            let g = g.0;
            assert!(g.k_rho > 0.0 && g.k_beta < 0.0 && g.k_alpha > g.k_rho);
        }
        let d = GainsFile::defaults();
        let back = Space::default().from_z(&Space::default().to_z(&d));
        for (a, b) in d.values().iter().zip(back.values()) {
            assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        }
    }

    #[test]
    fn bad_files_name_file_line_and_field() {
        let p = Path::new("gains.json");
        let ok = GainsFile::defaults().to_json();
        assert_eq!(GainsFile::parse(&ok, p).unwrap(), GainsFile::defaults());
        let cases = [
            (
                ok.replace("\"k_beta\": -0.3", "\"k_beta\": 0.3"),
                "gains.json:4: field `k_beta`",
            ),
            (ok.replace("\"eta\"", "\"etta\""), "gains.json:6:"),
            (
                ok.replace("\"q_star\": 1.0", "\"q_star\": \"far\""),
                "gains.json:7:",
            ),
            (
                ok.replace(",\n  \"q_star\": 1.0", ""),
                "missing field `q_star`",
            ),
            ("{".to_string(), "gains.json:1:"),
        ];
        for (text, want) in cases {
            let e = GainsFile::parse(&text, p).unwrap_err().to_string();
            assert!(e.contains(want), "{text}\n→ {e}");
        }
        let e =
            GainsFile::parse(&ok.replace("\"k_beta\": -0.3", "\"k_beta\": 0.3"), p).unwrap_err();
        assert!(
            matches!(e, GainsError::Invalid { line: 4, .. }),
            "{e}: the field's line"
        );
        let e = e.to_string();
        assert!(e.contains("= 0.3") && e.contains("< 0"), "{e}");
    }
}
