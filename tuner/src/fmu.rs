//! The packaged `KobukiNavigator.fmu` as a closed-loop controller, through the `fmi` crate's
//! importer, exactly as an importing tool drives it.
//!
//! [`FmuBackend`] unpacks the FMU once. Each thread that runs a simulation gets its own
//! instance, created on first use and reset (`fmi2Reset`) before every further run, so that
//! instances are never shared between threads. The importer's side of a step is
//! [`fmu_importer`]'s.

use std::any::Any;
use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{Common, InstanceCS};
use fmu_importer::{Variables, fmi2};

use crate::sim::{Control, Controller, Inputs, SimError};

impl From<fmu_importer::Error> for SimError {
    fn from(e: fmu_importer::Error) -> Self {
        match e {
            fmu_importer::Error::Parameter { name, message } => {
                SimError::FmuParameter { name, message }
            }
            e => SimError::controller(e),
        }
    }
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
    vars: Variables,
    refs: fmi2::Refs,
    path: PathBuf,
    id: u64,
}

impl std::fmt::Debug for FmuBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FmuBackend")
            .field("path", &self.path)
            .field("beams", &self.vars.beams)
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
        let import = fmi2::load(path)?;
        let vars = fmi2::variables(&import);
        let refs = fmi2::Refs::new(&vars)?;
        Ok(Self {
            import,
            vars,
            refs,
            path: path.to_path_buf(),
            id: next_id(),
        })
    }

    /// The FMU's lidar beam count.
    pub fn beams(&self) -> usize {
        self.vars.beams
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
                fmi2::initialise(inst, &self.vars, params)?;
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
    refs: &'a fmi2::Refs,
    time_s: f64,
    values: Vec<f64>,
}

impl Controller for Stepper<'_> {
    fn step(&mut self, inputs: Inputs<'_>) -> Result<Control, SimError> {
        let h_s = inputs.h_s;
        let c = fmi2::step(self.inst, self.refs, self.time_s, inputs, &mut self.values)?;
        self.time_s += h_s;
        Ok(c)
    }
}
