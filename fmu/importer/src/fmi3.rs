//! FMI 3.0: `KobukiNavigator.fmu` (the `fmi3/` twin) through the `fmi` crate's FMI 3.0
//! importer, with the scan as the one array variable `lidar.range`.

use std::path::Path;

use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::instance::InstanceCS;
use fmi::fmi3::schema::{AbstractVariableTrait, ArrayableVariableTrait};
use fmi::fmi3::{CoSimulation, Common, GetSet};
use fmi::traits::FmiImport;
use navigator::interface::{LIDAR_RANGE, POSE_INPUTS};

use crate::{Control, Error, Inputs, Reads, Variables, set_parameters};

/// Unpacks and parses the FMI 3.0 FMU at `path`.
pub fn load(path: &Path) -> Result<Fmi3Import, Error> {
    fmi::import::from_path(path).map_err(|e| Error::Load {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// The variables of an FMI 3.0 model description; the beam count is the dimension of
/// `lidar.range`.
pub fn variables(import: &Fmi3Import) -> Result<Variables, Error> {
    let vars = &import.model_description().model_variables;
    let vr = vars
        .iter_abstract()
        .map(|v| (v.name().to_string(), v.value_reference()))
        .collect();
    let booleans = vars.boolean().iter().map(|v| v.value_reference()).collect();
    let scan = vars
        .float64()
        .into_iter()
        .find(|v| v.name() == LIDAR_RANGE.name)
        .ok_or_else(|| Error::Missing(LIDAR_RANGE.name.into()))?;
    let beams = scan
        .dimensions()
        .first()
        .and_then(|d| d.as_fixed())
        .ok_or_else(|| Error::Fmi(format!("`{}` has no fixed dimension", LIDAR_RANGE.name)))?
        as usize;
    Ok(Variables {
        vr,
        booleans,
        beams,
    })
}

/// The value references one step sets and reads.
#[derive(Clone, Debug)]
pub struct Refs {
    /// The pose inputs, then the scan array.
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
        inputs.push(vars.get(LIDAR_RANGE.name)?);
        Ok(Self {
            inputs,
            reads: Reads::of(vars)?,
        })
    }
}

/// Instantiates a Co-Simulation instance named `name`, without logging or event mode.
pub fn instantiate(import: &Fmi3Import, name: &str) -> Result<InstanceCS, Error> {
    fmi::fmi3::Fmi3Model::instantiate_cs(import, name, false, false, false, false, &[])
        .map_err(Error::fmi)
}

/// Sets parameters by name (Booleans as 0 or 1), enters and leaves initialisation at t = 0.
pub fn initialise(
    inst: &mut InstanceCS,
    vars: &Variables,
    params: &[(String, f64)],
) -> Result<(), Error> {
    set_parameters(vars, params, |r, v, boolean| {
        let set = if boolean {
            inst.set_boolean(&[r], &[v != 0.0])
        } else {
            inst.set_float64(&[r], &[v])
        };
        set.map(|_| ()).map_err(|e| e.to_string())
    })?;
    inst.enter_initialization_mode(None, 0.0, None)
        .map_err(Error::fmi)?;
    inst.exit_initialization_mode().map_err(Error::fmi)?;
    Ok(())
}

/// One communication step: set the inputs (the scan as one array), `fmi3DoStep` from `t_s`
/// by `inputs.h_s`, read the outputs. `values` is the caller's scratch for the inputs.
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
    inst.set_float64(&refs.inputs, values).map_err(Error::fmi)?;
    let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
    inst.do_step(
        t_s,
        inputs.h_s,
        true,
        &mut event,
        &mut terminate,
        &mut early,
        &mut last,
    )
    .map_err(Error::fmi)?;
    let mut reals = [0.0; 9];
    inst.get_float64(&refs.reads.reals, &mut reals)
        .map_err(Error::fmi)?;
    let mut integers = [0; 2];
    inst.get_int32(&refs.reads.integers, &mut integers)
        .map_err(Error::fmi)?;
    Ok(Control::from_values(&reals, integers))
}
