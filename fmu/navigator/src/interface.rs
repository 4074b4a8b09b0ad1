//! How the navigator answers the FMU's interface: every output row of
//! [`navigator_interface::ports`] (re-exported here) with the reader that takes its value
//! from a step ([`READERS`]), one step on the interface's [`Inputs`] ([`step`]) and the
//! [`Control`] a closed loop reads back ([`control`]).
//!
//! The compiler holds [`READERS`] against the table: one reader for every output, in the
//! table's order, of the output's kind; a row without its reader, or out of place, does not
//! build.

pub use navigator_interface::ports::*;

use crate::geometry::{Planar, Point2, pose2};
use crate::{Navigator, Status, StepOutput};

/// How an output's value is read after a step.
#[derive(Clone, Copy, Debug)]
pub enum Read {
    /// A continuous Real output.
    Real(fn(&Navigator, &StepOutput) -> f64),
    /// A discrete Integer output.
    Integer(fn(&Navigator, &StepOutput) -> i32),
    /// A discrete Boolean output.
    Boolean(fn(&Navigator, &StepOutput) -> bool),
    /// A continuous Real output array, filled by the function (every element written,
    /// finite).
    RealArray(fn(&Navigator, &StepOutput, &mut [f64])),
}

use Read::{Boolean, Integer, Real, RealArray};

impl Read {
    /// True when this reader gives a value of the kind `kind`.
    const fn reads(&self, kind: Kind) -> bool {
        matches!(
            (self, kind),
            (Read::Real(_), Kind::Real)
                | (Read::Integer(_), Kind::Integer)
                | (Read::Boolean(_), Kind::Boolean)
                | (Read::RealArray(_), Kind::RealArray(_))
        )
    }
}

/// Declares [`READERS`]: each output row with its reader.
macro_rules! readers {
    ($($port:ident => $read:expr;)*) => {
        /// Every output of [`PORTS`], in its order, with its reader.
        pub const READERS: [(Port, Read); [$(stringify!($port)),*].len()] = [$(($port, $read)),*];
    };
}

#[rustfmt::skip]
readers! {
    WHEEL_LEFT => Real(|_, o| o.wheels.left_rad_s);
    WHEEL_RIGHT => Real(|_, o| o.wheels.right_rad_s);
    CMD_V => Real(|_, o| o.command.v_m_s);
    CMD_OMEGA => Real(|_, o| o.command.omega_rad_s);
    POLAR_V => Real(|_, o| o.polar_command.v_m_s);
    POLAR_OMEGA => Real(|_, o| o.polar_command.omega_rad_s);
    POLAR_RHO => Real(|_, o| o.polar.rho_m);
    POLAR_ALPHA => Real(|_, o| o.polar.alpha_rad);
    POLAR_BETA => Real(|_, o| o.polar.beta_rad);
    MID_X => Real(|_, o| o.target.x());
    MID_Y => Real(|_, o| o.target.y());
    MID_THETA => Real(|_, o| o.target.theta());
    APF_FORCE_X => Real(|_, o| o.field.total().x);
    APF_FORCE_Y => Real(|_, o| { o.field.total().y });
    APF_ATTRACTIVE_X => Real(|_, o| o.field.attractive.x);
    APF_ATTRACTIVE_Y => Real(|_, o| o.field.attractive.y);
    APF_REPULSIVE_X => Real(|_, o| o.field.repulsive.x);
    APF_REPULSIVE_Y => Real(|_, o| o.field.repulsive.y);
    OBSTACLE_DISTANCE => Real(|_, o| o.obstacle_distance_m);
    OBSTACLE_CLUSTERS => Integer(|n, _| n.obstacles().len() as i32);
    STATUS_CODE => Integer(|_, o| o.status.code());
    FILTER_ACTIVE => Boolean(|_, o| o.filter_active);
    FILTER_STATUS => Integer(|_, o| o.filter_status as i32);
    FILTER_SLACK => Real(|_, o| o.filter_slack);
    OBSTACLE_X => RealArray(|n, _, v| obstacle_coordinates(n, 0, v));
    OBSTACLE_Y => RealArray(|n, _, v| obstacle_coordinates(n, 1, v));
    PLAN_X => RealArray(|n, o, v| plan_coordinates(n, o, 0, v));
    PLAN_Y => RealArray(|n, o, v| plan_coordinates(n, o, 1, v));
    PLAN_POINTS => Integer(|n, o| plan_count(n, o) as i32);
}

/// True when `a` and `b` are the same string; usable in constants.
const fn same(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

// Every output of the table has its reader, in order and of its kind.
const _: () = {
    let (mut p, mut r) = (0, 0);
    while p < PORTS.len() {
        if !PORTS[p].is_input() {
            assert!(r < READERS.len(), "an output of PORTS has no reader");
            assert!(
                same(PORTS[p].name, READERS[r].0.name),
                "READERS is out of PORTS' order"
            );
            assert!(
                READERS[r].1.reads(PORTS[p].kind),
                "a reader of another kind"
            );
            r += 1;
        }
        p += 1;
    }
    assert!(r == READERS.len(), "a reader of no output");
};

/// The reader of output `port`. Panics for an input, which has none (at compile time,
/// for a constant port).
pub const fn read(port: &Port) -> Read {
    let mut r = 0;
    while r < READERS.len() {
        if same(READERS[r].0.name, port.name) {
            return READERS[r].1;
        }
        r += 1;
    }
    panic!("an input has no reader");
}

/// The readers of [`CONTROL_REALS`], looked up once, at compile time.
const CONTROL_REAL_READERS: [fn(&Navigator, &StepOutput) -> f64; 9] = {
    let mut out: [fn(&Navigator, &StepOutput) -> f64; 9] = [|_, _| 0.0; 9];
    let mut i = 0;
    while i < out.len() {
        out[i] = match read(&CONTROL_REALS[i]) {
            Read::Real(get) => get,
            _ => panic!("CONTROL_REALS holds Real outputs"),
        };
        i += 1;
    }
    out
};

/// The readers of [`CONTROL_INTEGERS`], looked up once, at compile time.
const CONTROL_INTEGER_READERS: [fn(&Navigator, &StepOutput) -> i32; 2] = {
    let mut out: [fn(&Navigator, &StepOutput) -> i32; 2] = [|_, _| 0; 2];
    let mut i = 0;
    while i < out.len() {
        out[i] = match read(&CONTROL_INTEGERS[i]) {
            Read::Integer(get) => get,
            _ => panic!("CONTROL_INTEGERS holds Integer outputs"),
        };
        i += 1;
    }
    out
};

/// One step of `nav` in-process on `inputs`, as the FMU makes it.
pub fn step(nav: &mut Navigator, inputs: &Inputs<'_>) -> StepOutput {
    let (o, g) = (inputs.odom, inputs.goal);
    nav.step(
        pose2(o.0, o.1, o.2),
        pose2(g.0, g.1, g.2),
        inputs.ranges,
        inputs.h_s,
    )
}

/// The control of one in-process step, read through the same rows as an FMU's.
pub fn control(nav: &Navigator, out: &StepOutput) -> Control {
    Control::from_values(
        &CONTROL_REAL_READERS.map(|get| get(nav, out)),
        CONTROL_INTEGER_READERS.map(|get| get(nav, out)),
    )
}

/// Coordinate `axis` (0 x, 1 y) of the nearest [`OBSTACLES_OUT`] obstacle points, nearest
/// first, into `v`; 0 past them.
fn obstacle_coordinates(nav: &Navigator, axis: usize, v: &mut [f64]) {
    // The indices of the nearest clusters, by insertion into a fixed array: no allocation.
    let mut nearest = [(f64::INFINITY, usize::MAX); OBSTACLES_OUT];
    for (i, o) in nav.obstacles().iter().enumerate() {
        let mut k = OBSTACLES_OUT;
        while k > 0 && o.distance_m < nearest[k - 1].0 {
            k -= 1;
        }
        if k < OBSTACLES_OUT {
            nearest.copy_within(k..OBSTACLES_OUT - 1, k + 1);
            nearest[k] = (o.distance_m, i);
        }
    }
    for (slot, (_, i)) in v.iter_mut().zip(nearest) {
        *slot = nav.obstacles().get(i).map_or(0.0, |o| o.point[axis]);
    }
}

/// The planned path while escaping (see [`crate::escape::Escape::path`]), from the middle
/// goal; the number of points. Only called while escaping.
fn plan_points(nav: &Navigator, out: &StepOutput, pts: &mut [Point2<f64>; PLAN_OUT]) -> usize {
    let from = Point2::new(out.target.x(), out.target.y());
    nav.escape().path(from, PLAN_SPACING_M, pts)
}

/// The number of points of the planned path: 0 unless escaping.
fn plan_count(nav: &Navigator, out: &StepOutput) -> usize {
    if out.status != Status::Escaping {
        return 0;
    }
    plan_points(nav, out, &mut [Point2::origin(); PLAN_OUT])
}

/// Coordinate `axis` (0 x, 1 y) of the planned path into `v`; 0 past its points. Not
/// escaping (most steps), it only clears `v`.
fn plan_coordinates(nav: &Navigator, out: &StepOutput, axis: usize, v: &mut [f64]) {
    if out.status != Status::Escaping {
        v.fill(0.0);
        return;
    }
    let mut pts = [Point2::origin(); PLAN_OUT];
    let n = plan_points(nav, out, &mut pts);
    for (i, slot) in v.iter_mut().enumerate() {
        *slot = if i < n { pts[i][axis] } else { 0.0 };
    }
}
