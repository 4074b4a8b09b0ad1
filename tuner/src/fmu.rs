//! The packaged `KobukiNavigator.fmu` as a closed-loop controller, through the `fmi` crate's
//! importer, exactly as an importing tool drives it.
//!
//! [`FmuBackend`] unpacks the FMU once. Each thread that runs a simulation gets its own
//! instance, created on first use and reset (`fmi2Reset`) before every further run, so that
//! instances are never shared between threads.

use std::any::Any;
use std::cell::RefCell;
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiImport;

use crate::sim::{Control, Controller, Inputs, SimError};

/// Value references of the variables the closed loop uses.
#[derive(Clone, Debug)]
pub struct FmuRefs {
    /// odom.x, odom.y, odom.theta, goal.x, goal.y, goal.theta, then every lidar.range[i].
    pub inputs: Vec<u32>,
    /// wheel.left, wheel.right, cmd.v, cmd.omega, mid.x, mid.y, mid.theta, apf.force.x/y.
    pub outputs: Vec<u32>,
    /// status.code, filter.status.
    pub integers: [u32; 2],
}

impl FmuRefs {
    /// The references from a name → value-reference map for `beams` beams.
    pub fn new(vr: &HashMap<String, u32>, beams: usize) -> Result<Self, SimError> {
        let get = |n: &str| {
            vr.get(n)
                .copied()
                .ok_or_else(|| SimError::controller(format!("variable `{n}` missing from the FMU")))
        };
        let mut inputs = fmu::adapters::navigator::POSE_INPUTS
            .iter()
            .map(|n| get(n))
            .collect::<Result<Vec<_>, _>>()?;
        for k in 1..=beams {
            inputs.push(get(&format!("lidar.range[{k}]"))?);
        }
        let outputs = OUTPUTS
            .iter()
            .map(|n| get(n))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            inputs,
            outputs,
            integers: [get("status.code")?, get("filter.status")?],
        })
    }
}

/// The Real outputs the closed loop reads, in the order of [`control`].
pub const OUTPUTS: [&str; 9] = [
    "wheel.left",
    "wheel.right",
    "cmd.v",
    "cmd.omega",
    "mid.x",
    "mid.y",
    "mid.theta",
    "apf.force.x",
    "apf.force.y",
];

/// The control from the values of [`OUTPUTS`] and of `status.code`, `filter.status`.
pub fn control(o: &[f64], s: [i32; 2]) -> Control {
    Control {
        wheel_left_rad_s: o[0],
        wheel_right_rad_s: o[1],
        v_m_s: o[2],
        omega_rad_s: o[3],
        mid: (o[4], o[5], o[6]),
        force: (o[7], o[8]),
        status: s[0],
        filter_status: s[1],
    }
}

/// One control period through an FMU instance: set the inputs, `fmi2DoStep` from `t_s` by
/// `inputs.h_s`, read the outputs. `values` is scratch for the inputs, kept by the caller so
/// that a step allocates nothing.
pub fn fmu_step(
    inst: &mut InstanceCS,
    refs: &FmuRefs,
    t_s: f64,
    inputs: Inputs<'_>,
    values: &mut Vec<f64>,
) -> Result<Control, SimError> {
    let err = SimError::controller;
    let (o, g) = (inputs.odom, inputs.goal);
    values.clear();
    values.extend_from_slice(&[o.0, o.1, o.2, g.0, g.1, g.2]);
    values.extend_from_slice(inputs.ranges);
    inst.set_real(&refs.inputs, values).map_err(err)?;
    inst.do_step(t_s, inputs.h_s, true).map_err(err)?;
    let mut out = [0.0; OUTPUTS.len()];
    inst.get_real(&refs.outputs, &mut out).map_err(err)?;
    let mut s = [0, 0];
    inst.get_integer(&refs.integers, &mut s).map_err(err)?;
    Ok(control(&out, s))
}

/// An FMI 2.0 model description's variables: value references by name, the Boolean ones,
/// and the lidar's beam count (its `lidar.range[i]` inputs).
#[derive(Clone, Debug)]
pub struct Variables {
    /// Value references by variable name.
    pub vr: HashMap<String, u32>,
    /// The value references of the Boolean variables.
    pub booleans: HashSet<u32>,
    /// The number of `lidar.range[i]` inputs.
    pub beams: usize,
}

impl Variables {
    /// The variables of `import`'s model description.
    pub fn of(import: &Fmi2Import) -> Self {
        let vars = || import.model_description().get_model_variables();
        let vr: HashMap<String, u32> = vars()
            .map(|v| (v.name.clone(), v.value_reference))
            .collect();
        let booleans = vars()
            .filter(|v| matches!(v.elem, fmi::fmi2::schema::ScalarVariableElement::Boolean(_)))
            .map(|v| v.value_reference)
            .collect();
        let beams = vr.keys().filter(|k| k.starts_with("lidar.range[")).count();
        Self {
            vr,
            booleans,
            beams,
        }
    }
}

/// Sets parameters by name (Booleans as 0 or 1), enters and leaves initialisation at t = 0.
pub fn initialise(
    inst: &mut InstanceCS,
    vr: &HashMap<String, u32>,
    booleans: &HashSet<u32>,
    params: &[(String, f64)],
) -> Result<(), SimError> {
    let err = SimError::controller;
    Common::setup_experiment(inst, None, 0.0, None).map_err(err)?;
    set_parameters(vr, booleans, params, |r, v, boolean| {
        let set = if boolean {
            inst.set_boolean(&[r], &[i32::from(v != 0.0)])
        } else {
            inst.set_real(&[r], &[v])
        };
        set.map(|_| ()).map_err(|e| e.to_string())
    })?;
    Common::enter_initialization_mode(inst).map_err(err)?;
    Common::exit_initialization_mode(inst).map_err(err)?;
    Ok(())
}

/// Sets parameters by name through `set(value reference, value, is Boolean)`; an unknown
/// name or a refused value is an error naming the parameter. Both FMU backends use it.
pub(crate) fn set_parameters(
    vr: &HashMap<String, u32>,
    booleans: &HashSet<u32>,
    params: &[(String, f64)],
    mut set: impl FnMut(u32, f64, bool) -> Result<(), String>,
) -> Result<(), SimError> {
    for (n, v) in params {
        let r = *vr.get(n).ok_or_else(|| SimError::FmuParameter {
            name: n.clone(),
            message: "no such parameter".into(),
        })?;
        set(r, *v, booleans.contains(&r)).map_err(|e| SimError::FmuParameter {
            name: n.clone(),
            message: format!("setting it to {v}: {e}"),
        })?;
    }
    Ok(())
}

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// A new backend's id, which keys its instances in every thread.
pub(crate) fn next_id() -> u64 {
    NEXT_ID.fetch_add(1, Ordering::Relaxed)
}

thread_local! {
    /// This thread's instances of every FMU backend, by backend id.
    static INSTANCES: RefCell<HashMap<u64, Box<dyn Any>>> = RefCell::new(HashMap::new());
}

/// Runs `f` with this thread's instance of the backend `id`: made by `make` (given an
/// instance name) on the thread's first run, reset by `reset` before every later one.
/// Instances never leave the thread that made them.
pub(crate) fn with_thread_instance<I: 'static, R>(
    id: u64,
    make: impl FnOnce(&str) -> Result<I, SimError>,
    reset: impl FnOnce(&mut I) -> Result<(), SimError>,
    f: impl FnOnce(&mut I) -> Result<R, SimError>,
) -> Result<R, SimError> {
    INSTANCES.with(|cell| {
        let mut map = cell.borrow_mut();
        let inst = match map.entry(id) {
            std::collections::hash_map::Entry::Occupied(e) => {
                let inst = e
                    .into_mut()
                    .downcast_mut::<I>()
                    .expect("one backend id, one instance type");
                reset(inst)?;
                inst
            }
            std::collections::hash_map::Entry::Vacant(v) => {
                let name = format!("tuner-{}", rayon::current_thread_index().unwrap_or(0));
                v.insert(Box::new(make(&name)?))
                    .downcast_mut::<I>()
                    .expect("just inserted")
            }
        };
        f(inst)
    })
}

/// The unpacked FMU, shared by all threads; instances are per thread.
pub struct FmuBackend {
    import: Fmi2Import,
    vr: HashMap<String, u32>,
    booleans: HashSet<u32>,
    refs: FmuRefs,
    beams: usize,
    path: PathBuf,
    id: u64,
}

impl std::fmt::Debug for FmuBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FmuBackend")
            .field("path", &self.path)
            .field("beams", &self.beams)
            .finish()
    }
}

// SAFETY: the importer holds the parsed model description and the unpacked folder; it is
// only read after construction. Instances, which hold the raw FMI component pointers, never
// leave the thread that created them (they live in a thread-local map).
unsafe impl Sync for FmuBackend {}
// SAFETY: as above; moving the importer between threads moves no instance.
unsafe impl Send for FmuBackend {}

impl FmuBackend {
    /// Unpacks and parses the FMU at `path`.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let import: Fmi2Import = fmi::import::from_path(path)
            .map_err(|e| SimError::controller(format!("{}: {e}", path.display())))?;
        let Variables {
            vr,
            booleans,
            beams,
        } = Variables::of(&import);
        let refs = FmuRefs::new(&vr, beams)?;
        Ok(Self {
            import,
            vr,
            booleans,
            refs,
            beams,
            path: path.to_path_buf(),
            id: next_id(),
        })
    }

    /// The FMU's lidar beam count.
    pub fn beams(&self) -> usize {
        self.beams
    }

    /// Runs `f` with this thread's instance, reset and initialised with `params` (FMU names).
    pub fn with_controller<R>(
        &self,
        params: &[(String, f64)],
        f: impl FnOnce(&mut dyn Controller) -> Result<R, SimError>,
    ) -> Result<R, SimError> {
        with_thread_instance(
            self.id,
            |name| {
                self.import
                    .instantiate_cs(name, false, false)
                    .map_err(SimError::controller)
            },
            |inst: &mut InstanceCS| {
                Common::reset(inst)
                    .map(|_| ())
                    .map_err(SimError::controller)
            },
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

struct Stepper<'a> {
    inst: &'a mut InstanceCS,
    refs: &'a FmuRefs,
    time_s: f64,
    values: Vec<f64>,
}

impl Controller for Stepper<'_> {
    fn step(&mut self, inputs: Inputs<'_>) -> Result<Control, SimError> {
        let h_s = inputs.h_s;
        let c = fmu_step(self.inst, self.refs, self.time_s, inputs, &mut self.values)?;
        self.time_s += h_s;
        Ok(c)
    }
}
