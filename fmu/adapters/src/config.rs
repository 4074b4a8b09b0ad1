//! The one reader of both FMUs' build settings, `resources/navigator.cfg` and
//! `resources/plant.cfg`, which the packager writes and `fmi2Instantiate` reads:
//!
//! ```text
//! # comments
//! beams = 360
//! start.k_rho = 0.62
//! ```
//!
//! `beams` fixes the lidar's beam count, so the variable table; each `start.NAME` replaces
//! the start value of the parameter `NAME` (a tuned FMU carries its gains this way). The
//! start values are checked against the model's own variable table ([`apply_starts`]).

use std::path::Path;

use fmi_shell::Description;
use fmi_shell::variables::{Causality, Kind, Variable};

pub use navigator::params::DEFAULT_BEAMS;
/// The largest supported number of lidar beams.
pub const MAX_BEAMS: usize = 8192;

/// A rejected configuration file or start value. Each names the file and line, or the
/// parameter, the value and the valid range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The file exists but cannot be read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        message: String,
    },
    /// A line that is not `key = value`.
    #[error("{at}: expected `key = value`, found `{line}`")]
    Syntax {
        /// `file:line`.
        at: String,
        /// The line.
        line: String,
    },
    /// A beam count outside [1, MAX_BEAMS].
    #[error("{at}: beams = {value} is invalid: valid range is [1, {MAX_BEAMS}]")]
    Beams {
        /// `file:line`.
        at: String,
        /// The value as written.
        value: String,
    },
    /// A start value that is not a number.
    #[error("{at}: {key} = {value} is not a number")]
    NotANumber {
        /// `file:line`.
        at: String,
        /// The key.
        key: String,
        /// The value as written.
        value: String,
    },
    /// A key other than `beams` and `start.NAME`.
    #[error("{at}: unknown key `{key}` (known: beams, start.<parameter>)")]
    UnknownKey {
        /// `file:line`.
        at: String,
        /// The key.
        key: String,
    },
    /// A start value for a name that is no parameter of the model.
    #[error("start value for `{name}`: no such parameter")]
    NoSuchParameter {
        /// The name.
        name: String,
    },
    /// A start value outside the parameter's valid range.
    #[error("start value `{name}` = {value} is invalid: valid range is {range}")]
    OutOfRange {
        /// The parameter.
        name: String,
        /// The value.
        value: f64,
        /// The valid range, in words.
        range: String,
    },
    /// A start value for a parameter that is neither Real nor Boolean, or a Boolean's
    /// value other than 0 and 1.
    #[error("start value `{name}` = {value} is invalid: a Real, or 0/1 for a Boolean")]
    WrongKind {
        /// The parameter.
        name: String,
        /// The value.
        value: f64,
    },
    /// An error in the start values of a file.
    #[error("{origin}: {source}")]
    In {
        /// The file.
        origin: String,
        /// What was wrong.
        source: Box<ConfigError>,
    },
}

/// The build settings of one FMU.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// Lidar beams, [1, MAX_BEAMS].
    pub beams: usize,
    /// Parameter start values by FMU name, in file order.
    pub starts: Vec<(String, f64)>,
}

impl Default for Config {
    fn default() -> Self {
        Self::with_beams(DEFAULT_BEAMS)
    }
}

impl Config {
    /// `beams` beams, no start values.
    pub fn with_beams(beams: usize) -> Self {
        Self {
            beams,
            starts: Vec::new(),
        }
    }

    /// Parses the file's text; `origin` names it in errors (`origin:line: …`).
    pub fn parse(text: &str, origin: &str) -> Result<Self, ConfigError> {
        let mut cfg = Self::default();
        for (n, line) in text.lines().enumerate() {
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let at = format!("{origin}:{}", n + 1);
            let (k, v) = line.split_once('=').ok_or_else(|| ConfigError::Syntax {
                at: at.clone(),
                line: line.to_string(),
            })?;
            let (k, v) = (k.trim(), v.trim());
            if k == "beams" {
                cfg.beams = v
                    .parse::<usize>()
                    .ok()
                    .filter(|b| (1..=MAX_BEAMS).contains(b))
                    .ok_or_else(|| ConfigError::Beams {
                        at,
                        value: v.to_string(),
                    })?;
            } else if let Some(name) = k.strip_prefix("start.") {
                let value = v.parse::<f64>().map_err(|_| ConfigError::NotANumber {
                    at,
                    key: k.to_string(),
                    value: v.to_string(),
                })?;
                cfg.starts.push((name.to_string(), value));
            } else {
                return Err(ConfigError::UnknownKey {
                    at,
                    key: k.to_string(),
                });
            }
        }
        Ok(cfg)
    }

    /// Reads `<resources>/<file>` and returns it with the file's name for messages; the
    /// default configuration without a resources folder or without the file.
    pub fn read(resources: Option<&Path>, file: &str) -> Result<(Self, String), ConfigError> {
        let Some(dir) = resources else {
            return Ok((Self::default(), file.to_string()));
        };
        let path = dir.join(file);
        let origin = path.display().to_string();
        match std::fs::read_to_string(&path) {
            Ok(text) => Ok((Self::parse(&text, &origin)?, origin)),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok((Self::default(), origin)),
            Err(e) => Err(ConfigError::Io {
                path: origin,
                message: e.to_string(),
            }),
        }
    }

    /// The file's text, headed by the model it configures.
    pub fn text(&self, model_identifier: &str) -> String {
        let mut s = format!(
            "# {model_identifier} build configuration, read at fmi2Instantiate\nbeams = {}\n",
            self.beams
        );
        for (name, v) in &self.starts {
            s.push_str(&format!("start.{name} = {v:?}\n"));
        }
        s
    }
}

/// How a model's description follows from its build settings: its configuration file, its
/// variable table for a beam count (with the model's slots `R` in it), and the model's own
/// facts around the table.
#[derive(Clone, Copy, Debug)]
pub struct Layout<R> {
    /// The FMU's `modelIdentifier`, which is its model name too.
    pub model_identifier: &'static str,
    /// The model's description in the XML.
    pub description: &'static str,
    /// The default experiment's stop time (s); it starts at 0 with steps of 0.05 s.
    pub stop_time_s: f64,
    /// The file in `resources/`, e.g. `navigator.cfg`.
    pub file: &'static str,
    /// The variable table for a beam count, and where the model finds each variable in it.
    pub table: fn(usize) -> (Vec<Variable>, R),
}

impl<R> Layout<R> {
    /// The description around a variable table: what the XML and the binary both use.
    pub fn describe(&self, vars: Vec<Variable>) -> Description {
        Description::new(
            self.model_identifier,
            self.model_identifier,
            self.description,
            env!("CARGO_PKG_VERSION"),
            Some(fmi_shell::DefaultExperiment {
                start_time_s: 0.0,
                stop_time_s: self.stop_time_s,
                step_size_s: 0.05,
            }),
            vars,
        )
    }

    /// The description for `beams` beams with the table's own start values.
    pub fn description(&self, beams: usize) -> Description {
        self.describe((self.table)(beams).0)
    }

    /// What `fmi2Instantiate` needs: the configuration in `resources` read and checked, the
    /// beam count, the model's slots, and the description with the configured start values.
    pub fn instantiate(
        &self,
        resources: Option<&Path>,
    ) -> Result<(usize, R, Description), ConfigError> {
        let (cfg, vars, refs) = self.read_table(resources)?;
        Ok((cfg.beams, refs, self.describe(vars)))
    }

    /// The description with `cfg`'s beams and start values.
    pub fn configured(&self, cfg: &Config) -> Result<Description, ConfigError> {
        Ok(self.describe(self.table_of(cfg)?.0))
    }

    /// Reads `<resources>/<file>`, with its start values checked against the variable
    /// table; the default configuration without one.
    pub fn read(&self, resources: Option<&Path>) -> Result<Config, ConfigError> {
        Ok(self.read_table(resources)?.0)
    }

    /// The variable table for `cfg`, with its start values.
    fn table_of(&self, cfg: &Config) -> Result<(Vec<Variable>, R), ConfigError> {
        let (mut vars, refs) = (self.table)(cfg.beams);
        apply_starts(&mut vars, &cfg.starts)?;
        Ok((vars, refs))
    }

    /// [`Layout::read`] with the table it checked the start values against.
    fn read_table(
        &self,
        resources: Option<&Path>,
    ) -> Result<(Config, Vec<Variable>, R), ConfigError> {
        let (cfg, origin) = Config::read(resources, self.file)?;
        let (vars, refs) = self.table_of(&cfg).map_err(|e| ConfigError::In {
            origin,
            source: Box::new(e),
        })?;
        Ok((cfg, vars, refs))
    }
}

/// Replaces the start values of Real and Boolean parameters (Booleans as 0 or 1). Every name
/// must be a parameter and every value in its valid range.
pub fn apply_starts(vars: &mut [Variable], starts: &[(String, f64)]) -> Result<(), ConfigError> {
    for (name, value) in starts {
        let var = vars
            .iter_mut()
            .find(|v| v.name == *name && v.causality == Causality::Parameter)
            .ok_or_else(|| ConfigError::NoSuchParameter { name: name.clone() })?;
        match &mut var.kind {
            Kind::Real { start, valid, .. } => {
                if !valid.accepts(*value) {
                    return Err(ConfigError::OutOfRange {
                        name: name.clone(),
                        value: *value,
                        range: valid.describe(),
                    });
                }
                *start = Some(*value);
            }
            Kind::Boolean { start, .. } if *value == 0.0 || *value == 1.0 => {
                *start = Some(*value == 1.0);
            }
            _ => {
                return Err(ConfigError::WrongKind {
                    name: name.clone(),
                    value: *value,
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_text_reads_back_and_errors_name_file_and_line() {
        let cfg = Config {
            beams: 720,
            starts: vec![("k_rho".into(), 0.62)],
        };
        assert_eq!(
            Config::parse(&cfg.text("KobukiNavigator"), "x.cfg").unwrap(),
            cfg
        );
        for (text, want) in [
            (
                "beams = 0\n",
                "x.cfg:1: beams = 0 is invalid: valid range is [1, 8192]",
            ),
            (
                "# c\nbeams 3\n",
                "x.cfg:2: expected `key = value`, found `beams 3`",
            ),
            (
                "start.k_rho = fast\n",
                "x.cfg:1: start.k_rho = fast is not a number",
            ),
            (
                "speed = 1\n",
                "x.cfg:1: unknown key `speed` (known: beams, start.<parameter>)",
            ),
        ] {
            assert_eq!(Config::parse(text, "x.cfg").unwrap_err().to_string(), want);
        }
        assert_eq!(Config::read(None, "x.cfg").unwrap().0, Config::default());
    }
}
