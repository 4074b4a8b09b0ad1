#![allow(missing_docs)]
//! 360 beams in a BARN world: the lidar's angular-sweep scan and the grid-indexed ray cast
//! per beam, against brute force (every beam against every cylinder), in the same run.

use std::f64::consts::PI;
use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use models::lidar::{Beams, LidarSpec, scan_into};
use models::raycast::RayCaster;
use models::scenario::BARN_START;
use models::world::World;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds/barn/world_10.world");
    let world = World::load(&path).unwrap();
    let caster = RayCaster::new(&world, 0.3);
    let spec = LidarSpec::rplidar_a2(360);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut out = vec![0.0; 360];
    let mut beams = Beams::new(&spec);
    // A pose inside the obstacle field, on the BARN start line.
    let pose = (BARN_START.0, BARN_START.1 + 2.0, BARN_START.2);
    let mut g = c.benchmark_group(format!(
        "raycast_barn_world_10_{}_cylinders",
        world.shapes.len()
    ));
    g.bench_function("sweep_scan_360_beams", |b| {
        b.iter(|| {
            scan_into(
                &spec,
                &mut beams,
                &caster,
                black_box(pose),
                &mut out,
                &mut rng,
            )
        })
    });
    g.bench_function("grid_cast_360_beams", |b| {
        b.iter(|| {
            for (i, r) in out.iter_mut().enumerate() {
                let a = pose.2 - PI + i as f64 * spec.angle_increment_rad;
                *r = caster.cast(black_box(pose.0), pose.1, a, 12.0);
            }
            black_box(&out);
        })
    });
    g.bench_function("brute_force_360_beams", |b| {
        b.iter(|| {
            for (i, r) in out.iter_mut().enumerate() {
                let a = pose.2 - PI + i as f64 * spec.angle_increment_rad;
                *r = caster.cast_brute(pose.0, pose.1, a, 12.0);
            }
            black_box(&out);
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
