//! `kobuki-navigator-node`: the packaged KobukiNavigator.fmu as a ROS 2 node.
//!
//! It subscribes to `/scan`, `/odom` and `/goal_pose`, steps the FMU at the control rate and
//! publishes `/cmd_vel`, the status, the filter status, a status text and the middle goal.
//! SIGINT or SIGTERM stop it: it publishes a zero Twist, prints its statistics and exits 0.
//!
//! It takes the ROS 2 command line after `--ros-args` (`-r`, `-p`, `--params-file`), and
//! serves every FMU parameter and its own settings as ROS parameters.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context as _, Result, bail};
use clap::Parser;

use ros2_control_loop::fmu::FmuNavigator;
use ros2_node::control::{Config, Control};
use ros2_node::logging;
use ros2_node::node::{self, Topics};
use ros2_node::params::{Kind, Owner, Param, Table};
use ros2_node::rosargs::{self, Names, Value};
use ros2_node::settings;

/// Runs the navigator FMU on a robot: /scan, /odom and /goal_pose in, /cmd_vel out.
///
/// No ROS installation is needed: the node speaks DDS itself (ros2-client). It joins the
/// domain in ROS_DOMAIN_ID (default 0). After `--ros-args` it takes ROS 2's arguments:
/// `-r FROM:=TO` (also `__node:=NAME`, `__ns:=/NS`), `-p NAME:=VALUE` and `--params-file
/// FILE`, which override the flags.
#[derive(Parser, Debug)]
#[command(name = "kobuki-navigator-node", version, about, long_about)]
struct Args {
    /// The navigator FMU (FMI 2.0). Default: the tuned one, target/tuned/KobukiNavigator.fmu,
    /// if present, else the packaged target/fmu/KobukiNavigator.fmu (beside this executable's
    /// target folder).
    #[arg(long, value_name = "FMU")]
    fmu: Option<PathBuf>,
    /// A gains.json (as `tuner tune` writes it) to set on the FMU.
    #[arg(long, value_name = "FILE")]
    gains: Option<PathBuf>,
    /// Any other FMU parameter, by its FMU name, e.g. `--param lidar.mount.yaw=3.14159`
    /// (Booleans: 0 or 1). Repeatable; applied after --gains.
    #[arg(long = "param", value_name = "NAME=VALUE", value_parser = parse_param)]
    params: Vec<(String, f64)>,
    #[arg(long, value_name = "HZ", help = settings::RATE.description,
          default_value_t = settings::RATE.default_value(), value_parser = |s: &str| settings::RATE.parse(s))]
    rate: f64,
    #[arg(long, value_name = "S", help = settings::SCAN_TIMEOUT.description,
          default_value_t = settings::SCAN_TIMEOUT.default_value(),
          value_parser = |s: &str| settings::SCAN_TIMEOUT.parse(s))]
    scan_timeout: f64,
    #[arg(long, value_name = "S", help = settings::ODOM_TIMEOUT.description,
          default_value_t = settings::ODOM_TIMEOUT.default_value(),
          value_parser = |s: &str| settings::ODOM_TIMEOUT.parse(s))]
    odom_timeout: f64,
    #[arg(long, help = settings::ANY_GOAL_FRAME.description)]
    any_goal_frame: bool,
    /// The scan topic (sensor_msgs/msg/LaserScan). Topic names resolve as ROS names: a
    /// relative one is under the node's namespace (`-r __ns:=/robot1`: /robot1/scan).
    #[arg(long, value_name = "TOPIC", default_value = "scan")]
    scan_topic: String,
    /// The odometry topic (nav_msgs/msg/Odometry).
    #[arg(long, value_name = "TOPIC", default_value = "odom")]
    odom_topic: String,
    /// The goal topic (geometry_msgs/msg/PoseStamped, as RViz's 2D Goal Pose sends it).
    #[arg(long, value_name = "TOPIC", default_value = "goal_pose")]
    goal_topic: String,
    /// The command topic (geometry_msgs/msg/Twist); the Kobuki driver listens on
    /// /commands/velocity.
    #[arg(long, value_name = "TOPIC", default_value = "cmd_vel")]
    cmd_vel_topic: String,
    /// The namespace of the status topics: NS/status, NS/filter_status,
    /// NS/status_text and NS/middle_goal.
    #[arg(long, value_name = "NS", default_value = "navigator")]
    status_namespace: String,
    /// The node's name.
    #[arg(long, value_name = "NAME", default_value = "kobuki_navigator")]
    name: String,
    /// Record what the node receives and sends (and its parameters) into this MCAP file, on
    /// a background thread; SIGINT and SIGTERM close it with its index.
    #[arg(long, value_name = "FILE")]
    record: Option<PathBuf>,
}

/// The six gains of a `gains.json`, as `tuner tune` writes it: an object of the gains by
/// their FMU names. The FMU checks their values when they are set.
fn read_gains(path: &Path) -> Result<Vec<(String, f64)>> {
    let text = std::fs::read_to_string(path).with_context(|| path.display().to_string())?;
    let gains: std::collections::BTreeMap<String, f64> =
        serde_json::from_str(&text).with_context(|| {
            format!(
                "{}: expected an object of numbers by gain name",
                path.display()
            )
        })?;
    if let Some(k) = gains
        .keys()
        .find(|k| !fmu_importer::GAINS.contains(&k.as_str()))
    {
        bail!(
            "{}: field `{k}` is invalid: valid fields are {}",
            path.display(),
            fmu_importer::GAINS.join(", ")
        );
    }
    fmu_importer::GAINS
        .iter()
        .map(|n| match gains.get(*n) {
            Some(v) => Ok((n.to_string(), *v)),
            None => bail!("{}: field `{n}` is missing", path.display()),
        })
        .collect()
}

fn parse_param(s: &str) -> Result<(String, f64), String> {
    let (n, v) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}` is invalid: valid is NAME=VALUE"))?;
    let v: f64 = v
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: value `{v}` is invalid: valid is a number"))?;
    Ok((n.trim().to_string(), v))
}

/// The FMU to load: the tuned one if present, else the packaged one.
fn default_fmu() -> PathBuf {
    let target = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent()?.parent().map(Path::to_path_buf))
        .unwrap_or_else(|| PathBuf::from("target"));
    let file = format!("{}.fmu", fmu_importer::MODEL_IDENTIFIER);
    let tuned = target.join("tuned").join(&file);
    if tuned.is_file() {
        tuned
    } else {
        target.join("fmu").join(file)
    }
}

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    // Only an atomic store: async-signal-safe.
    STOP.store(true, Ordering::Relaxed);
}

fn main() {
    if let Err(e) = run() {
        eprintln!("kobuki-navigator-node: error: {e:#}");
        std::process::exit(1);
    }
}

/// A number from `--gains` or `--param` as the value of the parameter `p` (Booleans: 0 is
/// false; Integers: truncated), which the FMU then checks.
fn typed(p: &Param, v: f64) -> Value {
    match p.kind {
        Kind::Bool => Value::Bool(v != 0.0),
        Kind::Integer { .. } => Value::Integer(v as i64),
        _ => Value::Double(v),
    }
}

fn run() -> Result<()> {
    let (own, ros) = rosargs::split(std::env::args())?;
    let args = Args::parse_from(own);
    logging::install();
    // SAFETY: installing a handler that only stores to an atomic.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
    let domain: u16 = match std::env::var("ROS_DOMAIN_ID") {
        Ok(s) if !s.trim().is_empty() => match s.trim().parse::<u16>() {
            Ok(d) if d <= 232 => d,
            _ => bail!("ROS_DOMAIN_ID={s} is invalid: valid range is 0..=232"),
        },
        _ => 0,
    };

    let fmu = args.fmu.clone().unwrap_or_else(default_fmu);
    if !fmu.is_file() {
        bail!(
            "{}: no such FMU; build it with `cargo run --release -p fmu-packager --bin package` (or \
             `tuner tune`), or pass --fmu",
            fmu.display()
        );
    }
    let names = Names::new(&args.name, "/", &ros);
    let fqn = names.fqn();
    let ns = args.status_namespace.trim_end_matches('/');
    let flags = Topics {
        scan: args.scan_topic.clone(),
        odom: args.odom_topic.clone(),
        goal: args.goal_topic.clone(),
        cmd_vel: args.cmd_vel_topic.clone(),
        status: format!("{ns}/status"),
        filter_status: format!("{ns}/filter_status"),
        status_text: format!("{ns}/status_text"),
        middle_goal: format!("{ns}/middle_goal"),
        markers: "~/markers".into(),
        plan: "~/plan".into(),
    };
    let flag_cfg = Config {
        rate_hz: args.rate,
        scan_timeout_s: args.scan_timeout,
        odom_timeout_s: args.odom_timeout,
        any_goal_frame: args.any_goal_frame,
        ..Config::default()
    };
    let mut table = Table::new(
        ros2_node::params::fmu_parameters_of(&fmu)?
            .into_iter()
            .chain(node::node_parameters(&flag_cfg, &flags, false)),
    );

    // The FMU's parameters: --gains, then --param, then the ROS arguments in their order.
    let mut params = Vec::new();
    if let Some(g) = &args.gains {
        params.extend(read_gains(g)?);
    }
    params.extend(args.params.iter().cloned());
    for (n, v) in &params {
        let p = table.get(n).cloned().with_context(|| {
            format!(
                "--param {n}={v}: the FMU {} has no parameter `{n}`",
                fmu.display()
            )
        })?;
        table.store(n, typed(&p, *v));
    }
    for (n, v) in ros.parameters(&fqn)? {
        let v = table
            .check(&n, &v, false)
            .map_err(|e| anyhow::anyhow!("--ros-args: {e}"))?;
        let p = table.get(&n).cloned().expect("checked");
        if p.owner == Owner::Fmu {
            params.push((n.clone(), v.as_f64().unwrap_or(f64::NAN)));
        }
        table.store(&n, v);
    }
    let mut cfg = Config::default();
    let mut use_sim_time = false;
    let text = |t: &Table, n: &str| match t.get(n).map(|p| &p.value) {
        Some(Value::Text(s)) => names.resolve(s),
        _ => unreachable!("the node declares `{n}` as a string"),
    };
    let topics = Topics {
        scan: text(&table, "scan_topic"),
        odom: text(&table, "odom_topic"),
        goal: text(&table, "goal_topic"),
        cmd_vel: text(&table, "cmd_vel_topic"),
        status: names.resolve(&flags.status),
        filter_status: names.resolve(&flags.filter_status),
        status_text: names.resolve(&flags.status_text),
        middle_goal: names.resolve(&flags.middle_goal),
        markers: names.resolve(&flags.markers),
        plan: names.resolve(&flags.plan),
    };
    for p in table.iter().filter(|p| p.owner == Owner::Node) {
        node::apply_node_parameter(&mut cfg, &p.name, &p.value);
        if p.name == "use_sim_time" {
            use_sim_time = p.value == Value::Bool(true);
        }
    }
    for (n, v) in [
        ("scan_topic", &topics.scan),
        ("odom_topic", &topics.odom),
        ("goal_topic", &topics.goal),
        ("cmd_vel_topic", &topics.cmd_vel),
    ] {
        table.store(n, Value::Text(v.clone()));
    }

    let nav = FmuNavigator::load(&fmu, logging::INSTANCE, params)?;
    let beams = ros2_node::control::Stepper::beams(&nav);
    let (_ctx, mut ros_node) = node::make_node(domain, &names.namespace, &names.node)?;
    eprintln!(
        "kobuki-navigator-node: {fqn}: {} ({} beams from {:.4} rad by {:.6} rad), {} Hz{}, \
         domain {domain}; {} {} {} -> {}",
        fmu.display(),
        beams.count,
        beams.angle_min_rad,
        beams.angle_increment_rad,
        cfg.rate_hz,
        if use_sim_time { " on /clock" } else { "" },
        topics.scan,
        topics.odom,
        topics.goal,
        topics.cmd_vel
    );
    let control = Control::new(nav, cfg);
    let opts = node::Options {
        params: table,
        fqn,
        use_sim_time,
        record: args.record.clone(),
    };
    let stats = node::run(&mut ros_node, &topics, control, opts, &STOP, |line| {
        eprintln!("kobuki-navigator-node: {line}")
    })?;
    eprintln!("kobuki-navigator-node: stopped: {stats}");
    Ok(())
}
