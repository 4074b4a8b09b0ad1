//! The importer's side of `KobukiNavigator.fmu`, through the `fmi` crate, as a tool that
//! loads the FMU uses it: the variables by name ([`Variables`]), parameters set by name
//! ([`set_parameters`]), and one closed-loop step with reusable buffers ([`step`]), in FMI
//! 2.0 ([`Fmi2`]) and FMI 3.0 ([`Fmi3`]).
//!
//! The names and the order of what a step sets and reads come from the navigator's
//! interface table ([`navigator_interface::ports`]), the same table the FMU is built from.
//!
//! The `fmi` crate's `fmi-sys` runs bindgen, which needs libclang (Debian: `libclang-dev`).

pub mod fmi2;
pub mod fmi3;

pub use fmi2::Fmi2;
pub use fmi3::Fmi3;

use std::collections::{HashMap, HashSet};
use std::path::Path;

use navigator_interface::ports::POSE_INPUTS;

/// The six gains' FMU parameter names, as `gains.json` holds them.
pub use navigator_interface::params::GAINS;
pub use navigator_interface::ports::MODEL_IDENTIFIER;
pub use navigator_interface::ports::{Control, Inputs};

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

/// An FMU's variables: value references by name, the Boolean and Integer ones, and the
/// lidar's beam count.
#[derive(Clone, Debug, Default)]
pub struct Variables {
    /// Value references by variable name.
    pub vr: HashMap<String, u32>,
    /// The value references of the Boolean variables.
    pub booleans: HashSet<u32>,
    /// The value references of the Integer (FMI 3.0: Int32) variables.
    pub integers: HashSet<u32>,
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

    /// The type of the variable `vr`.
    pub fn kind(&self, vr: u32) -> Kind {
        if self.booleans.contains(&vr) {
            Kind::Boolean
        } else if self.integers.contains(&vr) {
            Kind::Integer
        } else {
            Kind::Real
        }
    }
}

/// The type of a parameter, as the FMU declares it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Real (FMI 3.0: Float64).
    Real,
    /// Integer (FMI 3.0: Int32): the value must be a whole number in the i32 range.
    Integer,
    /// Boolean: 0 is false, anything else true.
    Boolean,
}

/// `v` as an Integer parameter's value, or why it is none.
pub fn whole(v: f64) -> Result<i32, String> {
    if v.fract() == 0.0 && v >= f64::from(i32::MIN) && v <= f64::from(i32::MAX) {
        Ok(v as i32)
    } else {
        Err(format!(
            "{v} is no Integer: valid is a whole number in [{}, {}]",
            i32::MIN,
            i32::MAX
        ))
    }
}

/// Sets parameters by name through `set(value reference, value, type)`; an unknown name or
/// a refused value is an error naming the parameter.
pub fn set_parameters(
    vars: &Variables,
    params: &[(String, f64)],
    mut set: impl FnMut(u32, f64, Kind) -> Result<(), String>,
) -> Result<(), Error> {
    for (n, v) in params {
        let r = *vars.vr.get(n).ok_or_else(|| Error::Parameter {
            name: n.clone(),
            message: "no such parameter".into(),
        })?;
        set(r, *v, vars.kind(r)).map_err(|e| Error::Parameter {
            name: n.clone(),
            message: format!("setting it to {v}: {e}"),
        })?;
    }
    Ok(())
}

/// One FMI standard's calls, as a closed-loop step needs them: [`fmi2::Fmi2`] and
/// [`fmi3::Fmi3`].
pub trait Standard {
    /// The unpacked and parsed FMU.
    type Import;
    /// One Co-Simulation instance.
    type Instance;

    /// Unpacks and parses the FMU at `path`.
    fn load(path: &Path) -> Result<Self::Import, Error>;
    /// The FMU's variables.
    fn variables(import: &Self::Import) -> Result<Variables, Error>;
    /// The value references that set the scan, in beam order.
    fn scan_refs(vars: &Variables) -> Result<Vec<u32>, Error>;
    /// A Co-Simulation instance named `name`, the importer's logging on or off.
    fn instantiate(
        import: &Self::Import,
        name: &str,
        logging: bool,
    ) -> Result<Self::Instance, Error>;
    /// Back to the state after instantiation.
    fn reset(inst: &mut Self::Instance) -> Result<(), Error>;
    /// What comes before the parameters are set (FMI 2.0: the experiment from t = 0).
    fn before_parameters(inst: &mut Self::Instance) -> Result<(), Error>;
    /// Sets one parameter of type `kind` ([`Kind`]: Booleans 0 is false).
    fn set_parameter(inst: &mut Self::Instance, vr: u32, v: f64, kind: Kind) -> Result<(), String>;
    /// Enters and leaves initialisation at t = 0.
    fn initialisation(inst: &mut Self::Instance) -> Result<(), Error>;
    /// Sets Real inputs.
    fn set_reals(inst: &mut Self::Instance, vrs: &[u32], values: &[f64]) -> Result<(), Error>;
    /// One communication step from `t_s` by `h_s`.
    fn do_step(inst: &mut Self::Instance, t_s: f64, h_s: f64) -> Result<(), Error>;
    /// Reads Real outputs.
    fn get_reals(inst: &mut Self::Instance, vrs: &[u32], out: &mut [f64]) -> Result<(), Error>;
    /// Reads Integer outputs.
    fn get_integers(inst: &mut Self::Instance, vrs: &[u32], out: &mut [i32]) -> Result<(), Error>;
}

/// Unpacks and parses an FMU of either standard.
fn load_import<I: fmi::traits::FmiImport>(path: &Path) -> Result<I, Error> {
    fmi::import::from_path(path).map_err(|e| Error::Load {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// The value references one step sets and reads.
#[derive(Clone, Debug)]
pub struct Refs {
    /// The pose inputs, then the scan's.
    inputs: Vec<u32>,
    reads: Reads,
}

impl Refs {
    /// The references of `vars` in standard `S`, or an error naming the first one missing.
    pub fn new<S: Standard>(vars: &Variables) -> Result<Self, Error> {
        let mut inputs = POSE_INPUTS
            .iter()
            .map(|p| vars.get(p.name))
            .collect::<Result<Vec<_>, _>>()?;
        inputs.extend(S::scan_refs(vars)?);
        Ok(Self {
            inputs,
            reads: Reads::of(vars)?,
        })
    }
}

/// Sets parameters by name (Booleans as 0 or 1), then enters and leaves initialisation at
/// t = 0.
pub fn initialise<S: Standard>(
    inst: &mut S::Instance,
    vars: &Variables,
    params: &[(String, f64)],
) -> Result<(), Error> {
    S::before_parameters(inst)?;
    set_parameters(vars, params, |r, v, kind| {
        S::set_parameter(inst, r, v, kind)
    })?;
    S::initialisation(inst)
}

/// The beam geometry of an initialised instance: its beam count and its
/// `lidar.angle_min` and `lidar.angle_increment` (rad), as its parameters now hold them.
pub fn beams<S: Standard>(
    inst: &mut S::Instance,
    vars: &Variables,
) -> Result<navigator_interface::stepper::Beams, Error> {
    let vrs = [
        vars.get("lidar.angle_min")?,
        vars.get("lidar.angle_increment")?,
    ];
    let mut angles = [0.0; 2];
    S::get_reals(inst, &vrs, &mut angles)?;
    Ok(navigator_interface::stepper::Beams {
        count: vars.beams,
        angle_min_rad: angles[0],
        angle_increment_rad: angles[1],
    })
}

/// One communication step: set the inputs, step from `t_s` by `inputs.h_s`, read the
/// outputs. `values` is the caller's scratch for the inputs, so that a step allocates
/// nothing.
pub fn step<S: Standard>(
    inst: &mut S::Instance,
    refs: &Refs,
    t_s: f64,
    inputs: Inputs<'_>,
    values: &mut Vec<f64>,
) -> Result<Control, Error> {
    values.clear();
    values.extend_from_slice(&inputs.poses());
    values.extend_from_slice(inputs.ranges);
    S::set_reals(inst, &refs.inputs, values)?;
    S::do_step(inst, t_s, inputs.h_s)?;
    let mut reals = [0.0; 9];
    S::get_reals(inst, &refs.reads.reals, &mut reals)?;
    let mut integers = [0; 2];
    S::get_integers(inst, &refs.reads.integers, &mut integers)?;
    Ok(Control::from_values(&reals, integers))
}

/// The value references a closed-loop step reads: [`navigator_interface::ports::CONTROL_REALS`]
/// and [`navigator_interface::ports::CONTROL_INTEGERS`].
#[derive(Clone, Debug)]
struct Reads {
    reals: [u32; 9],
    integers: [u32; 2],
}

impl Reads {
    fn of(vars: &Variables) -> Result<Self, Error> {
        let get = |p: &navigator_interface::ports::Port| vars.get(p.name);
        let mut reals = [0; 9];
        for (r, p) in reals
            .iter_mut()
            .zip(&navigator_interface::ports::CONTROL_REALS)
        {
            *r = get(p)?;
        }
        let mut integers = [0; 2];
        for (r, p) in integers
            .iter_mut()
            .zip(&navigator_interface::ports::CONTROL_INTEGERS)
        {
            *r = get(p)?;
        }
        Ok(Self { reals, integers })
    }
}
