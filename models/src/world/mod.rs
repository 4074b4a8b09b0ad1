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

mod distance;
mod schema;
#[cfg(test)]
mod tests;

use distance::nearer_circle;
pub use distance::{
    DistanceIndex, segment_distance, segment_nearest, shape_distance, shape_nearest,
};
use schema::TomlWorld;
pub use schema::{line_of, toml_error};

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

fn stem(path: &Path) -> String {
    path.file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("world")
        .to_string()
}
