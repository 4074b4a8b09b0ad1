use super::*;

#[test]
fn the_screened_distance_is_every_shape_measured_bit_for_bit() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for w in 0..200 {
        let n = rng.gen_range(0..40);
        let mut shapes: Vec<Shape> = (0..n)
            .map(|_| Shape::Circle {
                x: rng.gen_range(-5.0..5.0),
                y: rng.gen_range(-5.0..5.0),
                r: rng.gen_range(0.0..0.5),
            })
            .collect();
        // Ties: the same circle twice, and circles of one radius on a lattice.
        if w % 3 == 0 && n > 0 {
            shapes.push(shapes[0].clone());
            for i in 0..5 {
                shapes.push(Shape::Circle {
                    x: 0.15 * f64::from(i),
                    y: 0.0,
                    r: 0.075,
                });
            }
        }
        if w % 4 == 0 {
            shapes.push(Shape::Polygon(vec![(1.0, 1.0), (2.0, 1.0), (2.0, 2.5)]));
            shapes.push(Shape::Segment((-3.0, 0.0), (-3.0, 4.0)));
        }
        let world = World {
            name: String::new(),
            shapes,
        };
        let mut points: Vec<(f64, f64)> = (0..50)
            .map(|_| (rng.gen_range(-6.0..6.0), rng.gen_range(-6.0..6.0)))
            .collect();
        points.extend([(0.075, 0.0), (0.0, 0.0), (f64::NAN, 1.0), (1e300, -1e300)]);
        for (i, (x, y)) in points.into_iter().enumerate() {
            // Near-ties whose estimates and exact distances can order differently:
            // circles of one radius around the point, at one distance in different
            // directions.
            let mut world = world.clone();
            if i % 2 == 0 && x.abs() < 10.0 {
                let rho = rng.gen_range(0.3..3.0);
                for k in 0..12 {
                    let a = rng.gen_range(0.0..std::f64::consts::TAU) + f64::from(k);
                    world.shapes.push(Shape::Circle {
                        x: x + rho * a.cos(),
                        y: y + rho * a.sin(),
                        r: 0.1,
                    });
                }
            }
            let every = world
                .shapes
                .iter()
                .map(|s| shape_distance(s, x, y))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(
                world.distance(x, y).to_bits(),
                every.to_bits(),
                "world {w} at ({x}, {y})"
            );
            assert_eq!(
                DistanceIndex::new(&world).distance(x, y).to_bits(),
                every.to_bits(),
                "the index of world {w} at ({x}, {y})"
            );
        }
    }
}

#[test]
fn toml_world_reads_every_shape() {
    let text = "name = \"t\"\n[[circle]]\nx = 1.0\ny = 2.0\nr = 0.5\n[[box]]\nx = 0.0\ny = 0.0\nsize = [2.0, 1.0]\n[[segment]]\nfrom = [0.0, 5.0]\nto = [1.0, 5.0]\n[[polygon]]\npoints = [[3.0, 3.0], [4.0, 3.0], [3.5, 4.0]]\n";
    let w = World::from_toml(text, Path::new("t.toml")).unwrap();
    assert_eq!(w.shapes.len(), 4);
    assert!((w.distance(1.0, 3.0) - 0.5).abs() < 1e-12);
    assert!((w.distance(0.0, 0.0) + 0.5).abs() < 1e-12, "inside the box");
    assert!((w.distance(0.5, 5.5) - 0.5).abs() < 1e-12);
}

#[test]
fn toml_errors_name_file_line_and_field() {
    let e = World::from_toml(
        "[[circle]]\nx = 1.0\ny = 2.0\nradius = 0.5\n",
        Path::new("w.toml"),
    )
    .unwrap_err();
    let m = e.to_string();
    assert!(m.starts_with("w.toml:"), "{m}");
    assert!(m.contains("radius"), "{m}");
    let e = World::from_toml(
        "[[circle]]\nx = 1.0\ny = 2.0\nr = 0.5\n\n[[circle]]\nx = 1.0\ny = 2.0\nr = -1.0\n",
        Path::new("w.toml"),
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "w.toml:6: circle #2: field `r` = -1 is invalid: valid range is > 0"
    );
    let e = World::from_toml(
        "[[box]]\nx = 1.0\ny = \"a\"\nsize = [1.0, 1.0]\n",
        Path::new("w.toml"),
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("w.toml:3:"), "{e}");
}

#[test]
fn sdf_reads_cylinders_and_boxes_with_poses() {
    let sdf = r#"<sdf version='1.6'><world name='default'>
<model name='ground_plane'><static>1</static><link name='link'><collision name='c'><geometry><plane><normal>0 0 1</normal></plane></geometry></collision></link></model>
<model name='post'><static>1</static><pose frame=''>1 2 0 0 0 0</pose><link name='link'><collision name='c'><geometry><cylinder><radius>0.075</radius><length>1</length></cylinder></geometry></collision></link></model>
<model name='crate'><pose>0 0 0 0 0 1.5707963267948966</pose><link name='l'><pose>1 0 0 0 0 0</pose><collision name='c'><geometry><box><size>2 1 1</size></box></geometry></collision></link></model>
<state world_name='default'><model name='post'><pose frame=''>3 4 0 0 0 0</pose></model></state>
</world></sdf>"#;
    let w = World::from_sdf(sdf, Path::new("x.world")).unwrap();
    assert_eq!(w.shapes.len(), 2);
    assert_eq!(
        w.shapes[0],
        Shape::Circle {
            x: 3.0,
            y: 4.0,
            r: 0.075
        },
        "state pose wins"
    );
    // The link is 1 m along the model's x, which points along world y.
    assert!((w.distance(0.0, 1.0) + 0.5).abs() < 1e-9);
}

#[test]
fn sdf_errors_name_file_line_and_field() {
    let sdf = "<sdf><world name='w'>\n<model name='m'>\n<pose>1 2 zz 0 0 0</pose>\n</model></world></sdf>";
    let e = World::from_sdf(sdf, Path::new("bad.world")).unwrap_err();
    assert!(e.to_string().starts_with("bad.world:3: <pose>"), "{e}");
    let e = World::from_sdf("<sdf><world>\n<model></sdf>", Path::new("bad.world")).unwrap_err();
    assert!(e.to_string().starts_with("bad.world:"), "{e}");
    let sdf = "<sdf><world name='w'><model name='m'><link name='l'><collision name='c'><geometry>\n<cylinder><radius>-1</radius></cylinder></geometry></collision></link></model></world></sdf>";
    let e = World::from_sdf(sdf, Path::new("bad.world")).unwrap_err();
    assert!(
        e.to_string().contains("<radius>") && e.to_string().contains("bad.world:2"),
        "{e}"
    );
}
