//! The TOML schema of a world file, and the line and field that a TOML error names.

use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TomlWorld {
    #[serde(default)]
    pub(super) name: Option<String>,
    #[serde(default)]
    pub(super) circle: Vec<TomlCircle>,
    #[serde(default, rename = "box")]
    pub(super) boxes: Vec<TomlBox>,
    #[serde(default)]
    pub(super) segment: Vec<TomlSegment>,
    #[serde(default)]
    pub(super) polygon: Vec<TomlPolygon>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TomlCircle {
    pub(super) x: f64,
    pub(super) y: f64,
    pub(super) r: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TomlBox {
    pub(super) x: f64,
    pub(super) y: f64,
    #[serde(default)]
    pub(super) yaw: f64,
    pub(super) size: [f64; 2],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TomlSegment {
    pub(super) from: [f64; 2],
    pub(super) to: [f64; 2],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TomlPolygon {
    pub(super) points: Vec<[f64; 2]>,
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
