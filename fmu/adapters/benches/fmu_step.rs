#![allow(missing_docs)]
//! One `fmi2DoStep` through the generic shell, in-process: the inputs set by value
//! reference, the parameters read and validated from the store, the navigator step, the
//! outputs written. Compared in the same run with the bare navigator step.

use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use fmi_shell::variables::by_name;
use fmi_shell::{Instance, Model};
use fmu_adapters::NavigatorFmu;
use navigator::geometry::pose2;
use navigator::{Navigator, Params};

fn bench(c: &mut Criterion) {
    let (model, desc) = NavigatorFmu::instantiate(None).unwrap();
    let vr = |n: &str| by_name(&desc.variables, n).unwrap().vr;
    let odom = [vr("odom.x"), vr("odom.y"), vr("odom.theta")];
    let goal = [vr("goal.x"), vr("goal.y")];
    let beams: Vec<u32> = (1..=360)
        .map(|k| vr(&format!("lidar.range[{k}]")))
        .collect();
    let mut ranges = vec![f64::INFINITY; 360];
    for (k, r) in ranges.iter_mut().enumerate().skip(150).take(20) {
        *r = 0.8 + 0.01 * k as f64;
    }
    let mut inst = Instance::new("bench", None, false, model, Arc::new(desc));
    inst.setup_experiment(0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    inst.set_real(&goal, &[6.0, 1.0]).unwrap();
    inst.set_real(&beams, &ranges).unwrap();
    let mut g = c.benchmark_group("fmu");
    let h = 0.05;
    let mut n = 0u64;
    g.bench_function("do_step_360_beams", |b| {
        b.iter(|| {
            let t = n as f64 * h;
            inst.set_real(&odom, &[0.1 * (t * 1e-3).sin(), 0.0, 0.01])
                .unwrap();
            black_box(inst.do_step(t, h).unwrap());
            n += 1;
        })
    });
    let mut nav = Navigator::new(Params::with_beams(360)).unwrap();
    let goal_pose = pose2(6.0, 1.0, 0.0);
    g.bench_function("navigator_step_360_beams", |b| {
        let mut t = 0.0f64;
        b.iter(|| {
            t += 1e-3;
            black_box(nav.step(
                pose2(0.1 * t.sin(), 0.0, 0.01),
                goal_pose,
                black_box(&ranges),
                h,
            ))
        })
    });
    // Setting a whole scan by value reference, as an importer does every step.
    g.bench_function("set_real_360_ranges", |b| {
        b.iter(|| {
            inst.set_real(black_box(&beams), black_box(&ranges))
                .unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
