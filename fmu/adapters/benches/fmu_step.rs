#![allow(missing_docs)]
//! One `fmi2DoStep` through the generic shell, in-process: the inputs set by value
//! reference, the parameters read and validated from the store, the navigator step, the
//! outputs written. Compared in the same run with the bare navigator step, and with the
//! same step through the `extern "C"` layers of FMI 2.0 (`fmi2DoStep`) and FMI 3.0
//! (`fmi3DoStep`).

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
    c_layers(c, &ranges);
}

/// The same step through each standard's `extern "C"` layer, as an importer calls it: the
/// pose set by value reference, then `fmi2DoStep` or `fmi3DoStep`. Both instances see the
/// same inputs, so the two figures differ only by the layer.
fn c_layers(c: &mut Criterion, ranges: &[f64]) {
    use fmi_shell::fmi3::export as e3;
    use fmi_shell::types::fmi2CallbackFunctions;

    let (_, desc) = NavigatorFmu::instantiate(None).unwrap();
    let vr = |n: &str| by_name(&desc.variables, n).unwrap().vr;
    let odom = [vr("odom.x"), vr("odom.y"), vr("odom.theta")];
    let goal = [vr("goal.x"), vr("goal.y")];
    let scan2: Vec<u32> = (1..=360)
        .map(|k| vr(&format!("lidar.range[{k}]")))
        .collect();
    let scan3 = [vr("lidar.range[1]")];
    let name = c"bench".as_ptr();
    let guid = std::ffi::CString::new(desc.guid.clone()).unwrap();
    let callbacks = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let h = 0.05;
    let mut g = c.benchmark_group("c_layer");
    // SAFETY: every pointer is valid for the call; each instance is freed once, at the end.
    unsafe {
        let i2 = fmi_shell::export::instantiate::<NavigatorFmu>(
            name,
            1,
            guid.as_ptr(),
            std::ptr::null(),
            &callbacks,
            0,
            0,
        );
        fmi_shell::export::setup_experiment::<NavigatorFmu>(i2, 0, 0.0, 0.0, 0, 0.0);
        fmi_shell::export::enter_initialization_mode::<NavigatorFmu>(i2);
        fmi_shell::export::exit_initialization_mode::<NavigatorFmu>(i2);
        fmi_shell::export::set_real::<NavigatorFmu>(i2, goal.as_ptr(), 2, [6.0, 1.0].as_ptr());
        fmi_shell::export::set_real::<NavigatorFmu>(i2, scan2.as_ptr(), 360, ranges.as_ptr());
        let i3 = e3::instantiate_co_simulation::<NavigatorFmu>(
            name,
            guid.as_ptr(),
            std::ptr::null(),
            0,
            0,
            0,
            0,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            None,
            None,
        );
        e3::enter_initialization_mode::<NavigatorFmu>(i3, 0, 0.0, 0.0, 0, 0.0);
        e3::exit_initialization_mode::<NavigatorFmu>(i3);
        e3::set_float64::<NavigatorFmu>(i3, goal.as_ptr(), 2, [6.0, 1.0].as_ptr(), 2);
        e3::set_float64::<NavigatorFmu>(i3, scan3.as_ptr(), 1, ranges.as_ptr(), 360);
        let pose = |t: f64| [0.1 * (t * 1e-3).sin(), 0.0, 0.01];
        let mut n = 0u64;
        g.bench_function("fmi2DoStep", |b| {
            b.iter(|| {
                let t = n as f64 * h;
                fmi_shell::export::set_real::<NavigatorFmu>(i2, odom.as_ptr(), 3, pose(t).as_ptr());
                black_box(fmi_shell::export::do_step::<NavigatorFmu>(i2, t, h, 1));
                n += 1;
            })
        });
        let mut n = 0u64;
        g.bench_function("fmi3DoStep", |b| {
            b.iter(|| {
                let t = n as f64 * h;
                let (mut ev, mut term, mut early, mut last) = (0, 0, 0, 0.0);
                e3::set_float64::<NavigatorFmu>(i3, odom.as_ptr(), 3, pose(t).as_ptr(), 3);
                black_box(e3::do_step::<NavigatorFmu>(
                    i3, t, h, 1, &mut ev, &mut term, &mut early, &mut last,
                ));
                n += 1;
            })
        });
        // A whole scan: 360 scalar references, or one array reference.
        g.bench_function("fmi2SetReal_360_ranges", |b| {
            b.iter(|| {
                fmi_shell::export::set_real::<NavigatorFmu>(
                    i2,
                    scan2.as_ptr(),
                    360,
                    black_box(ranges.as_ptr()),
                )
            })
        });
        g.bench_function("fmi3SetFloat64_scan_array", |b| {
            b.iter(|| {
                e3::set_float64::<NavigatorFmu>(
                    i3,
                    scan3.as_ptr(),
                    1,
                    black_box(ranges.as_ptr()),
                    360,
                )
            })
        });
        g.finish();
        fmi_shell::export::free_instance::<NavigatorFmu>(i2);
        e3::free_instance::<NavigatorFmu>(i3);
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
