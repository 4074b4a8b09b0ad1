//! FMU state: save/restore and serialise/deserialise continue bitwise identically, in the
//! middle of an escape too (map and plan included); corrupt or truncated bytes are rejected.

use std::path::Path;

use fmi::fmi2::instance::{Common, InstanceCS};
use fmi::traits::FmiStatus;
use models::scenario::Scenario;
use tests::{Fmu, FmuController, step};
use tuner::sim::Beams;
use tuner::sim::SimOptions;
use tuner::{Control, Inputs, Stepper, simulate};

/// A scan with a post to the left of the path, so that the repulsive field is active.
fn scan(n: usize, t: f64) -> Vec<f64> {
    let mut r = vec![f64::INFINITY; n];
    r[n / 2 + 40] = 0.8 + 0.1 * t.sin();
    r[n / 2 + 41] = 0.81 + 0.1 * t.sin();
    r
}

/// Runs `steps` steps from `t0` with moving odometry; returns every Real output, bitwise.
fn run(fmu: &Fmu, i: &mut InstanceCS, t0: f64, steps: usize) -> Vec<u64> {
    let outs = fmu.real_outputs();
    let mut all = Vec::new();
    let h = 0.05;
    for k in 0..steps {
        let t = t0 + k as f64 * h;
        fmu.set(
            i,
            &[
                ("odom.x", 0.1 * t),
                ("odom.y", 0.02 * t * t),
                ("odom.theta", 0.05 * t),
            ],
        );
        fmu.set_scan(i, &scan(fmu.beams(), t));
        step(i, t, h).unwrap();
        let mut v = vec![0.0; outs.len()];
        i.get_real(&outs, &mut v).unwrap();
        all.extend(v.iter().map(|x| x.to_bits()));
        all.push(fmu.get_int(i, "status.code") as u64);
    }
    all
}

#[test]
fn restore_and_deserialize_continue_bitwise_identically() {
    let fmu = Fmu::load();
    let mut i = fmu.ready("state", &[("goal.x", 4.0)]);
    fmu.set(&mut i, &[("goal.x", 4.0), ("goal.y", 1.0)]);
    run(&fmu, &mut i, 0.0, 40);
    let saved = i.get_fmu_state().unwrap();
    let bytes = i.serialize_fmu_state(&saved).unwrap();
    let reference = run(&fmu, &mut i, 2.0, 60);

    i.set_fmu_state(&saved).ok().unwrap();
    assert_eq!(run(&fmu, &mut i, 2.0, 60), reference, "get/set state");

    // Into a fresh instance, through bytes.
    let mut j = fmu.ready("state2", &[]);
    let restored = j.deserialize_fmu_state(&bytes).unwrap();
    j.set_fmu_state(&restored).ok().unwrap();
    assert_eq!(
        run(&fmu, &mut j, 2.0, 60),
        reference,
        "serialize/deserialize"
    );
}

#[test]
fn corrupt_truncated_or_foreign_bytes_are_rejected() {
    let fmu = Fmu::load();
    let mut i = fmu.ready("corrupt", &[]);
    run(&fmu, &mut i, 0.0, 5);
    let s = i.get_fmu_state().unwrap();
    let good = i.serialize_fmu_state(&s).unwrap();
    let mut flipped = good.clone();
    let mid = flipped.len() / 2;
    flipped[mid] ^= 0x40;
    let mut old_version = good.clone();
    old_version[8] = 99;
    for (what, bad) in [
        ("flipped byte", flipped),
        ("truncated", good[..good.len() - 9].to_vec()),
        ("empty", Vec::new()),
        ("garbage", vec![7u8; 64]),
        ("version", old_version),
    ] {
        assert!(i.deserialize_fmu_state(&bad).is_err(), "{what} accepted");
    }
    assert!(tests::logged(log::Level::Error, &["checksum"]));
    assert!(tests::logged(log::Level::Error, &["version 99"]));
    // The instance is unharmed and goes on.
    step(&mut i, 0.25, 0.05).unwrap();
    let _ = Common::get_version(&i);
}

/// One recorded step: odometry, goal, ranges, step size, and the FMU's answer.
type Step = ((f64, f64, f64), (f64, f64, f64), Vec<f64>, f64, Control);

/// Records every step's inputs and answers, and serialises the FMU state once, at the first
/// step after `snapshot_after` steps of escaping.
struct Recorder<'a> {
    inner: FmuController<'a>,
    steps: Vec<Step>,
    escaping: usize,
    snapshot_after: usize,
    snapshot: Option<(usize, f64, Vec<u8>)>,
}

impl Stepper for Recorder<'_> {
    fn beams(&self) -> Beams {
        self.inner.beams()
    }

    fn step(&mut self, t_s: f64, inputs: Inputs<'_>) -> Result<Control, String> {
        let (odom, goal, ranges, h_s) = (inputs.odom, inputs.goal, inputs.ranges, inputs.h_s);
        if self.snapshot.is_none() && self.escaping >= self.snapshot_after {
            let i = self.inner.instance();
            let s = i.get_fmu_state().unwrap();
            let bytes = i.serialize_fmu_state(&s).unwrap();
            self.snapshot = Some((self.steps.len(), t_s, bytes));
        }
        let c = self.inner.step(t_s, inputs)?;
        if c.status == 4 {
            self.escaping += 1;
        }
        self.steps.push((odom, goal, ranges.to_vec(), h_s, c));
        Ok(c)
    }

    fn reset(&mut self) -> Result<(), String> {
        self.inner.reset()
    }
}

#[test]
fn a_state_saved_mid_escape_continues_bitwise_identically_in_a_fresh_instance() {
    let fmu = Fmu::load();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/scenarios/hard/u-trap.toml");
    let scenario = Scenario::load(&path).unwrap();
    let mut rec = Recorder {
        inner: FmuController::new(&fmu, &[]),
        steps: Vec::new(),
        escaping: 0,
        snapshot_after: 40,
        snapshot: None,
    };
    simulate(&scenario, &mut rec, &SimOptions::default()).unwrap();
    let (at, t, bytes) = rec.snapshot.expect("the run escaped for 40 steps");
    assert!(
        rec.steps[at..].iter().any(|s| s.4.status == 4),
        "still escaping after the snapshot"
    );
    let mut fresh = FmuController::new(&fmu, &[]);
    {
        let i = fresh.instance();
        let s = i.deserialize_fmu_state(&bytes).unwrap();
        i.set_fmu_state(&s).ok().unwrap();
    }
    let mut t = t;
    for (k, (odom, goal, ranges, h, expect)) in rec.steps[at..].iter().enumerate() {
        let got = fresh
            .step(
                t,
                Inputs {
                    odom: *odom,
                    goal: *goal,
                    ranges,
                    h_s: *h,
                },
            )
            .unwrap();
        t += *h;
        assert_eq!(&got, expect, "step {} after the restore", k);
    }
}
