use super::grid::tests::params;
use super::*;

#[test]
fn save_and_load_reproduce_map_and_plan() {
    let mut e = Escape::default();
    e.track_goal(
        Point2::new(0.0, 0.0),
        Point2::new(4.0, 0.0),
        true,
        &params(),
    );
    let g = e.grid.as_mut().unwrap();
    for i in 0..30 {
        g.mark(Point2::new(2.0, -1.5 + 0.05 * f64::from(i)));
    }
    g.plan(Point2::new(4.0, 0.0), Point2::new(0.0, 0.0));
    for i in 30..=60 {
        g.mark(Point2::new(2.0, -1.5 + 0.05 * f64::from(i)));
    }
    e.mode = Mode::Escaping;
    let mut bytes = Vec::new();
    e.save(&mut Writer(&mut bytes));
    let load = |b: &[u8]| {
        let mut r = Reader::new(b);
        let e = Escape::load(&mut r)?;
        r.finish().map(|()| e)
    };
    let back = load(&bytes).unwrap();
    let (a, b) = (e.grid.as_ref().unwrap(), back.grid.as_ref().unwrap());
    assert_eq!(a.cost, b.cost, "the plan of the first 30 marks");
    assert_eq!(a.clearance_mm, b.clearance_mm);
    assert_eq!(a.marks, b.marks);
    assert_eq!(back.mode, Mode::Escaping);
    let mut again = Vec::new();
    back.save(&mut Writer(&mut again));
    assert_eq!(bytes, again);
    for cut in [0, 1, bytes.len() / 2, bytes.len() - 1] {
        assert!(load(&bytes[..cut]).is_err(), "cut at {cut}");
    }
    let mut extra = bytes.clone();
    extra.push(0);
    assert!(load(&extra).is_err());
}

#[test]
fn scans_that_wait_give_the_map_of_scans_mapped_at_once() {
    let p = params();
    let lidar = Lidar::with_beams(360);
    let mut table = BeamTable::default();
    table.update(360, &lidar);
    let start = |mode| {
        let mut e = Escape::default();
        e.track_goal(Point2::new(0.0, 0.0), Point2::new(4.0, 0.0), true, &p);
        e.mode = mode;
        e
    };
    // The plain field's escape lets scans wait; an escaping one maps them at once.
    let (mut waits, mut at_once) = (start(Mode::Plain), start(Mode::Escaping));
    // A robot driving along a corridor between walls at y = ±1.2 m, with noise and
    // dropped beams, for more scans than may wait at a time.
    let scans = PENDING_MAX_RANGES / 360 + 40;
    for k in 0..scans {
        let pose = pose2(0.01 * k as f64, 0.0, 0.002 * k as f64);
        let ranges: Vec<f64> = table
            .dirs()
            .iter()
            .enumerate()
            .map(|(i, d)| {
                let sin = pose.rotation.transform_vector(d).y;
                if (i + k) % 29 == 0 || sin.abs() < 0.1 {
                    return f64::INFINITY;
                }
                1.2 / sin.abs() + 0.004 * ((i * 7 + k * 3) % 5) as f64
            })
            .collect();
        for e in [&mut waits, &mut at_once] {
            e.map_scan(&ranges, k as u64, &lidar, &table, pose, MapReach::of(&p));
        }
    }
    let waiting = waits.pending.scans.len();
    assert!(
        waiting > 0 && waiting < scans,
        "{waiting} of {scans} scans wait"
    );
    let bytes = |save: &dyn Fn(&mut Writer<'_>)| {
        let mut out = Vec::new();
        save(&mut Writer(&mut out));
        out
    };
    let state = |e: &Escape| bytes(&|w| e.save(w));
    let map = |e: &Escape| bytes(&|w| e.grid().unwrap().save(w));
    // The saved state holds the whole map (after the mode, its first byte).
    assert_eq!(state(&waits)[1..], state(&at_once)[1..]);
    assert_eq!(waits.pending.scans.len(), waiting, "saving maps a copy");
    waits.flush();
    assert!(waits.pending.scans.is_empty());
    assert_eq!(map(&waits), map(&at_once));
    assert!(waits.grid().unwrap().occupied_count() > 100);
}
