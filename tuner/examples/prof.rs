use models::scenario::Scenario;
use std::time::Instant;
use tuner::sim::*;
use tuner::*;
fn main() {
    let s = Scenario::load(std::path::Path::new("models/scenarios/paper-fig4.toml")).unwrap();
    for (name, f) in [
        ("default", 0),
        ("filter off", 1),
        ("escape off", 2),
        ("cbf off", 3),
    ] {
        let mut p = scenario_params(&s, 360, None).unwrap();
        match f {
            1 => p.filter_enabled = false,
            2 => p.escape.enabled = false,
            3 => p.filter.cbf = false,
            _ => {}
        }
        let t0 = Instant::now();
        let mut st = [0usize; 5];
        for k in 0..40 {
            let t = simulate(&s, &mut InProcess::new(p).unwrap(), &SimOptions::default()).unwrap();
            if k == 0 {
                for x in &t.samples {
                    st[x.control.filter_status as usize] += 1;
                }
            }
        }
        println!(
            "{name}: {:.2} ms per sim; filter statuses {:?}",
            t0.elapsed().as_secs_f64() / 40.0 * 1e3,
            st
        );
    }
}
