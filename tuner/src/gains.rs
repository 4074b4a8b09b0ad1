//! The six tuned gains: their file format, their bounds, and the transform that makes every
//! point of the search space a stable gain set.
//!
//! # Decision vector and bounds
//! The searches work on z ∈ ℝ⁶, unbounded. Each coordinate maps onto its interval by the
//! logistic function σ(z) = 1/(1 + e^(−z)):
//!
//! | z | gain | interval |
//! |---|---|---|
//! | z₀ | kρ [1/s] | [0.1, 1.5] |
//! | z₁ | kα − kρ [1/s] | [0.05, 4] |
//! | z₂ | kβ [1/s] | [−1.5, −0.02] |
//! | z₃ | ζ [1] | [0.05, 3] |
//! | z₄ | η [m³] | [0.01, 3] |
//! | z₅ | Q* [m] | [0.3, 2.5] |
//!
//! The polar law's stability conditions (kρ > 0, kβ < 0, kα > kρ) therefore hold at every
//! point, by the transform, not by a penalty: kα is searched as the margin kα − kρ.

use std::path::Path;

use navigator::Params;
use navigator::params::Gains;

/// The six gains by their FMU parameter names, as `gains.json` holds them.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainsFile {
    /// kρ [1/s].
    pub k_rho: f64,
    /// kα [1/s].
    pub k_alpha: f64,
    /// kβ [1/s].
    pub k_beta: f64,
    /// ζ [1].
    pub zeta: f64,
    /// η [m³].
    pub eta: f64,
    /// Q* [m].
    pub q_star: f64,
}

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

/// Intervals of the transformed coordinates (module docs).
pub const BOUNDS: [(f64, f64); 6] = [
    (0.1, 1.5),
    (0.05, 4.0),
    (-1.5, -0.02),
    (0.05, 3.0),
    (0.01, 3.0),
    (0.3, 2.5),
];

impl From<Gains> for GainsFile {
    fn from(g: Gains) -> Self {
        Self {
            k_rho: g.k_rho,
            k_alpha: g.k_alpha,
            k_beta: g.k_beta,
            zeta: g.zeta,
            eta: g.eta,
            q_star: g.q_star_m,
        }
    }
}

impl From<GainsFile> for Gains {
    fn from(g: GainsFile) -> Self {
        Self {
            k_rho: g.k_rho,
            k_alpha: g.k_alpha,
            k_beta: g.k_beta,
            zeta: g.zeta,
            eta: g.eta,
            q_star_m: g.q_star,
        }
    }
}

impl GainsFile {
    /// The navigator's defaults.
    pub fn defaults() -> Self {
        Gains::default().into()
    }

    /// The values in [`NAMES`] order.
    pub fn values(&self) -> [f64; 6] {
        [
            self.k_rho,
            self.k_alpha,
            self.k_beta,
            self.zeta,
            self.eta,
            self.q_star,
        ]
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
            gains: (*self).into(),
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
        let p = g.apply(Params::with_beams(360));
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

    /// The point of the search space that maps to these gains (clamped into the bounds).
    pub fn to_z(&self) -> [f64; 6] {
        let x = [
            self.k_rho,
            self.k_alpha - self.k_rho,
            self.k_beta,
            self.zeta,
            self.eta,
            self.q_star,
        ];
        let mut z = [0.0; 6];
        for i in 0..6 {
            let (lo, hi) = BOUNDS[i];
            let u = ((x[i] - lo) / (hi - lo)).clamp(1e-6, 1.0 - 1e-6);
            z[i] = (u / (1.0 - u)).ln();
        }
        z
    }

    /// The gains at point `z` of the search space (module docs).
    pub fn from_z(z: &[f64]) -> Self {
        let x: Vec<f64> = (0..6)
            .map(|i| {
                let (lo, hi) = BOUNDS[i];
                lo + (hi - lo) / (1.0 + (-z[i]).exp())
            })
            .collect();
        Self {
            k_rho: x[0],
            k_alpha: x[0] + x[1],
            k_beta: x[2],
            zeta: x[3],
            eta: x[4],
            q_star: x[5],
        }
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
            let g = GainsFile::from_z(&z);
            g.apply(Params::with_beams(360)).validate().unwrap();
            assert!(g.k_rho > 0.0 && g.k_beta < 0.0 && g.k_alpha > g.k_rho);
        }
        let d = GainsFile::defaults();
        let back = GainsFile::from_z(&d.to_z());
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
