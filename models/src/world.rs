//! Worlds: static obstacles in the plane, read from TOML or from Gazebo SDF.
//!
//! # TOML format
//! ```toml
//! name = "two boxes"                      # optional
//! [[circle]]                              # a cylinder seen from above
//! x = 1.0                                 # centre [m]
//! y = 2.0
//! r = 0.3                                 # radius [m]
//! [[box]]                                 # a rectangle
//! x = 2.0                                 # centre [m]
//! y = 0.5
//! yaw = 0.3                               # rotation [rad], default 0
//! size = [0.6, 0.4]                       # full side lengths along its own x, y [m]
//! [[segment]]                             # a thin wall
//! from = [0.0, 0.0]                       # [m]
//! to = [3.0, 0.0]
//! [[polygon]]                             # a closed polygon, ≥ 3 vertices [m]
//! points = [[0.0, 0.0], [1.0, 0.0], [0.5, 1.0]]
//! ```
//! Unknown keys are errors. Every error names the file, the line and the field.
//!
//! # SDF
//! [`World::from_sdf`] reads the static models of a Gazebo world: every `<collision>` with a
//! `<cylinder>` or `<box>` geometry, placed by the model, link and collision `<pose>`s
//! (x y z roll pitch yaw; only x, y, yaw matter in the plane). A pose in the world's
//! `<state>` overrides the model's, as in Gazebo. Other geometry (planes, meshes) is ignored.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::raycast::CircleGrid;

/// An obstacle.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A disc: centre `x`, `y` and radius `r` (m).
    Circle {
        /// Centre x (m).
        x: f64,
        /// Centre y (m).
        y: f64,
        /// Radius (m).
        r: f64,
    },
    /// A closed polygon, vertices (m) in order (boxes become polygons).
    Polygon(Vec<(f64, f64)>),
    /// A thin wall from `a` to `b` (m).
    Segment((f64, f64), (f64, f64)),
}

/// A set of static obstacles.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct World {
    /// A name for reports.
    pub name: String,
    /// The obstacles.
    pub shapes: Vec<Shape>,
}

/// What can be wrong with a world or scenario file: it cannot be read, or it is malformed.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is malformed; the message names the line and the field.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong, naming the field.
        message: String,
    },
}

/// What can be wrong with a world file.
pub type WorldError = FileError;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlWorld {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    circle: Vec<TomlCircle>,
    #[serde(default, rename = "box")]
    boxes: Vec<TomlBox>,
    #[serde(default)]
    segment: Vec<TomlSegment>,
    #[serde(default)]
    polygon: Vec<TomlPolygon>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlCircle {
    x: f64,
    y: f64,
    r: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlBox {
    x: f64,
    y: f64,
    #[serde(default)]
    yaw: f64,
    size: [f64; 2],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlSegment {
    from: [f64; 2],
    to: [f64; 2],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlPolygon {
    points: Vec<[f64; 2]>,
}

/// The 1-based line of byte offset `at` in `text`.
pub fn line_of(text: &str, at: usize) -> usize {
    text[..at.min(text.len())]
        .bytes()
        .filter(|b| *b == b'\n')
        .count()
        + 1
}

/// A TOML error as (line, message). When the message does not name a field, the key on the
/// error's line is named: `field `goal`: invalid length 2, …`.
pub fn toml_error(text: &str, e: &toml::de::Error) -> (usize, String) {
    let line = e.span().map_or(1, |s| line_of(text, s.start));
    let message = e.message().to_string();
    let key = text
        .lines()
        .nth(line - 1)
        .and_then(|l| l.split_once('='))
        .map(|(k, _)| k.trim())
        .filter(|k| !k.is_empty() && !k.starts_with('[') && !message.contains('`'));
    match key {
        Some(k) => (line, format!("field `{k}`: {message}")),
        None => (line, message),
    }
}

/// The corners of a box centred at (x, y) with yaw and full sides (sx, sy).
pub fn box_corners(x: f64, y: f64, yaw: f64, sx: f64, sy: f64) -> Vec<(f64, f64)> {
    let (s, c) = yaw.sin_cos();
    [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .iter()
        .map(|(u, v)| {
            let (px, py) = (0.5 * sx * u, 0.5 * sy * v);
            (x + c * px - s * py, y + s * px + c * py)
        })
        .collect()
}

impl World {
    /// A world of circles, each (x, y, r) (m).
    pub fn of_circles(name: &str, circles: &[(f64, f64, f64)]) -> World {
        World {
            name: name.into(),
            shapes: circles
                .iter()
                .map(|&(x, y, r)| Shape::Circle { x, y, r })
                .collect(),
        }
    }

    /// Reads a world from a `.toml` file, or a Gazebo SDF `.world`/`.sdf` file.
    pub fn load(path: &Path) -> Result<World, WorldError> {
        let text = std::fs::read_to_string(path).map_err(|source| WorldError::Io {
            path: path.into(),
            source,
        })?;
        match path.extension().and_then(|e| e.to_str()) {
            Some("world" | "sdf") => Self::from_sdf(&text, path),
            _ => Self::from_toml(&text, path),
        }
    }

    /// Parses the TOML format (module docs). `path` is for messages and the default name.
    pub fn from_toml(text: &str, path: &Path) -> Result<World, WorldError> {
        let err = |line: usize, message: String| WorldError::Parse {
            path: path.into(),
            line,
            message,
        };
        let w: TomlWorld = toml::from_str(text).map_err(|e| {
            let (line, message) = toml_error(text, &e);
            err(line, message)
        })?;
        // Lines of the n-th table of each kind, for value errors found after parsing.
        let table_line = |kind: &str, n: usize| {
            let header = format!("[[{kind}]]");
            text.match_indices(&header)
                .nth(n)
                .map_or(1, |(at, _)| line_of(text, at))
        };
        let mut shapes = Vec::new();
        for (n, c) in w.circle.iter().enumerate() {
            if !(c.x.is_finite() && c.y.is_finite()) {
                return Err(err(
                    table_line("circle", n),
                    format!("circle #{}: field `x`/`y` must be finite", n + 1),
                ));
            }
            if !(c.r.is_finite() && c.r > 0.0) {
                return Err(err(
                    table_line("circle", n),
                    format!(
                        "circle #{}: field `r` = {} is invalid: valid range is > 0",
                        n + 1,
                        c.r
                    ),
                ));
            }
            shapes.push(Shape::Circle {
                x: c.x,
                y: c.y,
                r: c.r,
            });
        }
        for (n, b) in w.boxes.iter().enumerate() {
            if !(b.size[0] > 0.0 && b.size[1] > 0.0 && b.size.iter().all(|v| v.is_finite())) {
                return Err(err(
                    table_line("box", n),
                    format!(
                        "box #{}: field `size` = {:?} is invalid: both sides must be > 0",
                        n + 1,
                        b.size
                    ),
                ));
            }
            if !(b.x.is_finite() && b.y.is_finite() && b.yaw.is_finite()) {
                return Err(err(
                    table_line("box", n),
                    format!("box #{}: fields `x`, `y`, `yaw` must be finite", n + 1),
                ));
            }
            shapes.push(Shape::Polygon(box_corners(
                b.x, b.y, b.yaw, b.size[0], b.size[1],
            )));
        }
        for (n, s) in w.segment.iter().enumerate() {
            if !s.from.iter().chain(&s.to).all(|v| v.is_finite()) || s.from == s.to {
                return Err(err(
                    table_line("segment", n),
                    format!(
                        "segment #{}: fields `from`, `to` must be finite and distinct",
                        n + 1
                    ),
                ));
            }
            shapes.push(Shape::Segment((s.from[0], s.from[1]), (s.to[0], s.to[1])));
        }
        for (n, p) in w.polygon.iter().enumerate() {
            if p.points.len() < 3 || !p.points.iter().flatten().all(|v| v.is_finite()) {
                return Err(err(
                    table_line("polygon", n),
                    format!(
                        "polygon #{}: field `points` needs at least 3 finite vertices, found {}",
                        n + 1,
                        p.points.len()
                    ),
                ));
            }
            shapes.push(Shape::Polygon(
                p.points.iter().map(|q| (q[0], q[1])).collect(),
            ));
        }
        Ok(World {
            name: w.name.unwrap_or_else(|| stem(path)),
            shapes,
        })
    }

    /// Parses a Gazebo SDF world (module docs).
    pub fn from_sdf(text: &str, path: &Path) -> Result<World, WorldError> {
        let err = |line: usize, message: String| WorldError::Parse {
            path: path.into(),
            line,
            message,
        };
        let doc = roxmltree::Document::parse(text)
            .map_err(|e| err(e.pos().row as usize, e.to_string()))?;
        let line = |n: roxmltree::Node| doc.text_pos_at(n.range().start).row as usize;
        let world = doc
            .descendants()
            .find(|n| n.has_tag_name("world"))
            .ok_or_else(|| err(1, "no <world> element".into()))?;
        let pose_of = |n: roxmltree::Node| -> Result<(f64, f64, f64), WorldError> {
            match n.children().find(|c| c.has_tag_name("pose")) {
                None => Ok((0.0, 0.0, 0.0)),
                Some(p) => {
                    let t = p.text().unwrap_or("");
                    let v: Result<Vec<f64>, _> =
                        t.split_whitespace().map(str::parse::<f64>).collect();
                    match v {
                        Ok(v) if v.len() == 6 && v.iter().all(|x| x.is_finite()) => {
                            Ok((v[0], v[1], v[5]))
                        }
                        _ => Err(err(
                            line(p),
                            format!(
                                "<pose> = \"{}\" is invalid: expected 6 finite numbers (x y z roll pitch yaw)",
                                t.trim()
                            ),
                        )),
                    }
                }
            }
        };
        let compose = |a: (f64, f64, f64), b: (f64, f64, f64)| {
            let (s, c) = a.2.sin_cos();
            (a.0 + c * b.0 - s * b.1, a.1 + s * b.0 + c * b.1, a.2 + b.2)
        };
        let number = |n: roxmltree::Node, tag: &str| -> Result<Vec<f64>, WorldError> {
            let t = n.text().unwrap_or("");
            let v: Result<Vec<f64>, _> = t.split_whitespace().map(str::parse::<f64>).collect();
            match v {
                Ok(v) if !v.is_empty() && v.iter().all(|x| x.is_finite() && *x > 0.0) => Ok(v),
                _ => Err(err(
                    line(n),
                    format!(
                        "<{tag}> = \"{}\" is invalid: expected positive numbers",
                        t.trim()
                    ),
                )),
            }
        };
        // Poses from <state>, which Gazebo applies over the models' own.
        let mut state_pose = std::collections::HashMap::new();
        if let Some(state) = world.children().find(|c| c.has_tag_name("state")) {
            for m in state.children().filter(|c| c.has_tag_name("model")) {
                if let Some(name) = m.attribute("name") {
                    state_pose.insert(name.to_string(), pose_of(m)?);
                }
            }
        }
        let mut shapes = Vec::new();
        for model in world.children().filter(|c| c.has_tag_name("model")) {
            let name = model.attribute("name").unwrap_or("");
            let mpose = match state_pose.get(name) {
                Some(p) => *p,
                None => pose_of(model)?,
            };
            for link in model.children().filter(|c| c.has_tag_name("link")) {
                let lpose = compose(mpose, pose_of(link)?);
                for col in link.children().filter(|c| c.has_tag_name("collision")) {
                    let cpose = compose(lpose, pose_of(col)?);
                    let Some(geom) = col.children().find(|c| c.has_tag_name("geometry")) else {
                        continue;
                    };
                    for g in geom.children().filter(|c| c.is_element()) {
                        match g.tag_name().name() {
                            "cylinder" => {
                                let r =
                                    g.children().find(|c| c.has_tag_name("radius")).ok_or_else(
                                        || err(line(g), "<cylinder> has no <radius>".into()),
                                    )?;
                                let r = number(r, "radius")?[0];
                                shapes.push(Shape::Circle {
                                    x: cpose.0,
                                    y: cpose.1,
                                    r,
                                });
                            }
                            "box" => {
                                let s = g
                                    .children()
                                    .find(|c| c.has_tag_name("size"))
                                    .ok_or_else(|| err(line(g), "<box> has no <size>".into()))?;
                                let v = number(s, "size")?;
                                if v.len() != 3 {
                                    return Err(err(
                                        line(s),
                                        format!(
                                            "<size> has {} numbers: expected 3 (x y z)",
                                            v.len()
                                        ),
                                    ));
                                }
                                shapes.push(Shape::Polygon(box_corners(
                                    cpose.0, cpose.1, cpose.2, v[0], v[1],
                                )));
                            }
                            _ => {}
                        }
                    }
                }
            }
        }
        Ok(World {
            name: stem(path),
            shapes,
        })
    }

    /// Axis-aligned bounds of all obstacles, `(min_x, min_y, max_x, max_y)` (m).
    pub fn bounds(&self) -> Option<(f64, f64, f64, f64)> {
        let mut b: Option<(f64, f64, f64, f64)> = None;
        let mut grow = |x0: f64, y0: f64, x1: f64, y1: f64| {
            b = Some(match b {
                None => (x0, y0, x1, y1),
                Some(o) => (o.0.min(x0), o.1.min(y0), o.2.max(x1), o.3.max(y1)),
            });
        };
        for s in &self.shapes {
            match s {
                Shape::Circle { x, y, r } => grow(x - r, y - r, x + r, y + r),
                Shape::Polygon(p) => p.iter().for_each(|&(x, y)| grow(x, y, x, y)),
                Shape::Segment(a, b) => {
                    grow(a.0, a.1, a.0, a.1);
                    grow(b.0, b.1, b.0, b.1);
                }
            }
        }
        b
    }

    /// Distance from point (x, y) (m) to the nearest obstacle surface; negative inside a
    /// circle or polygon. `+inf` in an empty world.
    ///
    /// The simulation asks this at every step, so a circle is first estimated by a square
    /// root, within a few ulps of libm's `hypot` and far cheaper, and measured by
    /// [`shape_distance`] only when the estimate, less a thousand times its error, is below
    /// the nearest distance measured so far: a circle left out cannot be nearer, so the
    /// answer is the same bits as measuring every shape.
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        self.shapes.iter().fold(f64::INFINITY, |best, s| match s {
            Shape::Circle { x: cx, y: cy, r } => nearer_circle(best, (*cx, *cy, *r), x, y),
            _ => best.min(shape_distance(s, x, y)),
        })
    }
}

/// `best` (m), or the distance from (x, y) to circle `c` = (x, y, r) (m) when that is less:
/// estimated first by a square root, within a few ulps of libm's `hypot`, and measured by
/// [`shape_distance`] only when the estimate, less a thousand times its error, is below
/// `best`.
#[inline(always)]
fn nearer_circle(best: f64, (cx, cy, r): (f64, f64, f64), x: f64, y: f64) -> f64 {
    let (dx, dy) = (x - cx, y - cy);
    // |estimate − exact| ≤ 1e-15 · (|dx| + |dy| + |r|). A non-finite estimate (NaN, or an
    // overflow beyond 1e154 m) is measured.
    let estimate = (dx * dx + dy * dy).sqrt() - r;
    let margin = 1e-12 * (1.0 + estimate.abs() + dx.abs() + dy.abs() + r.abs());
    if estimate.is_finite() && estimate - margin > best {
        return best;
    }
    best.min(shape_distance(&Shape::Circle { x: cx, y: cy, r }, x, y))
}

/// Side of a [`DistanceIndex`]'s grid cells (m): a query measures the circles of the cells
/// nearest its point first, and stops at the first ring that cannot hold a nearer one.
const DISTANCE_CELL_M: f64 = 1.0;

/// A world prepared for many [`World::distance`] queries, with the same answers bit for bit:
/// its circles bucketed by the cells of a grid of their centres and visited nearest cells
/// first, so that a query stops once no circle left can come nearer than the nearest
/// measured. The other shapes are measured at every query.
#[derive(Clone, Debug)]
pub struct DistanceIndex {
    circles: CircleGrid,
    others: Vec<Shape>,
}

impl DistanceIndex {
    /// The index of `world`'s shapes.
    pub fn new(world: &World) -> Self {
        let circles: Vec<(f64, f64, f64)> = world
            .shapes
            .iter()
            .filter_map(|s| match s {
                Shape::Circle { x, y, r } => Some((*x, *y, *r)),
                _ => None,
            })
            .collect();
        Self {
            circles: CircleGrid::new(&circles, DISTANCE_CELL_M),
            others: world
                .shapes
                .iter()
                .filter(|s| !matches!(s, Shape::Circle { .. }))
                .cloned()
                .collect(),
        }
    }

    /// [`World::distance`]: from point (x, y) (m) to the nearest obstacle surface; negative
    /// inside a circle or polygon, `+inf` in an empty world.
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        let mut best = self
            .others
            .iter()
            .fold(f64::INFINITY, |best, s| best.min(shape_distance(s, x, y)));
        let g = &self.circles;
        // Far off (or at a non-finite point), cell indices would overflow: every circle.
        if !(x.abs() < 1e9 && y.abs() < 1e9) {
            return g.all().iter().fold(best, |b, &c| nearer_circle(b, c, x, y));
        }
        if g.is_empty() {
            return best;
        }
        let (home, k_min, k_max) = g.rings_around(x, y);
        for k in k_min..=k_max {
            // The point lies in cell `home`, or within rounding of it: the bound holds
            // within its rounding.
            let bound = g.ring_floor_m(k);
            if bound - 1e-9 * (1.0 + bound.abs() + x.abs() + y.abs()) > best {
                break;
            }
            for (ix, iy) in g.ring(home, k) {
                for &c in g.cell(ix, iy) {
                    best = nearer_circle(best, c, x, y);
                }
            }
        }
        best
    }
}

/// The point of segment a–b nearest to (x, y).
pub fn segment_nearest(a: (f64, f64), b: (f64, f64), x: f64, y: f64) -> (f64, f64) {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((x - a.0) * dx + (y - a.1) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a.0 + t * dx, a.1 + t * dy)
}

/// The point of a shape's boundary nearest to (x, y).
pub fn shape_nearest(s: &Shape, x: f64, y: f64) -> (f64, f64) {
    match s {
        Shape::Circle { x: cx, y: cy, r } => {
            let d = (x - cx).hypot(y - cy);
            if d > 0.0 {
                (cx + r * (x - cx) / d, cy + r * (y - cy) / d)
            } else {
                (cx + r, *cy)
            }
        }
        Shape::Segment(a, b) => segment_nearest(*a, *b, x, y),
        Shape::Polygon(p) => (0..p.len())
            .map(|i| segment_nearest(p[i], p[(i + 1) % p.len()], x, y))
            .min_by(|u, v| {
                (u.0 - x)
                    .hypot(u.1 - y)
                    .total_cmp(&(v.0 - x).hypot(v.1 - y))
            })
            .unwrap_or((x, y)),
    }
}

/// Distance from (x, y) to a segment.
pub fn segment_distance(a: (f64, f64), b: (f64, f64), x: f64, y: f64) -> f64 {
    let (px, py) = segment_nearest(a, b, x, y);
    (x - px).hypot(y - py)
}

/// Signed distance from (x, y) to one shape: negative inside.
pub fn shape_distance(s: &Shape, x: f64, y: f64) -> f64 {
    match s {
        Shape::Circle { x: cx, y: cy, r } => (x - cx).hypot(y - cy) - r,
        Shape::Segment(a, b) => segment_distance(*a, *b, x, y),
        Shape::Polygon(p) => {
            let n = p.len();
            let mut d = f64::INFINITY;
            let mut inside = false;
            for i in 0..n {
                let (a, b) = (p[i], p[(i + 1) % n]);
                d = d.min(segment_distance(a, b, x, y));
                if (a.1 > y) != (b.1 > y) && x < a.0 + (y - a.1) * (b.0 - a.0) / (b.1 - a.1) {
                    inside = !inside;
                }
            }
            if inside { -d } else { d }
        }
    }
}

fn stem(path: &Path) -> String {
    path.file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("world")
        .to_string()
}

#[cfg(test)]
mod tests {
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
}
