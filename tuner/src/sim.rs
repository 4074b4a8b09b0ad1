//! The closed loop: navigator ↔ Kobuki plant ↔ simulated lidar, in a scenario's world.
//!
//! Time advances in control periods h (20 Hz by default). At each t = n·h: the lidar scans
//! if a scan is due (10 Hz, held between scans), the controller computes wheel speeds from
//! odometry, the goal and the held scan, the sample is recorded, and the run ends when the
//! true pose meets the success rule, on a collision, or at the time limit. Otherwise the
//! plant advances by h in its own sub-steps with those wheel speeds held, or, with a
//! latency of L periods, with the wheel speeds commanded L periods earlier (zero before).

use models::lidar::{Lidar, LidarSpec};
use models::plant::{Kobuki, KobukiParams};
use models::profile::{CommandDelay, Profile};
use models::raycast::RayCaster;
use models::scenario::Scenario;
use models::world::DistanceIndex;
use navigator::params::UnknownParameter;
use navigator::{Navigator, ParamError, Params, Status};

use navigator::interface;
pub use navigator::interface::{Control, Inputs};
pub use navigator::stepper::{Beams, Stepper, View};

/// The navigator library, in-process.
#[derive(Clone, Debug)]
pub struct InProcess {
    nav: Navigator,
    last: Option<navigator::StepOutput>,
}

/// The values of an array row of the navigator's interface after a step.
fn array_row(nav: &Navigator, out: &navigator::StepOutput, port: &interface::Port) -> Vec<f64> {
    match (port.kind, interface::read(port)) {
        (interface::Kind::RealArray(n), interface::Read::RealArray(fill)) => {
            let mut v = vec![0.0; n];
            fill(nav, out, &mut v);
            v
        }
        _ => unreachable!("{} is an array row", port.name),
    }
}

/// The value of an Integer row of the navigator's interface after a step.
fn integer_row(nav: &Navigator, out: &navigator::StepOutput, port: &interface::Port) -> i32 {
    match interface::read(port) {
        interface::Read::Integer(get) => get(nav, out),
        _ => unreachable!("{} is an Integer row", port.name),
    }
}

/// The view of a step through the FMU's own output rows, so that a recording shows what the
/// FMU would output.
fn view_of(nav: &Navigator, out: &navigator::StepOutput) -> View {
    let points = |xs: &interface::Port, ys: &interface::Port, count: usize| {
        let (x, y) = (array_row(nav, out, xs), array_row(nav, out, ys));
        x.into_iter().zip(y).take(count).collect()
    };
    let clusters = integer_row(nav, out, &interface::OBSTACLE_CLUSTERS).max(0) as usize;
    let plan = integer_row(nav, out, &interface::PLAN_POINTS).max(0) as usize;
    let (a, r) = (out.field.attractive, out.field.repulsive);
    let total = out.field.total();
    View {
        attractive: (a.x, a.y),
        repulsive: (r.x, r.y),
        total: (total.x, total.y),
        obstacles: points(
            &interface::OBSTACLE_X,
            &interface::OBSTACLE_Y,
            clusters.min(interface::OBSTACLES_OUT),
        ),
        plan: points(&interface::PLAN_X, &interface::PLAN_Y, plan),
    }
}

impl InProcess {
    /// A controller with validated parameters.
    pub fn new(params: Params) -> Result<Self, SimError> {
        Ok(Self {
            nav: Navigator::new(params)?,
            last: None,
        })
    }
}

impl InProcess {
    /// A navigator with `params` (FMU names; Booleans as 0 or 1) over the defaults, for the
    /// node's control loop. The beam count is the one whose beams cover the full turn at
    /// `lidar.angle_increment`. An unknown name or a refused value is an error naming it.
    pub fn from_names(params: &[(String, f64)]) -> Result<Self, String> {
        let beams = match params
            .iter()
            .rev()
            .find(|(n, _)| n == "lidar.angle_increment")
        {
            Some((_, inc)) if *inc > 0.0 && inc.is_finite() => {
                (std::f64::consts::TAU / inc).round().max(1.0) as usize
            }
            _ => navigator::params::DEFAULT_BEAMS,
        };
        let mut p = Params::with_beams(beams);
        for (name, v) in params {
            p.set_by_name(name, *v)
                .map_err(|e| format!("parameter `{name}`: {e}"))?;
        }
        Self::new(p).map_err(|e| e.to_string())
    }
}

/// The navigator in-process: the same steps as the FMU, without loading one.
impl Stepper for InProcess {
    fn beams(&self) -> Beams {
        let l = &self.nav.params().lidar;
        Beams {
            count: (std::f64::consts::TAU / l.angle_increment_rad)
                .round()
                .max(1.0) as usize,
            angle_min_rad: l.angle_min_rad,
            angle_increment_rad: l.angle_increment_rad,
        }
    }

    fn step(&mut self, _t_s: f64, inputs: Inputs<'_>) -> Result<Control, String> {
        let out = interface::step(&mut self.nav, &inputs);
        let control = interface::control(&self.nav, &out);
        self.last = Some(out);
        Ok(control)
    }

    fn reset(&mut self) -> Result<(), String> {
        self.nav.reset();
        self.last = None;
        Ok(())
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), String> {
        let mut p = *self.nav.params();
        p.set_by_name(name, value)
            .map_err(|e| format!("parameter `{name}`: {e}"))?;
        self.nav.set_params(p).map_err(|e| e.to_string())
    }

    fn view(&mut self) -> Result<Option<View>, String> {
        Ok(self.last.as_ref().map(|out| view_of(&self.nav, out)))
    }
}

/// What can stop a simulation.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A navigator parameter outside its range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A name that is no navigator parameter.
    #[error(transparent)]
    UnknownParameter(#[from] UnknownParameter),
    /// An error in a scenario's own parameters.
    #[error("scenario {scenario}: {source}")]
    InScenario {
        /// The scenario's name.
        scenario: String,
        /// What was wrong.
        source: Box<SimError>,
    },
    /// A backend name other than `in-process`, `fmu` and `fmu3`.
    #[error("--backend `{0}` is invalid: valid values are in-process, fmu, fmu3")]
    UnknownBackend(String),
    /// `--backend fmu` or `fmu3` in a build without the `fmu-backend` feature.
    #[error(
        "--backend fmu and --backend fmu3 need the tuner's `fmu-backend` cargo feature, which this build lacks; it builds the `fmi` importer, whose bindgen needs libclang (Debian: apt-get install libclang-dev). Run: cargo run --release -p tuner --features fmu-backend -- ..."
    )]
    FmuBackendMissing,
    /// A parameter the FMU does not have or refuses.
    #[error("the FMU's parameter `{name}`: {message}")]
    FmuParameter {
        /// The parameter.
        name: String,
        /// Why.
        message: String,
    },
    /// The controller failed (e.g. an FMU call returned an error).
    #[error("controller: {0}")]
    Controller(Box<dyn std::error::Error + Send + Sync>),
    /// What observed the run failed (e.g. writing its recording).
    #[error("{0}")]
    Observer(Box<dyn std::error::Error + Send + Sync>),
}

impl SimError {
    /// A controller failure from any error or message.
    pub fn controller(e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> Self {
        Self::Controller(e.into())
    }

    fn in_scenario(scenario: &str, e: impl Into<SimError>) -> Self {
        Self::InScenario {
            scenario: scenario.to_string(),
            source: Box::new(e.into()),
        }
    }
}

/// Plant and sensor settings of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    /// The Kobuki.
    pub plant: KobukiParams,
    /// The lidar.
    pub lidar: LidarSpec,
    /// The robot profile of scenarios that do not name one; it sets the latency between a
    /// command and the wheels too.
    pub profile: Profile,
    /// The run's seed: the profile's draws come from it.
    pub seed: u64,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            plant: KobukiParams::default(),
            lidar: LidarSpec::rplidar_a2(navigator::params::DEFAULT_BEAMS),
            profile: Profile::Ideal,
            seed: 1,
        }
    }
}

impl SimOptions {
    /// The settings of one run of `scenario`: its own profile, or [`SimOptions::profile`],
    /// with that profile's errors drawn from [`SimOptions::seed`]. The ideal profile leaves
    /// every setting as it is.
    pub fn for_run(&self, scenario: &Scenario) -> Self {
        let mut o = *self;
        let profile = self.profile_of(scenario);
        profile.apply(self.seed, &mut o.plant, &mut o.lidar);
        o.profile = profile;
        o
    }

    /// The profile a run of `scenario` has: its own, or [`SimOptions::profile`].
    fn profile_of(&self, scenario: &Scenario) -> Profile {
        scenario.profile.unwrap_or(self.profile)
    }

    /// What the navigator is told about the robot of a run of `scenario`, as a user
    /// configures it for theirs: `robot.latency`, the plant's latency, unless the scenario
    /// sets it. Applied after the gains and before the scenario's own parameters.
    pub fn navigator_params(&self, scenario: &Scenario) -> Vec<(String, f64)> {
        let periods = self.profile_of(scenario).latency_periods();
        let set = scenario.params.iter().any(|(n, _)| n == "robot.latency");
        if periods == 0 || set {
            return Vec::new();
        }
        vec![(
            "robot.latency".into(),
            periods as f64 * scenario.control_period_s,
        )]
    }
}

/// The navigator parameters for a scenario: the defaults for `beams` beams, then the
/// scenario's overrides, validated.
pub fn scenario_params(
    scenario: &Scenario,
    beams: usize,
    base: Option<Params>,
) -> Result<Params, SimError> {
    let mut p = base.unwrap_or_else(|| Params::with_beams(beams));
    for (name, value) in &scenario.params {
        p.set_by_name(name, *value)
            .map_err(|e| SimError::in_scenario(&scenario.name, e))?;
    }
    p.validate()
        .map_err(|e| SimError::in_scenario(&scenario.name, e))?;
    Ok(p)
}

/// One recorded control period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub t_s: f64,
    /// True pose (x, y (m), θ (rad)).
    pub pose: (f64, f64, f64),
    /// Odometry pose.
    pub odom: (f64, f64, f64),
    /// The controller's answer at this time.
    pub control: Control,
    /// Distance from the robot's edge to the nearest obstacle (m); negative: collision.
    pub clearance_m: f64,
}

/// How a run ended.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum End {
    /// The success rule was met.
    Reached,
    /// The robot touched an obstacle.
    Collision,
    /// The time limit passed with the navigator still driving or escaping.
    Timeout,
    /// The time limit passed after the navigator had reported arrival (`status.code` 1), with
    /// the true pose outside the success rule: it drives on odometry, and odometry drifted
    /// (or the rule is tighter than `goal.tolerance`).
    ArrivedOffGoal,
    /// The time limit passed after the navigator had reported the goal stuck or unreachable
    /// (`status.code` 2).
    GaveUp,
    /// The simulation diverged (a non-finite pose or command).
    Diverged,
}

impl End {
    /// The end in words, for the lines, summaries and captions that report it.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Reached => "reached",
            Self::Collision => "collision",
            Self::Timeout => "timeout",
            Self::ArrivedOffGoal => "arrived by odometry off the goal",
            Self::GaveUp => "gave up: stuck or unreachable",
            Self::Diverged => "diverged",
        }
    }

    /// How a run that met neither the success rule nor a collision ended, by the navigator's
    /// last `status.code`.
    fn at_time_limit(status: i32) -> Self {
        if status == Status::Arrived.code() {
            Self::ArrivedOffGoal
        } else if status == Status::Stuck.code() {
            Self::GaveUp
        } else {
            Self::Timeout
        }
    }
}

/// A whole run.
#[derive(Clone, Debug)]
pub struct Trajectory {
    /// Every control period, the last one included.
    pub samples: Vec<Sample>,
    /// How it ended.
    pub end: End,
}

/// Runs `controller` on `scenario` (module docs).
pub fn simulate(
    scenario: &Scenario,
    controller: &mut dyn Stepper,
    opts: &SimOptions,
) -> Result<Trajectory, SimError> {
    simulate_observed(scenario, controller, opts, &mut |_, _, _, _| Ok(()))
}

/// What [`simulate_observed`] calls after each control period: its sample, the ranges the
/// controller got (m), whether the lidar took them in this period (else they are held from
/// an earlier one), and the controller.
pub type Observer<'a> =
    dyn FnMut(&Sample, &[f64], bool, &mut dyn Stepper) -> Result<(), SimError> + 'a;

/// [`simulate`], calling `observe` after each control period with its sample, the ranges the
/// controller got (m), whether they are a new scan, and the controller; an error from it
/// stops the run.
pub fn simulate_observed(
    scenario: &Scenario,
    controller: &mut dyn Stepper,
    opts: &SimOptions,
    observe: &mut Observer<'_>,
) -> Result<Trajectory, SimError> {
    let opts = &opts.for_run(scenario);
    let caster = RayCaster::new(&scenario.world);
    let nearest = DistanceIndex::new(&scenario.world);
    let mut lidar = Lidar::new(opts.lidar);
    let mut robot = Kobuki::new(opts.plant, scenario.start);
    let h = scenario.control_period_s;
    let steps = (scenario.time_limit_s / h).round() as usize;
    let mut samples = Vec::with_capacity(steps + 1);
    let radius = opts.plant.radius_m;
    let mut end = End::Timeout;
    let mut delay = CommandDelay::new(opts.profile.latency_periods());
    // The communication point of each step: the sum of the steps so far, as an FMU keeps
    // its time.
    let mut fmu_time_s = 0.0;
    for n in 0..=steps {
        let t = n as f64 * h;
        let pose = (robot.pose.x, robot.pose.y, robot.pose.theta);
        let odom = (robot.odom.x, robot.odom.y, robot.odom.theta);
        let scanned = lidar.update(&caster, pose, t);
        let inputs = Inputs {
            odom,
            goal: scenario.goal,
            ranges: lidar.ranges(),
            h_s: h,
        };
        let control = controller
            .step(fmu_time_s, inputs)
            .map_err(SimError::controller)?;
        fmu_time_s += h;
        let clearance_m = nearest.distance(pose.0, pose.1) - radius;
        samples.push(Sample {
            t_s: t,
            pose,
            odom,
            control,
            clearance_m,
        });
        observe(
            &samples[samples.len() - 1],
            lidar.ranges(),
            scanned,
            &mut *controller,
        )?;
        if !(pose.0.is_finite()
            && pose.1.is_finite()
            && control.wheel_left_rad_s.is_finite()
            && control.wheel_right_rad_s.is_finite())
        {
            end = End::Diverged;
            break;
        }
        if clearance_m < 0.0 {
            end = End::Collision;
            break;
        }
        if scenario.reached(pose) {
            end = End::Reached;
            break;
        }
        if n == steps {
            end = End::at_time_limit(control.status);
            break;
        }
        let wheels = delay.pass([control.wheel_left_rad_s, control.wheel_right_rad_s]);
        robot.advance(wheels, h);
    }
    Ok(Trajectory { samples, end })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_node_sets_parameters_by_fmu_name_and_a_refused_one_names_itself() {
        let tau = std::f64::consts::TAU;
        let mut nav = InProcess::from_names(&[
            ("k_rho".into(), 0.7),
            ("lidar.angle_increment".into(), tau / 720.0),
        ])
        .unwrap();
        assert_eq!(nav.nav.params().gains.k_rho, 0.7);
        assert_eq!(nav.beams().count, 720);
        let e = InProcess::from_names(&[("k_rho".into(), -1.0)]).unwrap_err();
        assert!(e.contains("k_rho"), "{e}");
        let e = InProcess::from_names(&[("no.such".into(), 1.0)]).unwrap_err();
        assert!(e.contains("no.such"), "{e}");
        assert!(
            nav.set_parameter("k_rho", -1.0)
                .unwrap_err()
                .contains("k_rho")
        );
        assert_eq!(
            nav.nav.params().gains.k_rho,
            0.7,
            "a refused set keeps the value"
        );
    }
}
