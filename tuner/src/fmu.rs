//! The packaged `KobukiNavigator.fmu` as a closed-loop controller, through the `fmi` crate's
//! importer, exactly as an importing tool drives it: the FMI 2.0 FMU ([`FmuBackend`]) or its
//! FMI 3.0 twin in `fmi3/` ([`Fmu3Backend`], the scan as one array variable).
//!
//! A backend unpacks the FMU once. Each thread that runs a simulation gets its own instance,
//! created on first use and reset before every further run, so that instances are never
//! shared between threads. The importer's side of a step is [`fmu_importer`]'s.

use std::any::Any;
use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use fmu_importer::{Fmi2, Fmi3, Refs, Standard, Variables};

use crate::sim::{Beams, Control, Inputs, SimError, Stepper};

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
fn next_id() -> u64 {
    NEXT_ID.fetch_add(1, Ordering::Relaxed)
}

thread_local! {
    /// This thread's instances of every FMU backend, by backend id.
    static INSTANCES: RefCell<HashMap<u64, Box<dyn Any>>> = RefCell::new(HashMap::new());
}

/// Runs `f` with this thread's instance of the backend `id`: made by `make` (given an
/// instance name) on the thread's first run, reset by `reset` before every later one.
/// Instances never leave the thread that made them.
fn with_thread_instance<I: 'static, R>(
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

/// The unpacked FMU of standard `S`, shared by all threads; instances are per thread.
pub struct ImportBackend<S: Standard> {
    import: S::Import,
    vars: Variables,
    refs: Refs,
    path: PathBuf,
    id: u64,
}

/// The FMI 2.0 FMU.
pub type FmuBackend = ImportBackend<Fmi2>;
/// The FMI 3.0 FMU.
pub type Fmu3Backend = ImportBackend<Fmi3>;

impl<S: Standard> std::fmt::Debug for ImportBackend<S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ImportBackend")
            .field("path", &self.path)
            .field("beams", &self.vars.beams)
            .finish()
    }
}

// SAFETY: the importer holds the parsed model description and the unpacked folder; it is
// only read after construction. Instances, which hold the raw FMI instance pointers, never
// leave the thread that created them (they live in a thread-local map).
unsafe impl<S: Standard> Sync for ImportBackend<S> {}
// SAFETY: as above; moving the importer between threads moves no instance.
unsafe impl<S: Standard> Send for ImportBackend<S> {}

impl<S: Standard> ImportBackend<S>
where
    S::Instance: 'static,
{
    /// Unpacks and parses the FMU at `path`.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let import = S::load(path)?;
        let vars = S::variables(&import)?;
        let refs = Refs::new::<S>(&vars)?;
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
        f: impl FnOnce(&mut dyn Stepper) -> Result<R, SimError>,
    ) -> Result<R, SimError> {
        with_thread_instance(
            self.id,
            |name| Ok(S::instantiate(&self.import, name, false)?),
            |inst: &mut S::Instance| Ok(S::reset(inst)?),
            |inst| {
                fmu_importer::initialise::<S>(inst, &self.vars, params)?;
                let beams = fmu_importer::beams::<S>(inst, &self.vars)?;
                let mut ctl = Instance::<S> {
                    inst,
                    backend: self,
                    params,
                    beams,
                    values: Vec::new(),
                };
                f(&mut ctl)
            },
        )
    }
}

/// This thread's instance of a backend, initialised with `params`.
struct Instance<'a, S: Standard> {
    inst: &'a mut S::Instance,
    backend: &'a ImportBackend<S>,
    params: &'a [(String, f64)],
    beams: Beams,
    values: Vec<f64>,
}

impl<S: Standard> Stepper for Instance<'_, S> {
    fn beams(&self) -> Beams {
        self.beams
    }

    fn step(&mut self, t_s: f64, inputs: Inputs<'_>) -> Result<Control, String> {
        fmu_importer::step::<S>(self.inst, &self.backend.refs, t_s, inputs, &mut self.values)
            .map_err(|e| e.to_string())
    }

    fn reset(&mut self) -> Result<(), String> {
        S::reset(self.inst).map_err(|e| e.to_string())?;
        fmu_importer::initialise::<S>(self.inst, &self.backend.vars, self.params)
            .map_err(|e| e.to_string())
    }
}
