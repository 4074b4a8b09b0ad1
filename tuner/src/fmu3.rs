//! The packaged FMI 3.0 `KobukiNavigator.fmu` (`target/fmu/fmi3/`) as a closed-loop
//! controller, through the `fmi` crate's FMI 3.0 importer: the same loop as
//! [`crate::fmu`], with the scan set as the one array variable `lidar.range`.

use std::path::{Path, PathBuf};

use fmi::fmi3::Common;
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::instance::InstanceCS;
use fmu_importer::{Variables, fmi3};

use crate::sim::{Control, Controller, Inputs, SimError};

/// The unpacked FMI 3.0 FMU, shared by all threads; instances are per thread.
pub struct Fmu3Backend {
    import: Fmi3Import,
    vars: Variables,
    refs: fmi3::Refs,
    path: PathBuf,
    id: u64,
}

impl std::fmt::Debug for Fmu3Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu3Backend")
            .field("path", &self.path)
            .field("beams", &self.vars.beams)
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
        let import = fmi3::load(path)?;
        let vars = fmi3::variables(&import)?;
        let refs = fmi3::Refs::new(&vars)?;
        Ok(Self {
            import,
            vars,
            refs,
            path: path.to_path_buf(),
            id: crate::fmu::next_id(),
        })
    }

    /// The FMU's lidar beam count (the dimension of `lidar.range`).
    pub fn beams(&self) -> usize {
        self.vars.beams
    }

    /// Runs `f` with this thread's instance, reset and initialised with `params` (FMU names).
    pub fn with_controller<R>(
        &self,
        params: &[(String, f64)],
        f: impl FnOnce(&mut dyn Controller) -> Result<R, SimError>,
    ) -> Result<R, SimError> {
        crate::fmu::with_thread_instance(
            self.id,
            |name| Ok(fmi3::instantiate(&self.import, name)?),
            |inst: &mut InstanceCS| inst.reset().map(|_| ()).map_err(SimError::controller),
            |inst| {
                fmi3::initialise(inst, &self.vars, params)?;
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
    refs: &'a fmi3::Refs,
    time_s: f64,
    values: Vec<f64>,
}

impl Controller for Stepper<'_> {
    fn step(&mut self, inputs: Inputs<'_>) -> Result<Control, SimError> {
        let h_s = inputs.h_s;
        let c = fmi3::step(self.inst, self.refs, self.time_s, inputs, &mut self.values)?;
        self.time_s += h_s;
        Ok(c)
    }
}
