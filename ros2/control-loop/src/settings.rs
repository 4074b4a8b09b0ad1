//! The node's own settings, each declared once: its ROS parameter name, what it does, its
//! default and its valid values; and [`Config`], their values. [`Config::default`], the
//! node's command-line defaults and checks, and its ROS parameter descriptors all read them
//! here.

/// The node's timing and checks.
#[derive(Clone, Debug)]
pub struct Config {
    /// Control rate (Hz).
    pub rate_hz: f64,
    /// Brake when the newest scan is older than this (s).
    pub scan_timeout_s: f64,
    /// Brake when the newest odometry is older than this (s).
    pub odom_timeout_s: f64,
    /// Accept goals in any frame. Off: a goal's `frame_id` must be empty or the odometry's,
    /// because the node has no transforms and the FMU plans in the odometry frame.
    pub any_goal_frame: bool,
    /// Publish the RViz markers and the escape path.
    pub markers: bool,
    /// Their rate (Hz).
    pub markers_rate_hz: f64,
}

impl Default for Config {
    /// Every setting at its declared default.
    fn default() -> Self {
        Self {
            rate_hz: RATE.default_value(),
            scan_timeout_s: SCAN_TIMEOUT.default_value(),
            odom_timeout_s: ODOM_TIMEOUT.default_value(),
            any_goal_frame: ANY_GOAL_FRAME.default_value() != 0.0,
            markers: MARKERS.default_value() != 0.0,
            markers_rate_hz: MARKERS_RATE.default_value(),
        }
    }
}

impl Config {
    /// Sets the setting `name` (Booleans as 0 or 1) to `v`, unchecked. False when `name` is
    /// none of them.
    pub fn set(&mut self, name: &str, v: f64) -> bool {
        match by_name(name) {
            Some(s) => {
                (s.set)(self, v);
                true
            }
            None => false,
        }
    }
}

/// The type of a setting, its default and its valid values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// A number in `[min, max]`, with its unit.
    Real {
        /// The default.
        default: f64,
        /// The smallest valid value.
        min: f64,
        /// The largest valid value.
        max: f64,
        /// The unit, as the help and the descriptions write it.
        unit: &'static str,
    },
    /// An on/off switch.
    Bool {
        /// The default.
        default: bool,
    },
}

/// One setting of the node.
#[derive(Clone, Copy, Debug)]
pub struct Setting {
    /// The ROS parameter name; the command-line flag is `--` and this name with `-` for `_`.
    pub name: &'static str,
    /// What it does, for the help and the parameter's description.
    pub description: &'static str,
    /// Its type, default and range.
    pub kind: Kind,
    /// Reads it from a [`Config`] (Booleans as 0 or 1).
    pub get: fn(&Config) -> f64,
    /// Writes it into a [`Config`], unchecked (Booleans: true unless 0).
    pub set: fn(&mut Config, f64),
}

impl Setting {
    /// The default of a Real setting (0 or 1 for a Boolean).
    pub const fn default_value(&self) -> f64 {
        match self.kind {
            Kind::Real { default, .. } => default,
            Kind::Bool { default } => default as u8 as f64,
        }
    }

    /// `Ok` when `v` is valid, else the reason, naming the setting, the value and the range.
    pub fn check(&self, v: f64) -> Result<f64, String> {
        match self.kind {
            Kind::Real { min, max, unit, .. } if !(v.is_finite() && (min..=max).contains(&v)) => {
                Err(format!(
                    "{} {v} is invalid: valid range is [{min}, {max}] {unit}",
                    self.name
                ))
            }
            Kind::Bool { .. } if v != 0.0 && v != 1.0 => {
                Err(format!("{} {v} is invalid: valid is 0 or 1", self.name))
            }
            _ => Ok(v),
        }
    }

    /// Reads a command-line value of a Real setting and checks it.
    pub fn parse(&self, s: &str) -> Result<f64, String> {
        let v = s
            .trim()
            .parse::<f64>()
            .map_err(|_| format!("{} `{s}` is invalid: valid is a number", self.name))?;
        self.check(v)
    }
}

/// A Real setting of `Config`'s field `$field`: (default, min, max, unit).
macro_rules! real {
    ($field:ident, $name:literal, ($default:expr, $min:expr, $max:expr, $unit:literal), $description:literal) => {
        Setting {
            name: $name,
            description: $description,
            kind: Kind::Real {
                default: $default,
                min: $min,
                max: $max,
                unit: $unit,
            },
            get: |c| c.$field,
            set: |c, v| c.$field = v,
        }
    };
}

/// A Boolean setting of `Config`'s field `$field`.
macro_rules! switch {
    ($field:ident, $name:literal, $default:expr, $description:literal) => {
        Setting {
            name: $name,
            description: $description,
            kind: Kind::Bool { default: $default },
            get: |c| f64::from(u8::from(c.$field)),
            set: |c, v| c.$field = v != 0.0,
        }
    };
}

#[rustfmt::skip]
mod rows {
    use super::{Kind, Setting};

    /// [`Config::rate_hz`](super::Config::rate_hz).
    pub const RATE: Setting = real!(rate_hz, "rate", (20.0, 0.5, 1000.0, "Hz"), "Control rate: one FMU step per tick (Hz)");
    /// [`Config::scan_timeout_s`](super::Config::scan_timeout_s).
    pub const SCAN_TIMEOUT: Setting = real!(scan_timeout_s, "scan_timeout", (0.5, 1e-3, 60.0, "s"), "Brake when no scan came for this long (s)");
    /// [`Config::odom_timeout_s`](super::Config::odom_timeout_s).
    pub const ODOM_TIMEOUT: Setting = real!(odom_timeout_s, "odom_timeout", (0.2, 1e-3, 60.0, "s"), "Brake when no odometry came for this long (s)");
    /// [`Config::any_goal_frame`](super::Config::any_goal_frame).
    pub const ANY_GOAL_FRAME: Setting = switch!(any_goal_frame, "any_goal_frame", false, "Accept goals in any frame (the node has no transforms: by default a goal's frame_id must be empty or the odometry's)");
    /// [`Config::markers`](super::Config::markers).
    pub const MARKERS: Setting = switch!(markers, "markers", true, "Publish the RViz markers (~/markers) and the escape path (~/plan)");
    /// [`Config::markers_rate_hz`](super::Config::markers_rate_hz).
    pub const MARKERS_RATE: Setting = real!(markers_rate_hz, "markers_rate", (5.0, 0.1, 50.0, "Hz"), "Rate of the markers and the escape path (Hz)");
}
pub use rows::{ANY_GOAL_FRAME, MARKERS, MARKERS_RATE, ODOM_TIMEOUT, RATE, SCAN_TIMEOUT};

/// Every setting, in the order the node declares them.
pub const ALL: [Setting; 6] = [
    RATE,
    SCAN_TIMEOUT,
    ODOM_TIMEOUT,
    ANY_GOAL_FRAME,
    MARKERS,
    MARKERS_RATE,
];

/// The setting named `name`.
pub fn by_name(name: &str) -> Option<&'static Setting> {
    ALL.iter().find(|s| s.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_default_is_valid_and_is_the_configs() {
        let c = Config::default();
        for s in ALL {
            assert_eq!(
                s.check(s.default_value()),
                Ok(s.default_value()),
                "{}",
                s.name
            );
            assert_eq!((s.get)(&c), s.default_value(), "{}", s.name);
        }
        assert_eq!(
            RATE.check(0.1),
            Err("rate 0.1 is invalid: valid range is [0.5, 1000] Hz".into())
        );
        assert!(SCAN_TIMEOUT.parse("0").is_err() && SCAN_TIMEOUT.parse("x").is_err());
        assert!(MARKERS.check(2.0).is_err() && MARKERS.check(1.0).is_ok());
        let mut c = Config::default();
        (ANY_GOAL_FRAME.set)(&mut c, 1.0);
        assert!(c.any_goal_frame);
    }
}
