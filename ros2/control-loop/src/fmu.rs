//! The packaged `KobukiNavigator.fmu` (FMI 2.0) as a [`Stepper`], through the `fmi`
//! crate's importer, as the tests and the node load it.
//!
//! A parameter the FMU refuses is answered with the FMU's own message when the process's
//! logger hands the FMU's errors to [`keep_fmu_error`].

use std::cell::RefCell;
use std::path::Path;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{Common, InstanceCS};
use fmu_importer::{Fmi2, Refs, Standard as _, Variables};

use crate::control::{Step, Stepper, View};
use crate::resample::Beams;

thread_local! {
    static LAST_FMU_ERROR: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Keeps `text`, an error the FMU logged on this thread, for [`take_fmu_error`].
pub fn keep_fmu_error(text: String) {
    LAST_FMU_ERROR.with(|e| *e.borrow_mut() = Some(text));
}

/// The FMU's newest error message on this thread since the last call, if the logger hands
/// them to [`keep_fmu_error`].
pub fn take_fmu_error() -> Option<String> {
    LAST_FMU_ERROR.with(|e| e.borrow_mut().take())
}

/// The value references a [`View`] is read from.
#[derive(Clone, Debug)]
struct ViewRefs {
    /// attractive x, y, repulsive x, y, total x, y.
    forces: [u32; 6],
    /// `obstacle.clusters`, `plan.points`.
    counts: [u32; 2],
    obstacle_x: Vec<u32>,
    obstacle_y: Vec<u32>,
    plan_x: Vec<u32>,
    plan_y: Vec<u32>,
}

impl ViewRefs {
    fn of(vars: &Variables) -> Result<Self, fmu_importer::Error> {
        use navigator_interface::ports as i;
        let one = |p: &i::Port| vars.get(p.name);
        let array = |p: &i::Port, n: usize| {
            (1..=n)
                .map(|k| vars.get(&format!("{}[{k}]", p.name)))
                .collect::<Result<Vec<_>, _>>()
        };
        Ok(Self {
            forces: [
                one(&i::APF_ATTRACTIVE_X)?,
                one(&i::APF_ATTRACTIVE_Y)?,
                one(&i::APF_REPULSIVE_X)?,
                one(&i::APF_REPULSIVE_Y)?,
                one(&i::APF_FORCE_X)?,
                one(&i::APF_FORCE_Y)?,
            ],
            counts: [one(&i::OBSTACLE_CLUSTERS)?, one(&i::PLAN_POINTS)?],
            obstacle_x: array(&i::OBSTACLE_X, i::OBSTACLES_OUT)?,
            obstacle_y: array(&i::OBSTACLE_Y, i::OBSTACLES_OUT)?,
            plan_x: array(&i::PLAN_X, i::PLAN_OUT)?,
            plan_y: array(&i::PLAN_Y, i::PLAN_OUT)?,
        })
    }
}

/// The packaged FMU through the `fmi` crate's importer, as the tests load it.
pub struct FmuNavigator {
    // Field order: the instance is dropped (fmi2FreeInstance) before the import unloads the
    // library.
    inst: InstanceCS,
    _import: Fmi2Import,
    vars: Variables,
    refs: Refs,
    /// `None` for an FMU without the view's outputs (an older interface).
    view_refs: Option<ViewRefs>,
    params: Vec<(String, f64)>,
    beams: Beams,
    /// Scratch for the inputs of a step.
    values: Vec<f64>,
}

impl FmuNavigator {
    /// Loads `path`, instantiates it as `instance`, sets `params` (FMU names; Booleans as 0
    /// or 1) and initialises it. Every refused parameter is an error naming it.
    pub fn load(path: &Path, instance: &str, params: Vec<(String, f64)>) -> anyhow::Result<Self> {
        let import = Fmi2::load(path)?;
        let vars = Fmi2::variables(&import)?;
        let count = vars.beams;
        if count == 0 {
            anyhow::bail!(
                "{}: no lidar.range[i] inputs: not a KobukiNavigator FMU",
                path.display()
            );
        }
        let refs = Refs::new::<Fmi2>(&vars)?;
        let mut inst = Fmi2::instantiate(&import, instance, true)
            .map_err(|e| anyhow::anyhow!("{}: instantiating: {e}", path.display()))?;
        fmu_importer::initialise::<Fmi2>(&mut inst, &vars, &params)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        let beams = fmu_importer::beams::<Fmi2>(&mut inst, &vars)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        Ok(Self {
            inst,
            _import: import,
            view_refs: ViewRefs::of(&vars).ok(),
            vars,
            refs,
            params,
            beams,
            values: Vec::new(),
        })
    }
}

impl Stepper for FmuNavigator {
    fn beams(&self) -> Beams {
        self.beams
    }

    fn step(&mut self, t_s: f64, inputs: fmu_importer::Inputs<'_>) -> Result<Step, String> {
        fmu_importer::step::<Fmi2>(&mut self.inst, &self.refs, t_s, inputs, &mut self.values)
            .map_err(|e| e.to_string())
    }

    fn reset(&mut self) -> Result<(), String> {
        Common::reset(&mut self.inst).map_err(|e| format!("fmi2Reset: {e}"))?;
        fmu_importer::initialise::<Fmi2>(&mut self.inst, &self.vars, &self.params)
            .map_err(|e| e.to_string())
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), String> {
        let vr = self.vars.get(name).map_err(|e| e.to_string())?;
        let kind = self.vars.kind(vr);
        take_fmu_error();
        Fmi2::set_parameter(&mut self.inst, vr, value, kind)
            .map_err(|e| take_fmu_error().unwrap_or_else(|| format!("`{name}` = {value}: {e}")))?;
        self.params.retain(|(n, _)| n != name);
        self.params.push((name.to_string(), value));
        Ok(())
    }

    fn view(&mut self) -> Result<Option<View>, String> {
        let Some(r) = &self.view_refs else {
            return Ok(None);
        };
        let e = |e: fmu_importer::Error| e.to_string();
        let mut f = [0.0; 6];
        Fmi2::get_reals(&mut self.inst, &r.forces, &mut f).map_err(e)?;
        let mut counts = [0; 2];
        Fmi2::get_integers(&mut self.inst, &r.counts, &mut counts).map_err(e)?;
        let mut points = |xs: &[u32], ys: &[u32], n: i32| -> Result<Vec<(f64, f64)>, String> {
            let n = (n.max(0) as usize).min(xs.len());
            let (mut x, mut y) = (vec![0.0; n], vec![0.0; n]);
            Fmi2::get_reals(&mut self.inst, &xs[..n], &mut x).map_err(e)?;
            Fmi2::get_reals(&mut self.inst, &ys[..n], &mut y).map_err(e)?;
            Ok(x.into_iter().zip(y).collect())
        };
        let obstacles = points(&r.obstacle_x, &r.obstacle_y, counts[0])?;
        let plan = points(&r.plan_x, &r.plan_y, counts[1])?;
        Ok(Some(View {
            attractive: (f[0], f[1]),
            repulsive: (f[2], f[3]),
            total: (f[4], f[5]),
            obstacles,
            plan,
        }))
    }
}
