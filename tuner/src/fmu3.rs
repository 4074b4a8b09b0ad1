//! The packaged FMI 3.0 `KobukiNavigator.fmu` (`target/fmu/fmi3/`) as a closed-loop
//! controller, through the `fmi` crate's FMI 3.0 importer: the same loop as
//! [`crate::fmu`], with the scan set as the one array variable `lidar.range`.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::instance::InstanceCS;
use fmi::fmi3::schema::{AbstractVariableTrait, ArrayableVariableTrait};
use fmi::fmi3::{CoSimulation, Common, GetSet};
use fmi::traits::FmiImport;

use crate::sim::{Control, Controller, Inputs, SimError};

/// Value references of the variables the closed loop uses.
#[derive(Clone, Debug)]
struct Refs {
    /// odom.x, odom.y, odom.theta, goal.x, goal.y, goal.theta, lidar.range (one array).
    inputs: Vec<u32>,
    /// wheel.left, wheel.right, cmd.v, cmd.omega, mid.x, mid.y, mid.theta, apf.force.x/y.
    outputs: Vec<u32>,
    /// status.code, filter.status.
    integers: [u32; 2],
}

/// The unpacked FMI 3.0 FMU, shared by all threads; instances are per thread.
pub struct Fmu3Backend {
    import: Fmi3Import,
    vr: HashMap<String, u32>,
    booleans: HashSet<u32>,
    refs: Refs,
    beams: usize,
    path: PathBuf,
    id: u64,
}

impl std::fmt::Debug for Fmu3Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu3Backend")
            .field("path", &self.path)
            .field("beams", &self.beams)
            .finish()
    }
}

// SAFETY: the importer holds the parsed model description and the unpacked folder; it is
// only read after construction. Instances, which hold the raw FMI instance pointers, never
// leave the thread that created them (they live in a thread-local map).
unsafe impl Sync for Fmu3Backend {}
// SAFETY: as above; moving the importer between threads moves no instance.
unsafe impl Send for Fmu3Backend {}

impl Fmu3Backend {
    /// Unpacks and parses the FMI 3.0 FMU at `path`.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let import: Fmi3Import = fmi::import::from_path(path)
            .map_err(|e| SimError::controller(format!("{}: {e}", path.display())))?;
        let vars = &import.model_description().model_variables;
        let vr: HashMap<String, u32> = vars
            .iter_abstract()
            .map(|v| (v.name().to_string(), v.value_reference()))
            .collect();
        let booleans = vars.boolean().iter().map(|v| v.value_reference()).collect();
        let get = |n: &str| {
            vr.get(n)
                .copied()
                .ok_or_else(|| SimError::controller(format!("variable `{n}` missing from the FMU")))
        };
        let scan = vars
            .float64()
            .into_iter()
            .find(|v| v.name() == "lidar.range")
            .ok_or_else(|| SimError::controller("variable `lidar.range` missing from the FMU"))?;
        let beams = scan
            .dimensions()
            .first()
            .and_then(|d| d.as_fixed())
            .ok_or_else(|| SimError::controller("`lidar.range` has no fixed dimension"))?
            as usize;
        let mut inputs = fmu::adapters::navigator::POSE_INPUTS
            .iter()
            .map(|n| get(n))
            .collect::<Result<Vec<_>, _>>()?;
        inputs.push(get("lidar.range")?);
        let outputs = crate::fmu::OUTPUTS
            .iter()
            .map(|n| get(n))
            .collect::<Result<Vec<_>, _>>()?;
        let refs = Refs {
            inputs,
            outputs,
            integers: [get("status.code")?, get("filter.status")?],
        };
        Ok(Self {
            import,
            vr,
            booleans,
            refs,
            beams,
            path: path.to_path_buf(),
            id: crate::fmu::next_id(),
        })
    }

    /// The FMU's lidar beam count (the dimension of `lidar.range`).
    pub fn beams(&self) -> usize {
        self.beams
    }

    /// Runs `f` with this thread's instance, reset and initialised with `params` (FMU names).
    pub fn with_controller<R>(
        &self,
        params: &[(String, f64)],
        f: impl FnOnce(&mut dyn Controller) -> Result<R, SimError>,
    ) -> Result<R, SimError> {
        crate::fmu::with_thread_instance(
            self.id,
            |name| {
                fmi::fmi3::Fmi3Model::instantiate_cs(
                    &self.import,
                    name,
                    false,
                    false,
                    false,
                    false,
                    &[],
                )
                .map_err(SimError::controller)
            },
            |inst: &mut InstanceCS| inst.reset().map(|_| ()).map_err(SimError::controller),
            |inst| {
                initialise(inst, &self.vr, &self.booleans, params)?;
                let mut ctl = Stepper {
                    inst,
                    refs: &self.refs,
                    time_s: 0.0,
                    values: Vec::new(),
                };
                f(&mut ctl)
            },
        )
    }
}

/// Sets parameters by name (Booleans as 0 or 1), enters and leaves initialisation at t = 0.
fn initialise(
    inst: &mut InstanceCS,
    vr: &HashMap<String, u32>,
    booleans: &HashSet<u32>,
    params: &[(String, f64)],
) -> Result<(), SimError> {
    let err = SimError::controller;
    crate::fmu::set_parameters(vr, booleans, params, |r, v, boolean| {
        let set = if boolean {
            inst.set_boolean(&[r], &[v != 0.0])
        } else {
            inst.set_float64(&[r], &[v])
        };
        set.map(|_| ()).map_err(|e| e.to_string())
    })?;
    inst.enter_initialization_mode(None, 0.0, None)
        .map_err(err)?;
    inst.exit_initialization_mode().map_err(err)?;
    Ok(())
}

struct Stepper<'a> {
    inst: &'a mut InstanceCS,
    refs: &'a Refs,
    time_s: f64,
    values: Vec<f64>,
}

impl Controller for Stepper<'_> {
    fn step(&mut self, inputs: Inputs<'_>) -> Result<Control, SimError> {
        let err = SimError::controller;
        let (o, g) = (inputs.odom, inputs.goal);
        self.values.clear();
        self.values
            .extend_from_slice(&[o.0, o.1, o.2, g.0, g.1, g.2]);
        self.values.extend_from_slice(inputs.ranges);
        let inst = &mut *self.inst;
        inst.set_float64(&self.refs.inputs, &self.values)
            .map_err(err)?;
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
        inst.do_step(
            self.time_s,
            inputs.h_s,
            true,
            &mut event,
            &mut terminate,
            &mut early,
            &mut last,
        )
        .map_err(err)?;
        self.time_s += inputs.h_s;
        let mut out = [0.0; crate::fmu::OUTPUTS.len()];
        inst.get_float64(&self.refs.outputs, &mut out)
            .map_err(err)?;
        let mut s = [0, 0];
        inst.get_int32(&self.refs.integers, &mut s).map_err(err)?;
        Ok(crate::fmu::control(&out, s))
    }
}
