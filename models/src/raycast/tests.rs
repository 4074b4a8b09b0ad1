use super::angles::*;
use super::ray::*;
use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Every shape against one ray: the reference.
fn cast_brute(rc: &RayCaster, ox: f64, oy: f64, angle: f64, max_m: f64) -> f64 {
    let (dy, dx) = angle.sin_cos();
    let best = rc
        .circles
        .iter()
        .map(|&c| ray_circle(ox, oy, dx, dy, c))
        .chain(rc.segments.iter().map(|&s| ray_segment(ox, oy, dx, dy, s)))
        .fold(f64::INFINITY, f64::min);
    if best <= max_m { best } else { f64::INFINITY }
}

/// The unit directions (cos, sin) of the beams at `a0 + i·inc`, i < n.
fn fan_dirs(a0: f64, inc: f64, n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let (s, c) = (a0 + i as f64 * inc).sin_cos();
            (c, s)
        })
        .collect()
}

/// Every range of `a` is that of `b`, bit for bit.
fn assert_same_bits(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(x.to_bits(), y.to_bits(), "{what}, beam {i}: {x} vs {y}");
    }
}

/// A world of 1 to `most − 1` random circles, segments and boxes.
fn random_world(rng: &mut ChaCha8Rng, most: usize) -> World {
    let mut shapes = Vec::new();
    for _ in 0..rng.gen_range(1..most) {
        let (x, y) = (rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0));
        shapes.push(match rng.gen_range(0..3) {
            0 => Shape::Circle {
                x,
                y,
                r: rng.gen_range(0.05..0.8),
            },
            1 => Shape::Segment(
                (x, y),
                (x + rng.gen_range(-2.0..2.0), y + rng.gen_range(-2.0..2.0)),
            ),
            _ => Shape::Polygon(crate::world::box_corners(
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
#[allow(clippy::needless_range_loop)]
fn sweep_scan_equals_brute_force_on_random_worlds() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for case in 0..300 {
        let w = random_world(&mut rng, 60);
        let rc = RayCaster::new(&w);
        let n = [4usize, 90, 360, 720][case % 4];
        // Full circles and partial fans.
        let span = if case % 3 == 0 {
            std::f64::consts::TAU
        } else {
            rng.gen_range(0.5..6.0)
        };
        let inc = span / n as f64;
        let a0 = rng.gen_range(-7.0..7.0);
        let (ox, oy) = (rng.gen_range(-7.0..7.0), rng.gen_range(-7.0..7.0));
        let dirs = fan_dirs(a0, inc, n);
        let max = rng.gen_range(1.0..15.0);
        let mut out = vec![0.0; n];
        rc.scan((ox, oy), a0, inc, &dirs, max, &mut out);
        for i in 0..n {
            let b = cast_brute(&rc, ox, oy, a0 + i as f64 * inc, max);
            if !(out[i] == b || (out[i] - b).abs() < 1e-9) {
                let a = a0 + i as f64 * inc;
                let (dy, dx) = a.sin_cos();
                for id in 0..rc.primitives() as u32 {
                    let nc = rc.circles.len() as u32;
                    let t = if id < nc {
                        ray_circle(ox, oy, dx, dy, rc.circles[id as usize])
                    } else {
                        ray_segment(ox, oy, dx, dy, rc.segments[(id - nc) as usize])
                    };
                    if (t - b).abs() < 1e-12 {
                        eprintln!(
                            "missed primitive {id} (circles {}): {:?} {:?} origin ({ox}, {oy}) a0 {a0} inc {inc} n {n}",
                            rc.circles.len(),
                            rc.circles.get(id as usize),
                            rc.segments
                                .get(id as usize - rc.circles.len().min(id as usize))
                        );
                    }
                }
            }
            assert!(
                out[i] == b || (out[i] - b).abs() < 1e-9,
                "case {case} beam {i}: sweep {} vs brute {b}",
                out[i]
            );
        }
    }
}

#[test]
fn the_culled_sweep_is_the_baseline_sweep_and_the_portable_build_bit_for_bit() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let barn = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("worlds/barn/world_10.world");
    let mut worlds: Vec<World> = (0..300).map(|_| random_world(&mut rng, 120)).collect();
    // A circle far off makes a large grid, whose single-precision spans round more.
    for w in worlds.iter_mut().step_by(10) {
        w.shapes.push(Shape::Circle {
            x: 1500.0,
            y: -800.0,
            r: 0.3,
        });
    }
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
            let dirs = fan_dirs(a0, inc, n);
            let max = rng.gen_range(1.0..15.0);
            let (mut a, mut b, mut c) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            rc.scan((ox, oy), a0, inc, &dirs, max, &mut a);
            super::sweep_baseline::scan(&rc, (ox, oy), a0, inc, &dirs, max, &mut b);
            // The portable build of the sweep, which `scan` runs on a CPU without AVX2
            // (on one with AVX2, `a` came from the AVX2 build).
            let beams = FanBeams {
                origin: (ox, oy),
                a0,
                inc,
                dirs: &dirs,
                max_m: max,
            };
            rc.scan_with::<false>(&beams, &mut c);
            for (other, name) in [(&b, "the baseline"), (&c, "the portable build")] {
                assert_same_bits(&a, other, &format!("world {case}, against {name}"));
            }
        }
    }
}

#[test]
fn origins_on_the_rim_of_a_circle_far_from_the_grid_corner_scan_as_the_baseline() {
    // Hundreds of metres from the grid's corner, single precision rounds a position by
    // tens of micrometres: an origin that close to a rim is inside the circle or out
    // of it only in double precision.
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let mut circles = vec![(0.0, 0.0, 0.2)];
    for _ in 0..200 {
        circles.push((
            rng.gen_range(395.0..405.0),
            rng.gen_range(295.0..305.0),
            rng.gen_range(0.05..0.8),
        ));
    }
    let rc = RayCaster::new(&World::of_circles("rim", &circles));
    let n = 360;
    let inc = std::f64::consts::TAU / n as f64;
    for case in 0..2000 {
        let (cx, cy, r) = circles[1 + case % 200];
        let a: f64 = rng.gen_range(-3.2..3.2);
        let off = [-3e-5, -1e-5, -1e-6, 0.0, 1e-6, 1e-5, 3e-5][case % 7];
        let (ox, oy) = (cx + (r + off) * a.cos(), cy + (r + off) * a.sin());
        let a0 = rng.gen_range(-4.0..4.0);
        let dirs = fan_dirs(a0, inc, n);
        let (mut out, mut base) = (vec![0.0; n], vec![0.0; n]);
        rc.scan((ox, oy), a0, inc, &dirs, 12.0, &mut out);
        super::sweep_baseline::scan(&rc, (ox, oy), a0, inc, &dirs, 12.0, &mut base);
        assert_same_bits(&out, &base, &format!("case {case}, against the baseline"));
    }
}

#[test]
fn cells_hidden_behind_a_dense_forest_are_skipped_without_changing_a_beam() {
    // Most cells of a dense forest lie behind nearer trees, and the sweep skips them
    // by the circle that holds each cell's circles; near and far from the world's
    // origin, where a bound that is not grown by its rounding would drop a tree.
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    for offset in [0.0, 1e5, 3e6] {
        let circles: Vec<(f64, f64, f64)> = (0..3000)
            .map(|_| {
                (
                    offset + rng.gen_range(-15.0..15.0),
                    rng.gen_range(-15.0..15.0),
                    rng.gen_range(0.03..0.3),
                )
            })
            .collect();
        let rc = RayCaster::new(&World::of_circles("forest", &circles));
        let n = 360;
        let inc = std::f64::consts::TAU / n as f64;
        for case in 0..300 {
            let (ox, oy) = (
                offset + rng.gen_range(-16.0..16.0),
                rng.gen_range(-16.0..16.0),
            );
            let a0 = rng.gen_range(-4.0..4.0);
            let dirs = fan_dirs(a0, inc, n);
            let max = rng.gen_range(2.0..15.0);
            let (mut out, mut base) = (vec![0.0; n], vec![0.0; n]);
            rc.scan((ox, oy), a0, inc, &dirs, max, &mut out);
            super::sweep_baseline::scan(&rc, (ox, oy), a0, inc, &dirs, max, &mut base);
            let what = format!("offset {offset} m, case {case}, against the baseline");
            assert_same_bits(&out, &base, &what);
        }
    }
}

#[test]
fn the_outside_ray_test_is_the_ray_test_from_outside() {
    let mut rng = ChaCha8Rng::seed_from_u64(19);
    for _ in 0..200_000 {
        let c: (f64, f64, f64) = (
            rng.gen_range(-3.0..3.0),
            rng.gen_range(-3.0..3.0),
            rng.gen_range(0.01..1.0),
        );
        let (ox, oy): (f64, f64) = (rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0));
        if (ox - c.0).powi(2) + (oy - c.1).powi(2) <= c.2 * c.2 {
            continue;
        }
        // Beams at random, and beams that graze the rim.
        let a = if rng.gen_bool(0.5) {
            rng.gen_range(-4.0..4.0)
        } else {
            let to = f64::atan2(c.1 - oy, c.0 - ox);
            let d = (c.0 - ox).hypot(c.1 - oy);
            to + (c.2 / d).asin() * rng.gen_range(0.999_999..1.000_001)
        };
        let (dy, dx) = f64::sin_cos(a);
        assert_eq!(
            ray_circle_outside(ox, oy, dx, dy, c).to_bits(),
            ray_circle(ox, oy, dx, dy, c).to_bits(),
            "{c:?} from ({ox}, {oy}) at {a}"
        );
    }
}

#[test]
fn a_world_tens_of_kilometres_wide_gets_a_small_grid_and_the_same_scan() {
    let w = World::of_circles(
        "wide",
        &[(0.0, 0.0, 0.5), (2.0, 0.0, 0.3), (60_000.0, 45_000.0, 1.0)],
    );
    let rc = RayCaster::new(&w);
    assert!(
        rc.grid.nx * rc.grid.ny <= 2049 * 2049,
        "{} x {}",
        rc.grid.nx,
        rc.grid.ny
    );
    let n = 360;
    let inc = std::f64::consts::TAU / n as f64;
    let dirs = fan_dirs(-3.0, inc, n);
    let (mut out, mut base) = (vec![0.0; n], vec![0.0; n]);
    for origin in [(1.0, 0.5), (59_998.0, 45_000.5)] {
        rc.scan(origin, -3.0, inc, &dirs, 12.0, &mut out);
        super::sweep_baseline::scan(&rc, origin, -3.0, inc, &dirs, 12.0, &mut base);
        assert_same_bits(&out, &base, &format!("{origin:?}, against the baseline"));
        assert!(
            out.iter().any(|r| r.is_finite()),
            "{origin:?} sees a circle"
        );
    }
}

#[test]
fn integer_floor_and_ceil_are_floor_and_ceil() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for k in 0..100_000 {
        let x: f64 = match k % 4 {
            0 => rng.gen_range(-1e6..1e6),
            1 => f64::from(rng.gen_range(-1000..1000)),
            2 => f64::from(rng.gen_range(-1000..1000)) + 0.5,
            _ => rng.gen_range(-2.0..2.0),
        };
        for (floor, ceil) in [
            (floor_i64::<false>(x), ceil_i64::<false>(x)),
            (floor_i64::<true>(x), ceil_i64::<true>(x)),
        ] {
            assert_eq!(floor, x.floor() as i64, "{x}");
            assert_eq!(ceil, x.ceil() as i64, "{x}");
        }
    }
    assert_eq!((floor_i64::<false>(-0.0), ceil_i64::<false>(-0.0)), (0, 0));
}

#[test]
fn fast_trig_bounds() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for _ in 0..100_000 {
        let (y, x) = (rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0));
        assert!(
            (fast_atan2(y, x) - f64::atan2(y, x)).abs() < 2e-5,
            "{y} {x}"
        );
        let v: f64 = rng.gen_range(0.0..1.0);
        assert!(fast_asin_upper(v) >= v.asin());
        // Single precision, as the sweep's spans use them: within 1e-6 rad more, far
        // inside the sweep's 1e-4 rad pad.
        let (y32, x32, v32) = (y as f32, x as f32, (v * 0.5) as f32);
        let exact = f64::atan2(y32.into(), x32.into());
        assert!(
            (f64::from(fast_atan2_f32(y32, x32)) - exact).abs() < 2.1e-5,
            "{y32} {x32}"
        );
        assert!(f64::from(asin_upper_small_f32(v32)) >= f64::from(v32).asin() - 1e-6);
    }
}

#[test]
fn axis_aligned_rays_and_empty_worlds() {
    let w = World::of_circles("w", &[(2.0, 0.0, 0.5)]);
    // Four beams from the origin: +x, +y, −x, −y.
    let scan = |rc: &RayCaster, max_m: f64| {
        let inc = std::f64::consts::FRAC_PI_2;
        let dirs: Vec<(f64, f64)> = (0..4)
            .map(|i| (f64::from(i) * inc).sin_cos())
            .map(|(s, c)| (c, s))
            .collect();
        let mut out = vec![0.0; 4];
        rc.scan((0.0, 0.0), 0.0, inc, &dirs, max_m, &mut out);
        out
    };
    let rc = RayCaster::new(&w);
    let out = scan(&rc, 12.0);
    assert!((out[0] - 1.5).abs() < 1e-12, "{out:?}");
    assert_eq!(out[2], f64::INFINITY);
    assert_eq!(scan(&rc, 1.0)[0], f64::INFINITY, "beyond max range");
    let empty = RayCaster::new(&World::default());
    assert!(scan(&empty, 12.0).iter().all(|r| *r == f64::INFINITY));
}
