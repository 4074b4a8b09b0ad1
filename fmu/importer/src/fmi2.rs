//! FMI 2.0: `KobukiNavigator.fmu` through the `fmi` crate's FMI 2.0 importer, with the scan
//! as one scalar input per beam (`lidar.range[1]` …).

use std::path::Path;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiImport;
use navigator::interface::{LIDAR_RANGE, POSE_INPUTS, beam_name};

use crate::{Control, Error, Inputs, Reads, Variables, set_parameters};

/// Unpacks and parses the FMI 2.0 FMU at `path`.
pub fn load(path: &Path) -> Result<Fmi2Import, Error> {
    fmi::import::from_path(path).map_err(|e| Error::Load {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// The variables of an FMI 2.0 model description; the beam count is the number of
/// `lidar.range[i]` inputs.
pub fn variables(import: &Fmi2Import) -> Variables {
    let vars = || import.model_description().get_model_variables();
    let vr: std::collections::HashMap<String, u32> = vars()
        .map(|v| (v.name.clone(), v.value_reference))
        .collect();
    let booleans = vars()
        .filter(|v| matches!(v.elem, fmi::fmi2::schema::ScalarVariableElement::Boolean(_)))
        .map(|v| v.value_reference)
        .collect();
    let prefix = format!("{}[", LIDAR_RANGE.name);
    let beams = vr.keys().filter(|k| k.starts_with(&prefix)).count();
    Variables {
        vr,
        booleans,
        beams,
    }
}

/// The value references one step sets and reads.
#[derive(Clone, Debug)]
pub struct Refs {
    /// The pose inputs, then every `lidar.range[i]`.
    inputs: Vec<u32>,
    reads: Reads,
}

impl Refs {
    /// The references of `vars`, or an error naming the first one missing.
    pub fn new(vars: &Variables) -> Result<Self, Error> {
        let mut inputs = POSE_INPUTS
            .iter()
            .map(|p| vars.get(p.name))
            .collect::<Result<Vec<_>, _>>()?;
        for k in 1..=vars.beams {
            inputs.push(vars.get(&beam_name(k))?);
        }
        Ok(Self {
            inputs,
            reads: Reads::of(vars)?,
        })
    }
}

/// Sets parameters by name (Booleans as 0 or 1), enters and leaves initialisation at t = 0.
pub fn initialise(
    inst: &mut InstanceCS,
    vars: &Variables,
    params: &[(String, f64)],
) -> Result<(), Error> {
    Common::setup_experiment(inst, None, 0.0, None).map_err(Error::fmi)?;
    set_parameters(vars, params, |r, v, boolean| {
        let set = if boolean {
            inst.set_boolean(&[r], &[i32::from(v != 0.0)])
        } else {
            inst.set_real(&[r], &[v])
        };
        set.map(|_| ()).map_err(|e| e.to_string())
    })?;
    Common::enter_initialization_mode(inst).map_err(Error::fmi)?;
    Common::exit_initialization_mode(inst).map_err(Error::fmi)?;
    Ok(())
}

/// One communication step: set the inputs, `fmi2DoStep` from `t_s` by `inputs.h_s`, read
/// the outputs. `values` is the caller's scratch for the inputs, so that a step allocates
/// nothing.
pub fn step(
    inst: &mut InstanceCS,
    refs: &Refs,
    t_s: f64,
    inputs: Inputs<'_>,
    values: &mut Vec<f64>,
) -> Result<Control, Error> {
    values.clear();
    values.extend_from_slice(&inputs.poses());
    values.extend_from_slice(inputs.ranges);
    inst.set_real(&refs.inputs, values).map_err(Error::fmi)?;
    inst.do_step(t_s, inputs.h_s, true).map_err(Error::fmi)?;
    let mut reals = [0.0; 9];
    inst.get_real(&refs.reads.reals, &mut reals)
        .map_err(Error::fmi)?;
    let mut integers = [0; 2];
    inst.get_integer(&refs.reads.integers, &mut integers)
        .map_err(Error::fmi)?;
    Ok(Control::from_values(&reals, integers))
}
