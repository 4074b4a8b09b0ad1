//! The importer's side of `KobukiNavigator.fmu`, through the `fmi` crate, as a tool that
//! loads the FMU uses it: the variables by name ([`Variables`]), parameters set by name
//! ([`set_parameters`]), and one closed-loop step with reusable buffers, in FMI 2.0
//! ([`fmi2`]) and FMI 3.0 ([`fmi3`]).
//!
//! The names and the order of what a step sets and reads come from the navigator's
//! interface table ([`navigator::interface`]), the same table the FMU is built from.
//!
//! The `fmi` crate's `fmi-sys` runs bindgen, which needs libclang (Debian: `libclang-dev`).

pub mod fmi2;
pub mod fmi3;

use std::collections::{HashMap, HashSet};

pub use navigator::interface::{Control, Inputs};
/// The six gains' FMU parameter names, as `gains.json` holds them.
pub use navigator::params::GAINS;

/// What can go wrong between an importer and the FMU. Each message names the variable or
/// the file.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The FMU could not be unpacked or parsed.
    #[error("{path}: {message}")]
    Load {
        /// The FMU's path.
        path: String,
        /// Why.
        message: String,
    },
    /// A variable the navigator interface has is missing from the FMU.
    #[error("variable `{0}` missing from the FMU")]
    Missing(String),
    /// A parameter the FMU does not have or refuses.
    #[error("the FMU's parameter `{name}`: {message}")]
    Parameter {
        /// The parameter.
        name: String,
        /// Why.
        message: String,
    },
    /// An FMI call failed.
    #[error("{0}")]
    Fmi(String),
}

impl Error {
    /// An FMI call's failure.
    pub fn fmi(e: impl std::fmt::Display) -> Self {
        Error::Fmi(e.to_string())
    }
}

/// An FMU's variables: value references by name, the Boolean ones, and the lidar's beam
/// count.
#[derive(Clone, Debug, Default)]
pub struct Variables {
    /// Value references by variable name.
    pub vr: HashMap<String, u32>,
    /// The value references of the Boolean variables.
    pub booleans: HashSet<u32>,
    /// The number of lidar beams.
    pub beams: usize,
}

impl Variables {
    /// The value reference of `name`, or an error naming it.
    pub fn get(&self, name: &str) -> Result<u32, Error> {
        self.vr
            .get(name)
            .copied()
            .ok_or_else(|| Error::Missing(name.to_string()))
    }
}

/// Sets parameters by name through `set(value reference, value, is Boolean)`; an unknown
/// name or a refused value is an error naming the parameter.
pub fn set_parameters(
    vars: &Variables,
    params: &[(String, f64)],
    mut set: impl FnMut(u32, f64, bool) -> Result<(), String>,
) -> Result<(), Error> {
    for (n, v) in params {
        let r = *vars.vr.get(n).ok_or_else(|| Error::Parameter {
            name: n.clone(),
            message: "no such parameter".into(),
        })?;
        set(r, *v, vars.booleans.contains(&r)).map_err(|e| Error::Parameter {
            name: n.clone(),
            message: format!("setting it to {v}: {e}"),
        })?;
    }
    Ok(())
}

/// The value references a closed-loop step reads: [`navigator::interface::CONTROL_REALS`]
/// and [`navigator::interface::CONTROL_INTEGERS`].
#[derive(Clone, Debug)]
struct Reads {
    reals: [u32; 9],
    integers: [u32; 2],
}

impl Reads {
    fn of(vars: &Variables) -> Result<Self, Error> {
        let get = |p: &navigator::interface::Port| vars.get(p.name);
        let mut reals = [0; 9];
        for (r, p) in reals.iter_mut().zip(&navigator::interface::CONTROL_REALS) {
            *r = get(p)?;
        }
        let mut integers = [0; 2];
        for (r, p) in integers
            .iter_mut()
            .zip(&navigator::interface::CONTROL_INTEGERS)
        {
            *r = get(p)?;
        }
        Ok(Self { reals, integers })
    }
}
