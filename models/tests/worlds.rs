//! Every shipped world and scenario loads.

use std::path::Path;

use models::scenario::Scenario;
use models::world::{Shape, World};

#[test]
fn every_shipped_barn_world_loads_with_its_cylinders() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds/barn");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "world") {
            let w = World::load(&p).unwrap();
            assert!(
                w.shapes.len() > 100,
                "{}: {} shapes",
                p.display(),
                w.shapes.len()
            );
            assert!(
                w.shapes
                    .iter()
                    .all(|s| matches!(s, Shape::Circle { r, .. } if (*r - 0.075).abs() < 1e-9))
            );
            let s = Scenario::load(&p).unwrap();
            let barn = s.barn.expect("BARN protocol");
            assert!(
                barn.path_length_m >= 10.0,
                "{}: path {}",
                p.display(),
                barn.path_length_m
            );
            n += 1;
        }
    }
    assert_eq!(n, 30);
}

#[test]
fn every_shipped_scenario_loads() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut stack = vec![dir];
    let mut n = 0;
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "toml") {
                let s = Scenario::load(&p).unwrap_or_else(|e| panic!("{e}"));
                assert!(s.time_limit_s > 0.0);
                n += 1;
            }
        }
    }
    assert!(n >= 8, "{n}");
    for f in ["paper-fig1", "paper-fig2", "paper-fig3", "paper-fig4"] {
        assert!(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join(format!("scenarios/{f}.toml"))
                .is_file()
        );
    }
}
