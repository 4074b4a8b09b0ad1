//! The FMI 3.0 FMUs (`target/fmu/fmi3/`) through the `fmi` crate's FMI 3.0 importer: both
//! load and run, the plant's scan comes out as one array, and the FMI 3.0 navigator drives
//! every shipped scenario and BARN world along the FMI 2.0 navigator's trajectory, bit for
//! bit.

use std::path::{Path, PathBuf};

use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::schema::{AbstractVariableTrait, ArrayableVariableTrait};
use fmi::fmi3::{CoSimulation, Common, Fmi3Model, GetSet};
use fmi::traits::FmiImport;
use rayon::prelude::*;
use tuner::eval::{Backend, run_one};
use tuner::files::{expand, load_all};
use tuner::gains::GainsFile;
use tuner::sim::SimOptions;

fn fmi3_dir() -> PathBuf {
    tests::fmu_path().with_file_name("fmi3")
}

fn vr(import: &Fmi3Import, name: &str) -> u32 {
    import
        .model_description()
        .model_variables
        .find_by_name(name)
        .unwrap_or_else(|| panic!("{name} missing"))
        .value_reference()
}

#[test]
fn the_plant_writes_its_scan_as_one_array_and_the_navigator_reads_it() {
    let plant: Fmi3Import = fmi::import::from_path(fmi3_dir().join("KobukiPlant.fmu")).unwrap();
    let nav: Fmi3Import = fmi::import::from_path(fmi3_dir().join("KobukiNavigator.fmu")).unwrap();
    let scan = plant
        .model_description()
        .model_variables
        .float64()
        .into_iter()
        .find(|v| v.name() == "lidar.range")
        .unwrap();
    assert_eq!(scan.dimensions()[0].as_fixed(), Some(360));
    let mut p = plant
        .instantiate_cs("plant", false, false, false, false, &[])
        .unwrap();
    let mut n = nav
        .instantiate_cs("nav", false, false, false, false, &[])
        .unwrap();
    let goal = [vr(&nav, "goal.x"), vr(&nav, "goal.y")];
    for i in [&mut p, &mut n] {
        i.enter_initialization_mode(None, 0.0, None).unwrap();
    }
    n.set_float64(&goal, &[4.0, 0.0]).unwrap();
    for i in [&mut p, &mut n] {
        i.exit_initialization_mode().unwrap();
    }
    let (range_out, range_in) = (vr(&plant, "lidar.range"), vr(&nav, "lidar.range"));
    let wheels_out = [vr(&nav, "wheel.left"), vr(&nav, "wheel.right")];
    let wheels_in = [vr(&plant, "wheel.left"), vr(&plant, "wheel.right")];
    let mut ranges = vec![0.0; 360];
    let mut wheels = [0.0; 2];
    let (mut ev, mut term, mut early, mut last) = (false, false, false, 0.0);
    for k in 0..40 {
        let t = k as f64 * 0.05;
        p.get_float64(&[range_out], &mut ranges).unwrap();
        assert!(ranges.iter().all(|r| r.is_finite()), "finite by default");
        n.set_float64(&[range_in], &ranges).unwrap();
        n.do_step(t, 0.05, true, &mut ev, &mut term, &mut early, &mut last)
            .unwrap();
        assert!(!ev && !term && !early);
        assert_eq!(last, t + 0.05);
        n.get_float64(&wheels_out, &mut wheels).unwrap();
        p.set_float64(&wheels_in, &wheels).unwrap();
        p.do_step(t, 0.05, true, &mut ev, &mut term, &mut early, &mut last)
            .unwrap();
    }
    assert!(wheels.iter().all(|w| *w > 1.0), "driving toward the goal");
    // One value short of the array: rejected, as a whole.
    assert!(n.set_float64(&[range_in], &ranges[1..]).is_err());
}

#[test]
fn fmi3_and_fmi2_navigators_give_bit_identical_trajectories() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let files = expand(&[
        root.join("models/scenarios"),
        root.join("models/worlds/barn"),
    ])
    .unwrap();
    assert!(files.len() >= 40, "every shipped scenario and world");
    let scenarios = load_all(&files).unwrap();
    let fmi2 = Backend::Fmu(Box::new(
        tuner::fmu::FmuBackend::load(&tests::fmu_path()).unwrap(),
    ));
    let fmi3 = Backend::Fmu3(Box::new(
        tuner::fmu::Fmu3Backend::load(&fmi3_dir().join("KobukiNavigator.fmu")).unwrap(),
    ));
    let opts = SimOptions::default();
    let gains = GainsFile::defaults();
    files.par_iter().zip(&scenarios).for_each(|(f, s)| {
        let (a, ma, ea) = run_one(s, &gains, &fmi2, &opts).unwrap();
        let (b, mb, eb) = run_one(s, &gains, &fmi3, &opts).unwrap();
        assert!(
            ea.is_none() && eb.is_none(),
            "{}: {ea:?} {eb:?}",
            f.display()
        );
        assert!(!a.samples.is_empty(), "{}", f.display());
        // Debug prints the shortest text that reads back to the same bits.
        assert_eq!(
            format!("{:?}", a.samples),
            format!("{:?}", b.samples),
            "{}",
            f.display()
        );
        assert_eq!(a.end, b.end);
        assert_eq!(
            serde_json::to_string(&ma).unwrap(),
            serde_json::to_string(&mb).unwrap()
        );
    });
}
