//! Helpers shared by the tests of the packaged `KobukiNavigator.fmu`.
//!
//! The tests load the artifact a user gets, `target/fmu/KobukiNavigator.fmu` (or the path in
//! `KOBUKI_NAVIGATOR_FMU`), through the `fmi` crate's importer; `fmu_packager::packaged`
//! packages it from this checkout once per test process.

use std::path::PathBuf;
use std::sync::{Mutex, Once};

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};

use fmi::traits::FmiImport;

/// Where the packaged FMU is.
pub fn fmu_path() -> PathBuf {
    if let Ok(p) = std::env::var("KOBUKI_NAVIGATOR_FMU") {
        return p.into();
    }
    fmu_packager::packaged::dir().join("KobukiNavigator.fmu")
}

/// The FMU, unpacked and parsed, with its variables by name.
pub struct Fmu {
    /// The importer.
    pub import: Fmi2Import,
    /// The variables: value references by name, the Boolean ones, the beam count.
    pub vars: fmu_importer::Variables,
}

impl Fmu {
    /// Loads the packaged navigator FMU.
    pub fn load() -> Self {
        Self::load_path(&fmu_path())
    }

    /// Loads the packaged plant FMU, beside the navigator's.
    pub fn load_plant() -> Self {
        Self::load_path(&fmu_path().with_file_name("KobukiPlant.fmu"))
    }

    /// Loads an FMU from a path.
    pub fn load_path(path: &std::path::Path) -> Self {
        install_logger();
        let import: Fmi2Import =
            fmi::import::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let vars = <fmu_importer::Fmi2 as fmu_importer::Standard>::variables(&import)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        Self { import, vars }
    }

    /// The value reference of `name`; panics naming it when missing.
    pub fn r(&self, name: &str) -> u32 {
        self.vars.get(name).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The number of lidar beams.
    pub fn beams(&self) -> usize {
        self.vars.beams
    }

    /// A new Co-Simulation instance.
    pub fn instance(&self, name: &str) -> InstanceCS {
        self.import
            .instantiate_cs(name, false, true)
            .expect("instantiation succeeds")
    }

    /// A new instance, set up and initialised at t = 0 with `params` applied first.
    pub fn ready(&self, name: &str, params: &[(&str, f64)]) -> InstanceCS {
        let mut i = self.instance(name);
        Common::setup_experiment(&mut i, None, 0.0, None).unwrap();
        self.set(&mut i, params);
        Common::enter_initialization_mode(&mut i).unwrap();
        Common::exit_initialization_mode(&mut i).unwrap();
        i
    }

    /// Sets Real variables by name; panics on failure.
    pub fn set(&self, i: &mut InstanceCS, values: &[(&str, f64)]) {
        let vrs: Vec<u32> = values.iter().map(|(n, _)| self.r(n)).collect();
        let vals: Vec<f64> = values.iter().map(|(_, v)| *v).collect();
        i.set_real(&vrs, &vals)
            .unwrap_or_else(|e| panic!("set {values:?}: {e}"));
    }

    /// Gets one Real by name.
    pub fn get(&self, i: &mut InstanceCS, name: &str) -> f64 {
        let mut v = [0.0];
        i.get_real(&[self.r(name)], &mut v).unwrap();
        v[0]
    }

    /// Gets one Integer by name.
    pub fn get_int(&self, i: &mut InstanceCS, name: &str) -> i32 {
        let mut v = [0];
        i.get_integer(&[self.r(name)], &mut v).unwrap();
        v[0]
    }

    /// Gets one Boolean by name.
    pub fn get_bool(&self, i: &mut InstanceCS, name: &str) -> bool {
        let mut v = [0];
        i.get_boolean(&[self.r(name)], &mut v).unwrap();
        v[0] != 0
    }

    /// Sets all lidar ranges.
    pub fn set_scan(&self, i: &mut InstanceCS, ranges: &[f64]) {
        let vrs: Vec<u32> = (1..=ranges.len())
            .map(|k| self.r(&navigator::interface::beam_name(k)))
            .collect();
        i.set_real(&vrs, ranges).unwrap();
    }

    /// Value references of all Real outputs, in table order.
    pub fn real_outputs(&self) -> Vec<u32> {
        self.import
            .model_description()
            .get_model_variables()
            .filter(|v| {
                matches!(v.causality, fmi::fmi2::schema::Causality::Output)
                    && matches!(v.elem, fmi::fmi2::schema::ScalarVariableElement::Real(_))
            })
            .map(|v| v.value_reference)
            .collect()
    }

    /// Path of the unpacked shared library, for raw C calls.
    pub fn library_path(&self) -> PathBuf {
        self.import
            .archive_path()
            .join("binaries/linux64/KobukiNavigator.so")
    }
}

/// Steps an instance once from `t` by `h`.
pub fn step(
    i: &mut InstanceCS,
    t: f64,
    h: f64,
) -> Result<fmi::fmi2::Fmi2Res, fmi::fmi2::Fmi2Error> {
    i.do_step(t, h, true)
}

/// Every log record the FMU sent, as (level, message).
pub static LOG: Mutex<Vec<(log::Level, String)>> = Mutex::new(Vec::new());

struct Capture;

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        LOG.lock()
            .unwrap()
            .push((record.level(), record.args().to_string()));
    }
    fn flush(&self) {}
}

/// Routes the `fmi` crate's log records (the FMU's logger callback) into [`LOG`].
pub fn install_logger() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = log::set_logger(&Capture);
        log::set_max_level(log::LevelFilter::Trace);
    });
}

/// True when some log record at `level` contains every one of `parts`.
pub fn logged(level: log::Level, parts: &[&str]) -> bool {
    LOG.lock()
        .unwrap()
        .iter()
        .any(|(l, m)| *l == level && parts.iter().all(|p| m.contains(p)))
}

/// The packaged navigator FMU as a closed-loop controller: one instance, stepped through
/// the `fmi` crate exactly as an importer would (the tuner's FMU backend does the same).
pub struct FmuController<'a> {
    /// The importer the instance came from: it must outlive the instance.
    fmu: &'a Fmu,
    inst: InstanceCS,
    refs: fmu_importer::Refs,
    beams: tuner::sim::Beams,
    params: Vec<(String, f64)>,
    values: Vec<f64>,
}

impl<'a> FmuController<'a> {
    /// A ready instance with the given parameters (FMU names).
    pub fn new(fmu: &'a Fmu, params: &[(&str, f64)]) -> Self {
        let mut inst = fmu.ready("closed-loop", params);
        let refs =
            fmu_importer::Refs::new::<fmu_importer::Fmi2>(&fmu.vars).expect("every variable");
        let beams =
            fmu_importer::beams::<fmu_importer::Fmi2>(&mut inst, &fmu.vars).expect("the lidar's");
        Self {
            fmu,
            inst,
            refs,
            beams,
            params: params.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
            values: Vec::new(),
        }
    }

    /// The instance, for state snapshots.
    pub fn instance(&mut self) -> &mut InstanceCS {
        &mut self.inst
    }
}

impl tuner::Stepper for FmuController<'_> {
    fn beams(&self) -> tuner::sim::Beams {
        self.beams
    }

    fn step(&mut self, t_s: f64, inputs: tuner::Inputs<'_>) -> Result<tuner::Control, String> {
        fmu_importer::step::<fmu_importer::Fmi2>(
            &mut self.inst,
            &self.refs,
            t_s,
            inputs,
            &mut self.values,
        )
        .map_err(|e| e.to_string())
    }

    fn reset(&mut self) -> Result<(), String> {
        use fmu_importer::Standard as _;
        fmu_importer::Fmi2::reset(&mut self.inst).map_err(|e| e.to_string())?;
        fmu_importer::initialise::<fmu_importer::Fmi2>(&mut self.inst, &self.fmu.vars, &self.params)
            .map_err(|e| e.to_string())
    }
}
