//! The culled sweep gives the pre-culling sweep's ranges bit for bit (so every recorded
//! trajectory stays), on random worlds of circles, segments and boxes, full and partial fans,
//! and on a shipped BARN world.

#[path = "../benches/common/sweep_baseline.rs"]
mod sweep_baseline;

use models::raycast::RayCaster;
use models::world::{Shape, World, box_corners};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_world(rng: &mut ChaCha8Rng) -> World {
    let mut shapes = Vec::new();
    for _ in 0..rng.gen_range(1..120) {
        let (x, y) = (rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0));
        shapes.push(match rng.gen_range(0..4) {
            0 | 1 => Shape::Circle {
                x,
                y,
                r: rng.gen_range(0.05..0.8),
            },
            2 => Shape::Segment(
                (x, y),
                (x + rng.gen_range(-2.0..2.0), y + rng.gen_range(-2.0..2.0)),
            ),
            _ => Shape::Polygon(box_corners(
                x,
                y,
                rng.gen_range(-3.0..3.0),
                rng.gen_range(0.1..1.5),
                rng.gen_range(0.1..1.5),
            )),
        });
    }
    World {
        name: "random".into(),
        shapes,
    }
}

#[test]
fn the_culled_sweep_is_the_baseline_sweep_bit_for_bit() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let barn = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds/barn/world_10.world");
    let mut worlds: Vec<World> = (0..300).map(|_| random_world(&mut rng)).collect();
    worlds.push(World::load(&barn).unwrap());
    for (case, w) in worlds.iter().enumerate() {
        let rc = RayCaster::new(w);
        let poses = if case == 300 { 200 } else { 10 };
        for _ in 0..poses {
            let n = [90usize, 360, 720][rng.gen_range(0..3)];
            let span = if rng.gen_bool(0.5) {
                std::f64::consts::TAU
            } else {
                rng.gen_range(0.5..6.0)
            };
            let inc = span / n as f64;
            let a0 = rng.gen_range(-7.0..7.0);
            let (ox, oy) = (rng.gen_range(-7.0..7.0), rng.gen_range(-4.0..14.0));
            let dirs: Vec<(f64, f64)> = (0..n)
                .map(|i| {
                    let (s, c) = (a0 + i as f64 * inc).sin_cos();
                    (c, s)
                })
                .collect();
            let max = rng.gen_range(1.0..15.0);
            let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
            rc.scan((ox, oy), a0, inc, &dirs, max, &mut a);
            sweep_baseline::scan(&rc, (ox, oy), a0, inc, &dirs, max, &mut b);
            for i in 0..n {
                assert_eq!(
                    a[i].to_bits(),
                    b[i].to_bits(),
                    "world {case} beam {i}: {} vs {}",
                    a[i],
                    b[i]
                );
            }
        }
    }
}
