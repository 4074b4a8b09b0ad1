//! Scenarios: a world, a start pose, a goal pose, a time limit and a success rule.
//!
//! # TOML format
//! ```toml
//! name = "paper-fig4"                 # optional; default: the file name
//! description = "…"                   # optional
//! world = "../worlds/paper-fig4.toml" # TOML or SDF world, relative to this file; optional
//! start = [0.0, 0.0, 0.0]             # x [m], y [m], theta [rad]
//! goal = [4.0, 0.0, 0.0]
//! time_limit_s = 60.0
//! control_period_s = 0.05             # optional, default 0.05 (20 Hz)
//! profile = "realistic"               # optional: "ideal" or "realistic" (models::profile);
//!                                     # default: the command line's --profile
//! [success]                           # optional
//! position_tolerance_m = 0.1          # default 0.1
//! heading_tolerance_rad = 0.2         # optional: no heading condition without it
//! [params]                            # optional navigator parameters, by FMU name
//! q_star = 1.0
//! ```
//! `protocol = "barn"` with an SDF `world` applies the BARN protocol: start
//! (−2.25, 3, π/2), goal (−2.25, 13), success within 1 m, 100 s; the keys it sets may not
//! be given too. Every error names the file, the line and the field.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::profile::Profile;
use crate::world::{FileError, World, WorldError, line_of, toml_error};

/// When a run counts as a success: the true pose within these tolerances, no collision,
/// within the time limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Success {
    /// Position tolerance (m).
    pub position_tolerance_m: f64,
    /// Heading tolerance (rad); `None`: any heading.
    pub heading_tolerance_rad: Option<f64>,
}

/// BARN specifics: the reference path length for the score.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Barn {
    /// Start → reference path → goal (m).
    pub path_length_m: f64,
    /// The speed that defines t_opt = path length / speed (m/s) (SPEC: 2 m/s).
    pub reference_speed_m_s: f64,
}

/// A scenario, ready to run.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Name for reports and output folders.
    pub name: String,
    /// What it shows.
    pub description: String,
    /// The world.
    pub world: World,
    /// Where the world came from, if from a file.
    pub world_path: Option<PathBuf>,
    /// Start pose (x (m), y (m), θ (rad)).
    pub start: (f64, f64, f64),
    /// Goal pose.
    pub goal: (f64, f64, f64),
    /// Simulated time limit (s).
    pub time_limit_s: f64,
    /// Navigator period (s).
    pub control_period_s: f64,
    /// Success rule.
    pub success: Success,
    /// Navigator parameter overrides, by FMU name.
    pub params: Vec<(String, f64)>,
    /// Set for BARN runs.
    pub barn: Option<Barn>,
    /// The robot profile this scenario asks for (`profile = "realistic"`); `None`: the
    /// one the command line picks.
    pub profile: Option<Profile>,
}

/// What can be wrong with a scenario file, or with the world file it names.
pub type ScenarioError = FileError;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: Option<String>,
    description: Option<String>,
    world: Option<String>,
    protocol: Option<String>,
    start: Option<[f64; 3]>,
    goal: Option<[f64; 3]>,
    time_limit_s: Option<f64>,
    control_period_s: Option<f64>,
    success: Option<SuccessFile>,
    params: Option<toml::Table>,
    profile: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SuccessFile {
    position_tolerance_m: Option<f64>,
    heading_tolerance_rad: Option<f64>,
}

/// The BARN protocol's start pose.
pub const BARN_START: (f64, f64, f64) = (-2.25, 3.0, std::f64::consts::FRAC_PI_2);
/// The BARN protocol's goal (heading free).
pub const BARN_GOAL: (f64, f64, f64) = (-2.25, 13.0, std::f64::consts::FRAC_PI_2);

impl Scenario {
    /// Reads a scenario TOML file, or applies the BARN protocol to an SDF world file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        if matches!(
            path.extension().and_then(|e| e.to_str()),
            Some("world" | "sdf")
        ) {
            return Ok(Self::barn(World::load(path)?, path));
        }
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.into(),
            source,
        })?;
        Self::from_toml(&text, path)
    }

    /// The BARN protocol on a world loaded from `sdf_path` (see the module docs). The
    /// reference path comes from `path_files/path_N.npy` beside `world_N.world` when present,
    /// else the straight line.
    pub fn barn(world: World, sdf_path: &Path) -> Scenario {
        let straight = (BARN_GOAL.0 - BARN_START.0).hypot(BARN_GOAL.1 - BARN_START.1);
        let path_length_m = barn_path_length(sdf_path).unwrap_or(straight);
        Scenario {
            name: world.name.clone(),
            description: format!("BARN protocol on {}", sdf_path.display()),
            world,
            world_path: Some(sdf_path.into()),
            start: BARN_START,
            goal: BARN_GOAL,
            time_limit_s: 100.0,
            control_period_s: 0.05,
            success: Success {
                position_tolerance_m: 1.0,
                heading_tolerance_rad: None,
            },
            params: Vec::new(),
            barn: Some(Barn {
                path_length_m,
                reference_speed_m_s: 2.0,
            }),
            profile: None,
        }
    }

    /// Parses the TOML format; `path` locates the world and names the file in errors.
    pub fn from_toml(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
        let err = |line: usize, message: String| ScenarioError::Parse {
            path: path.into(),
            line,
            message,
        };
        let f: File = toml::from_str(text).map_err(|e| {
            let (line, message) = toml_error(text, &e);
            err(line, message)
        })?;
        let key_line = |key: &str| {
            text.lines()
                .position(|l| {
                    l.trim_start().starts_with(key)
                        && l.trim_start()[key.len()..].trim_start().starts_with('=')
                })
                .map_or(1, |i| i + 1)
        };
        let world_path = f
            .world
            .as_ref()
            .map(|w| path.parent().unwrap_or(Path::new(".")).join(w));
        let world = match &world_path {
            Some(p) => World::load(p).map_err(|e| match e {
                WorldError::Io { source, .. } => err(
                    key_line("world"),
                    format!("field `world`: cannot read {}: {source}", p.display()),
                ),
                other => other,
            })?,
            None => World::default(),
        };
        let mut s = if f.protocol.as_deref() == Some("barn") {
            let Some(p) = &world_path else {
                return Err(err(
                    key_line("protocol"),
                    "field `protocol` = \"barn\" needs a `world` (an SDF file)".into(),
                ));
            };
            for (key, given) in [
                ("start", f.start.is_some()),
                ("goal", f.goal.is_some()),
                ("time_limit_s", f.time_limit_s.is_some()),
                ("success", f.success.is_some()),
            ] {
                if given {
                    return Err(err(
                        key_line(key),
                        format!("field `{key}` is set by protocol \"barn\" and may not be given"),
                    ));
                }
            }
            Self::barn(world, p)
        } else {
            if let Some(p) = &f.protocol {
                return Err(err(
                    key_line("protocol"),
                    format!("field `protocol` = \"{p}\" is invalid: valid values are \"barn\""),
                ));
            }
            let need = |v: Option<[f64; 3]>, key: &str| {
                v.ok_or_else(|| err(1, format!("missing field `{key}`")))
            };
            let start = need(f.start, "start")?;
            let goal = need(f.goal, "goal")?;
            let time_limit_s = f
                .time_limit_s
                .ok_or_else(|| err(1, "missing field `time_limit_s`".into()))?;
            let succ = f.success.unwrap_or(SuccessFile {
                position_tolerance_m: None,
                heading_tolerance_rad: None,
            });
            Scenario {
                name: String::new(),
                description: String::new(),
                world,
                world_path: world_path.clone(),
                start: (start[0], start[1], start[2]),
                goal: (goal[0], goal[1], goal[2]),
                time_limit_s,
                control_period_s: 0.05,
                success: Success {
                    position_tolerance_m: succ.position_tolerance_m.unwrap_or(0.1),
                    heading_tolerance_rad: succ.heading_tolerance_rad,
                },
                params: Vec::new(),
                barn: None,
                profile: None,
            }
        };
        s.name = f.name.unwrap_or_else(|| {
            path.file_stem()
                .and_then(|x| x.to_str())
                .unwrap_or("scenario")
                .to_string()
        });
        if let Some(d) = f.description {
            s.description = d;
        }
        if let Some(h) = f.control_period_s {
            s.control_period_s = h;
        }
        if let Some(name) = &f.profile {
            s.profile = Some(Profile::from_name(name).ok_or_else(|| {
                err(
                    key_line("profile"),
                    format!(
                        "field `profile` = \"{name}\" is invalid: valid values are \"ideal\", \"realistic\""
                    ),
                )
            })?);
        }
        let finite3 = |v: (f64, f64, f64)| v.0.is_finite() && v.1.is_finite() && v.2.is_finite();
        if !finite3(s.start) {
            return Err(err(
                key_line("start"),
                "field `start` must be three finite numbers [x, y, theta]".into(),
            ));
        }
        if !finite3(s.goal) {
            return Err(err(
                key_line("goal"),
                "field `goal` must be three finite numbers [x, y, theta]".into(),
            ));
        }
        if !(s.time_limit_s.is_finite() && s.time_limit_s > 0.0) {
            return Err(err(
                key_line("time_limit_s"),
                format!(
                    "field `time_limit_s` = {} is invalid: valid range is > 0",
                    s.time_limit_s
                ),
            ));
        }
        if !(s.control_period_s.is_finite()
            && s.control_period_s > 0.0
            && s.control_period_s <= 1.0)
        {
            return Err(err(
                key_line("control_period_s"),
                format!(
                    "field `control_period_s` = {} is invalid: valid range is (0, 1]",
                    s.control_period_s
                ),
            ));
        }
        if !(s.success.position_tolerance_m.is_finite() && s.success.position_tolerance_m > 0.0) {
            return Err(err(
                key_line("position_tolerance_m"),
                format!(
                    "field `success.position_tolerance_m` = {} is invalid: valid range is > 0",
                    s.success.position_tolerance_m
                ),
            ));
        }
        if let Some(h) = s.success.heading_tolerance_rad
            && !(h.is_finite() && h > 0.0)
        {
            return Err(err(
                key_line("heading_tolerance_rad"),
                format!(
                    "field `success.heading_tolerance_rad` = {h} is invalid: valid range is > 0"
                ),
            ));
        }
        if let Some(t) = f.params {
            // Dotted names (`filter.enabled = false`) arrive as nested tables: flatten them.
            let mut stack: Vec<(String, toml::Value)> = t.into_iter().collect();
            while let Some((k, v)) = stack.pop() {
                if let toml::Value::Table(inner) = v {
                    stack.extend(inner.into_iter().map(|(k2, v2)| (format!("{k}.{k2}"), v2)));
                    continue;
                }
                let value = v
                    .as_float()
                    .or_else(|| v.as_integer().map(|i| i as f64))
                    .or_else(|| v.as_bool().map(|b| f64::from(u8::from(b))));
                match value {
                    Some(x) => s.params.push((k, x)),
                    None => {
                        let last = k.rsplit('.').next().unwrap_or(&k).to_string();
                        return Err(err(
                            key_line(&last),
                            format!("field `params.{k}` must be a number or a boolean"),
                        ));
                    }
                }
            }
            s.params.sort_by(|a, b| a.0.cmp(&b.0));
        }
        Ok(s)
    }

    /// True when a true pose (x, y, θ) meets the success rule.
    pub fn reached(&self, pose: (f64, f64, f64)) -> bool {
        let d = (pose.0 - self.goal.0).hypot(pose.1 - self.goal.1);
        let dh = kobuki::angle::wrap(pose.2 - self.goal.2).abs();
        d <= self.success.position_tolerance_m
            && self.success.heading_tolerance_rad.is_none_or(|h| dh <= h)
    }
}

/// Start → reference path → goal (m) from `path_files/path_N.npy` beside `world_N.world`.
pub fn barn_path_length(sdf_path: &Path) -> Option<f64> {
    let stem = sdf_path.file_stem()?.to_str()?;
    let n = stem.strip_prefix("world_")?;
    let npy = sdf_path
        .parent()?
        .join("path_files")
        .join(format!("path_{n}.npy"));
    let cells = read_npy_i64_pairs(&std::fs::read(npy).ok()?)?;
    let pts: Vec<(f64, f64)> = cells
        .iter()
        .map(|&(r, c)| (0.15 * r as f64 - 0.075 - 4.5, 0.15 * c as f64 + 0.075 + 5.0))
        .collect();
    let mut len = 0.0;
    let mut prev = (BARN_START.0, BARN_START.1);
    for p in pts
        .iter()
        .copied()
        .chain(std::iter::once((BARN_GOAL.0, BARN_GOAL.1)))
    {
        len += (p.0 - prev.0).hypot(p.1 - prev.1);
        prev = p;
    }
    Some(len)
}

/// Reads a NumPy `.npy` array of little-endian int64 with shape (K, 2), C order.
pub fn read_npy_i64_pairs(bytes: &[u8]) -> Option<Vec<(i64, i64)>> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return None;
    }
    let (hlen, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        _ => (
            u32::from_le_bytes(bytes.get(8..12)?.try_into().ok()?) as usize,
            12,
        ),
    };
    let header = std::str::from_utf8(bytes.get(start..start + hlen)?).ok()?;
    if !header.contains("'<i8'")
        || header.contains("'fortran_order': True")
        || !header.contains(", 2)")
    {
        return None;
    }
    let data = bytes.get(start + hlen..)?;
    let vals: Vec<i64> = data
        .chunks_exact(8)
        .map(|c| i64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect();
    Some(vals.chunks_exact(2).map(|p| (p[0], p[1])).collect())
}

/// The 1-based line of byte offset `at` (re-exported for callers' messages).
pub fn line_at(text: &str, at: usize) -> usize {
    line_of(text, at)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_file_line_and_field() {
        let p = Path::new("s.toml");
        let e = Scenario::from_toml(
            "start = [0.0, 0.0, 0.0]\ngoal = [1.0, 0.0]\ntime_limit_s = 10.0\n",
            p,
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("s.toml:2:"), "{e}");
        let e = Scenario::from_toml(
            "start = [0.0, 0.0, 0.0]\ngoal = [1.0, 0.0, 0.0]\ntime_limit_s = -1.0\n",
            p,
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "s.toml:3: field `time_limit_s` = -1 is invalid: valid range is > 0"
        );
        let e = Scenario::from_toml(
            "start = [0.0, 0.0, 0.0]\ngoal = [1.0, 0.0, 0.0]\ntime_limit_s = 5.0\nspeed = 3\n",
            p,
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("s.toml:4") && e.to_string().contains("speed"),
            "{e}"
        );
        let e = Scenario::from_toml("start = [0.0, 0.0, 0.0]\ngoal = [1.0, 0.0, 0.0]\ntime_limit_s = 5.0\nworld = \"nope.toml\"\n", p).unwrap_err();
        assert!(e.to_string().starts_with("s.toml:4: field `world`"), "{e}");
    }

    #[test]
    fn success_rule_and_params() {
        let s = Scenario::from_toml("start = [0.0, 0.0, 0.0]\ngoal = [1.0, 0.0, 1.0]\ntime_limit_s = 5.0\n[success]\nposition_tolerance_m = 0.2\nheading_tolerance_rad = 0.1\n[params]\nq_star = 0.8\nfilter.enabled = false\n", Path::new("ok.toml")).unwrap();
        assert_eq!(s.name, "ok");
        assert!(s.reached((0.9, 0.1, 1.05)));
        assert!(!s.reached((0.9, 0.1, 1.2)));
        assert!(s.params.contains(&("q_star".into(), 0.8)));
    }

    #[test]
    fn npy_pairs_parse() {
        let mut b = b"\x93NUMPY\x01\x00".to_vec();
        let header = "{'descr': '<i8', 'fortran_order': False, 'shape': (2, 2), }          \n";
        b.extend_from_slice(&(header.len() as u16).to_le_bytes());
        b.extend_from_slice(header.as_bytes());
        for v in [1i64, 2, 3, 4] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        assert_eq!(read_npy_i64_pairs(&b), Some(vec![(1, 2), (3, 4)]));
        assert_eq!(read_npy_i64_pairs(b"nope"), None);
    }
}
