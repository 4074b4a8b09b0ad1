//! Eight instances in eight threads give the same results as a sequential run.

use tests::{Fmu, step};

/// A closed loop to a goal that depends on `k`; returns the bits of every wheel speed.
fn drive(fmu: &Fmu, k: usize) -> Vec<u64> {
    let mut i = fmu.ready(&format!("robot{k}"), &[]);
    let goal = (1.0 + k as f64 * 0.3, -1.0 + k as f64 * 0.25, 0.2 * k as f64);
    fmu.set(
        &mut i,
        &[
            ("goal.x", goal.0),
            ("goal.y", goal.1),
            ("goal.theta", goal.2),
        ],
    );
    let n = fmu.beams();
    let mut ranges = vec![f64::INFINITY; n];
    ranges[(k * 37) % n] = 0.6;
    fmu.set_scan(&mut i, &ranges);
    let mut robot = models::DiffDrive::new(0.0, 0.0, 0.0);
    let mut bits = Vec::new();
    let h = 0.05;
    for s in 0..200 {
        fmu.set(
            &mut i,
            &[
                ("odom.x", robot.x),
                ("odom.y", robot.y),
                ("odom.theta", robot.theta),
            ],
        );
        step(&mut i, s as f64 * h, h).unwrap();
        let (l, r) = (
            fmu.get(&mut i, "wheel.left"),
            fmu.get(&mut i, "wheel.right"),
        );
        bits.push(l.to_bits());
        bits.push(r.to_bits());
        robot.advance(l, r, h);
    }
    bits
}

#[test]
fn eight_threads_match_a_sequential_run() {
    let fmu = Fmu::load();
    let sequential: Vec<Vec<u64>> = (0..8).map(|k| drive(&fmu, k)).collect();
    // One loaded library; the importer's instances are not Send, so each thread creates its own.
    let shared = &fmu;
    let parallel: Vec<Vec<u64>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..8).map(|k| s.spawn(move || drive(shared, k))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(sequential, parallel);
    assert!(
        sequential.windows(2).all(|w| w[0] != w[1]),
        "runs differ by goal"
    );
}
