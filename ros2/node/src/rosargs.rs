//! The ROS 2 command line, as `rcl` reads it: everything between `--ros-args` and `--` (or
//! the end) is the node's, in the order given.
//!
//! - `-r from:=to` / `--remap from:=to` remaps a topic name (`node:from:=to`: for the node of
//!   that name only); `-r __node:=name` and `-r __ns:=/ns` rename and namespace the node.
//! - `-p name:=value` / `--param name:=value` sets a parameter; the value is read as YAML
//!   (`true`, `3`, `1.5`, `text`).
//! - `--params-file FILE` sets the parameters of the file's sections that match the node
//!   (`/**`, `/**/name`, the node's fully qualified name, or its name in the root
//!   namespace), in the form `node: ros__parameters: {name: value}`; nested maps join
//!   their keys with `.`.
//! - `--log-level LEVEL` and `-e`/`--enclave` are accepted; the node logs to stderr at its
//!   own levels and has no security enclaves.
//!
//! Names resolve as in rclcpp: `~/x` is under the node (`/ns/node/x`), a relative name is
//! under the namespace (`/ns/x`), and a remap rule matches a resolved name.

use std::path::{Path, PathBuf};

use yaml_rust2::{Yaml, YamlLoader};

/// A parameter value, as ROS types it.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// `bool`.
    Bool(bool),
    /// `int64`.
    Integer(i64),
    /// `double`.
    Double(f64),
    /// `string`.
    Text(String),
}

impl Value {
    /// The value as a number, for a Real, Integer or Boolean FMU parameter (an integer
    /// where a double is declared is taken as that double, as a YAML `1` means `1.0`).
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Bool(b) => Some(f64::from(u8::from(*b))),
            Value::Integer(i) => Some(*i as f64),
            Value::Double(d) => Some(*d),
            Value::Text(_) => None,
        }
    }

    /// The value as the YAML of a `-p` argument shows it.
    pub fn show(&self) -> String {
        match self {
            Value::Bool(b) => b.to_string(),
            Value::Integer(i) => i.to_string(),
            Value::Double(d) => format!("{d:?}"),
            Value::Text(s) => format!("'{s}'"),
        }
    }

    /// The ROS type's name, for messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Bool(_) => "bool",
            Value::Integer(_) => "integer",
            Value::Double(_) => "double",
            Value::Text(_) => "string",
        }
    }
}

/// One remap rule.
#[derive(Clone, Debug, PartialEq)]
pub struct Remap {
    /// The node it applies to (`node:from:=to`); `None`: every node.
    pub node: Option<String>,
    /// The name it matches, as written.
    pub from: String,
    /// Its replacement, as written.
    pub to: String,
}

/// Where a parameter value comes from, in command-line order.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamSource {
    /// `-p name:=value`.
    Inline(String, Value),
    /// `--params-file FILE`.
    File(PathBuf),
}

/// The node's ROS arguments.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RosArgs {
    /// `-r from:=to`, in order.
    pub remaps: Vec<Remap>,
    /// `-r __node:=name`.
    pub node_name: Option<String>,
    /// `-r __ns:=/ns`.
    pub namespace: Option<String>,
    /// `-p` and `--params-file`, in order: a later one wins.
    pub params: Vec<ParamSource>,
}

/// A command line that `rcl` would refuse, with the argument and why.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("--ros-args: {0}")]
pub struct ArgError(pub String);

/// Splits `argv` into the program's own arguments and the ROS arguments. Several
/// `--ros-args … --` sections are allowed; the program's arguments keep their order.
pub fn split(argv: impl IntoIterator<Item = String>) -> Result<(Vec<String>, RosArgs), ArgError> {
    let mut own = Vec::new();
    let mut ros = RosArgs::default();
    let mut it = argv.into_iter();
    while let Some(a) = it.next() {
        if a != "--ros-args" {
            own.push(a);
            continue;
        }
        while let Some(r) = it.next() {
            let mut value = |flag: &str| {
                it.next()
                    .ok_or_else(|| ArgError(format!("`{flag}` needs a value")))
            };
            match r.as_str() {
                "--" => break,
                "-r" | "--remap" => ros.remap(&value(&r)?)?,
                "-p" | "--param" => {
                    let s = value(&r)?;
                    let (name, v) = s.split_once(":=").ok_or_else(|| {
                        ArgError(format!("`{r} {s}` is invalid: valid is NAME:=VALUE"))
                    })?;
                    if name.is_empty() {
                        return Err(ArgError(format!("`{r} {s}`: the name is empty")));
                    }
                    ros.params
                        .push(ParamSource::Inline(name.to_string(), parse_value(v)?));
                }
                "--params-file" => ros.params.push(ParamSource::File(value(&r)?.into())),
                "--log-level" | "-e" | "--enclave" => {
                    value(&r)?;
                }
                "--disable-rosout-logs" | "--disable-stdout-logs" | "--enable-stdout-logs" => {}
                other => {
                    return Err(ArgError(format!(
                        "`{other}` is invalid: valid are -r/--remap FROM:=TO, -p/--param \
                         NAME:=VALUE, --params-file FILE, --log-level LEVEL, -e/--enclave \
                         ENCLAVE, and `--` to end the ROS arguments"
                    )));
                }
            }
        }
    }
    Ok((own, ros))
}

impl RosArgs {
    fn remap(&mut self, rule: &str) -> Result<(), ArgError> {
        let (lhs, to) = rule
            .split_once(":=")
            .ok_or_else(|| ArgError(format!("`-r {rule}` is invalid: valid is FROM:=TO")))?;
        let (node, from) = match lhs.split_once(':') {
            Some((n, f)) => (Some(n.to_string()), f),
            None => (None, lhs),
        };
        if from.is_empty() || to.is_empty() {
            return Err(ArgError(format!(
                "`-r {rule}`: both names must be non-empty"
            )));
        }
        match from {
            "__node" | "__name" => {
                check_base_name(to).map_err(|e| ArgError(format!("`-r {rule}`: {e}")))?;
                self.node_name = Some(to.to_string());
            }
            "__ns" => {
                if !to.starts_with('/') {
                    return Err(ArgError(format!(
                        "`-r {rule}`: the namespace must be absolute (start with `/`)"
                    )));
                }
                for tok in to.split('/').skip(1).filter(|t| !t.is_empty()) {
                    check_base_name(tok).map_err(|e| ArgError(format!("`-r {rule}`: {e}")))?;
                }
                self.namespace = Some(to.trim_end_matches('/').to_string());
            }
            _ => self.remaps.push(Remap {
                node,
                from: from.to_string(),
                to: to.to_string(),
            }),
        }
        Ok(())
    }

    /// The parameters for the node `fqn` (e.g. `/robot1/kobuki_navigator`), in order: a
    /// later value of a name wins. A file that cannot be read or parsed is an error naming
    /// it.
    pub fn parameters(&self, fqn: &str) -> Result<Vec<(String, Value)>, ArgError> {
        let mut out = Vec::new();
        for s in &self.params {
            match s {
                ParamSource::Inline(n, v) => out.push((n.clone(), v.clone())),
                ParamSource::File(p) => out.extend(params_file(p, fqn)?),
            }
        }
        Ok(out)
    }
}

/// A ROS name token: letters, digits and underscores, not starting with a digit.
fn check_base_name(s: &str) -> Result<(), String> {
    let ok = !s.is_empty()
        && !s.starts_with(|c: char| c.is_ascii_digit())
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if ok {
        Ok(())
    } else {
        Err(format!(
            "`{s}` is invalid: valid is letters, digits and `_`, not starting with a digit"
        ))
    }
}

/// A `-p` value, read as a YAML scalar.
fn parse_value(s: &str) -> Result<Value, ArgError> {
    let docs = YamlLoader::load_from_str(s)
        .map_err(|e| ArgError(format!("value `{s}` is not YAML: {e}")))?;
    match docs.first() {
        None => Ok(Value::Text(String::new())),
        Some(y) => scalar(y).ok_or_else(|| {
            ArgError(format!(
                "value `{s}` is invalid: valid is a bool, an integer, a double or a string"
            ))
        }),
    }
}

fn scalar(y: &Yaml) -> Option<Value> {
    match y {
        Yaml::Boolean(b) => Some(Value::Bool(*b)),
        Yaml::Integer(i) => Some(Value::Integer(*i)),
        Yaml::Real(_) => y.as_f64().map(Value::Double),
        Yaml::String(s) => Some(Value::Text(s.clone())),
        _ => None,
    }
}

/// True when the params-file key `key` names the node `fqn`.
fn section_matches(key: &str, fqn: &str) -> bool {
    let name = fqn.rsplit('/').next().unwrap_or(fqn);
    key == "/**"
        || key == fqn
        || format!("/{key}") == fqn
        || key.strip_prefix("/**/").is_some_and(|n| n == name)
}

/// The parameters of the sections of the file at `path` that match `fqn`.
fn params_file(path: &Path, fqn: &str) -> Result<Vec<(String, Value)>, ArgError> {
    let shown = path.display();
    let text = std::fs::read_to_string(path)
        .map_err(|e| ArgError(format!("--params-file {shown}: {e}")))?;
    let docs = YamlLoader::load_from_str(&text)
        .map_err(|e| ArgError(format!("--params-file {shown}: not YAML: {e}")))?;
    let mut out = Vec::new();
    for doc in &docs {
        let Yaml::Hash(top) = doc else {
            return Err(ArgError(format!(
                "--params-file {shown}: expected a map of node names"
            )));
        };
        for (k, v) in top {
            let key = k.as_str().unwrap_or_default();
            sections(key, v, fqn, &shown.to_string(), &mut out)?;
        }
    }
    Ok(out)
}

/// Walks `key: v` down to `ros__parameters`, joining namespace keys with `/`.
fn sections(
    key: &str,
    v: &Yaml,
    fqn: &str,
    file: &str,
    out: &mut Vec<(String, Value)>,
) -> Result<(), ArgError> {
    let Yaml::Hash(h) = v else {
        return Err(ArgError(format!(
            "--params-file {file}: `{key}` is not a map"
        )));
    };
    for (k, inner) in h {
        let sub = k.as_str().unwrap_or_default();
        if sub == "ros__parameters" {
            if section_matches(key, fqn) {
                flatten("", inner, file, out)?;
            }
        } else {
            let joined = format!("{}/{}", key.trim_end_matches('/'), sub);
            sections(&joined, inner, fqn, file, out)?;
        }
    }
    Ok(())
}

/// The parameters under `prefix`, nested maps joined with `.`.
fn flatten(
    prefix: &str,
    v: &Yaml,
    file: &str,
    out: &mut Vec<(String, Value)>,
) -> Result<(), ArgError> {
    match v {
        Yaml::Hash(h) => {
            for (k, inner) in h {
                let name = match k {
                    Yaml::String(s) => s.clone(),
                    other => scalar(other).map(|v| v.show()).unwrap_or_default(),
                };
                let full = if prefix.is_empty() {
                    name
                } else {
                    format!("{prefix}.{name}")
                };
                flatten(&full, inner, file, out)?;
            }
            Ok(())
        }
        other => {
            let value = scalar(other).ok_or_else(|| {
                ArgError(format!(
                    "--params-file {file}: `{prefix}` is invalid: valid is a bool, an \
                     integer, a double or a string"
                ))
            })?;
            out.push((prefix.to_string(), value));
            Ok(())
        }
    }
}

/// How the node's names resolve: its name, its namespace and the remap rules.
#[derive(Clone, Debug)]
pub struct Names {
    /// The node's name.
    pub node: String,
    /// Its namespace: `/`, or `/a/b` without a trailing slash.
    pub namespace: String,
    remaps: Vec<Remap>,
}

impl Names {
    /// The names of a node called `node` in `namespace`, after the `__node`, `__ns` and remap
    /// rules of `ros`.
    pub fn new(node: &str, namespace: &str, ros: &RosArgs) -> Self {
        let ns = ros.namespace.as_deref().unwrap_or(namespace);
        let ns = if ns.is_empty() || ns == "/" {
            "/".to_string()
        } else {
            format!("/{}", ns.trim_matches('/'))
        };
        Self {
            node: ros.node_name.clone().unwrap_or_else(|| node.to_string()),
            namespace: ns,
            remaps: ros.remaps.clone(),
        }
    }

    /// The fully qualified node name, e.g. `/robot1/kobuki_navigator`.
    pub fn fqn(&self) -> String {
        self.expand(&self.node)
    }

    /// `name` made absolute, without remapping: `~` is the node, a relative name is under
    /// the namespace.
    pub fn expand(&self, name: &str) -> String {
        let ns = self.namespace.trim_end_matches('/');
        if let Some(rest) = name.strip_prefix('~') {
            format!("{ns}/{}{rest}", self.node)
        } else if name.starts_with('/') {
            name.to_string()
        } else {
            format!("{ns}/{name}")
        }
    }

    /// The topic `name` resolves to: expanded, then the first remap rule for this node whose
    /// expanded `from` equals it.
    pub fn resolve(&self, name: &str) -> String {
        let full = self.expand(name);
        self.remaps
            .iter()
            .filter(|r| r.node.as_deref().is_none_or(|n| n == self.node))
            .find(|r| self.expand(&r.from) == full)
            .map_or(full, |r| self.expand(&r.to))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(str::to_string).collect()
    }

    #[test]
    fn ros_arguments_are_split_from_the_programs_own() {
        let (own, ros) = split(args(
            "node --rate 10 --ros-args -r /cmd_vel:=/commands/velocity -p k_rho:=1.2 \
             -p filter.enabled:=false -p name:=text -p n:=3 -r __node:=nav -r __ns:=/robot1 \
             -- --gains g.json",
        ))
        .unwrap();
        assert_eq!(own, args("node --rate 10 --gains g.json"));
        assert_eq!(ros.node_name.as_deref(), Some("nav"));
        assert_eq!(ros.namespace.as_deref(), Some("/robot1"));
        assert_eq!(
            ros.params,
            vec![
                ParamSource::Inline("k_rho".into(), Value::Double(1.2)),
                ParamSource::Inline("filter.enabled".into(), Value::Bool(false)),
                ParamSource::Inline("name".into(), Value::Text("text".into())),
                ParamSource::Inline("n".into(), Value::Integer(3)),
            ]
        );
        assert_eq!(ros.remaps.len(), 1);
    }

    #[test]
    fn malformed_ros_arguments_say_which_and_why() {
        for (line, says) in [
            ("n --ros-args -p k_rho", "valid is NAME:=VALUE"),
            ("n --ros-args -r cmd_vel", "valid is FROM:=TO"),
            ("n --ros-args -p", "`-p` needs a value"),
            ("n --ros-args --frobnicate", "`--frobnicate` is invalid"),
            ("n --ros-args -r __ns:=robot1", "must be absolute"),
            ("n --ros-args -r __node:=9lives", "`9lives` is invalid"),
            ("n --ros-args -p k:=[1,2]", "valid is a bool"),
        ] {
            let e = split(args(line)).unwrap_err().to_string();
            assert!(e.contains(says), "{line}: {e}");
        }
    }

    #[test]
    fn names_resolve_and_remap_as_in_rclcpp() {
        let (_, ros) = split(args(
            "n --ros-args -r __ns:=/robot1 -r cmd_vel:=/commands/velocity -r \
             other:scan:=/nope -r ~/markers:=viz",
        ))
        .unwrap();
        let n = Names::new("kobuki_navigator", "/", &ros);
        assert_eq!(n.fqn(), "/robot1/kobuki_navigator");
        assert_eq!(n.resolve("cmd_vel"), "/commands/velocity");
        assert_eq!(n.resolve("/cmd_vel"), "/cmd_vel", "absolute: not matched");
        assert_eq!(n.resolve("scan"), "/robot1/scan", "rule of another node");
        assert_eq!(n.resolve("~/markers"), "/robot1/viz");
        assert_eq!(n.resolve("~/plan"), "/robot1/kobuki_navigator/plan");
        let root = Names::new("kobuki_navigator", "/", &RosArgs::default());
        assert_eq!(root.fqn(), "/kobuki_navigator");
        assert_eq!(root.resolve("scan"), "/scan");
    }

    #[test]
    fn a_params_file_gives_the_sections_of_this_node_in_order() {
        let dir = std::env::temp_dir().join(format!("rosargs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("p.yaml");
        std::fs::write(
            &f,
            "/**:\n  ros__parameters:\n    use_sim_time: true\n    k_rho: 0.5\n\
             kobuki_navigator:\n  ros__parameters:\n    k_rho: 1.2\n    lidar:\n      mount:\n        yaw: 3.0\n\
             /robot1:\n  kobuki_navigator:\n    ros__parameters:\n      zeta: 2\n\
             other_node:\n  ros__parameters:\n    k_rho: 9.0\n",
        )
        .unwrap();
        let (_, ros) = split(vec![
            "n".into(),
            "--ros-args".into(),
            "--params-file".into(),
            f.display().to_string(),
            "-p".into(),
            "eta:=0.1".into(),
        ])
        .unwrap();
        let root = ros.parameters("/kobuki_navigator").unwrap();
        assert_eq!(
            root,
            vec![
                ("use_sim_time".into(), Value::Bool(true)),
                ("k_rho".into(), Value::Double(0.5)),
                ("k_rho".into(), Value::Double(1.2)),
                ("lidar.mount.yaw".into(), Value::Double(3.0)),
                ("eta".into(), Value::Double(0.1)),
            ]
        );
        let ns = ros.parameters("/robot1/kobuki_navigator").unwrap();
        assert!(ns.contains(&("zeta".into(), Value::Integer(2))), "{ns:?}");
        assert!(!ns.iter().any(|(_, v)| *v == Value::Double(1.2)), "{ns:?}");
        std::fs::write(&f, "kobuki_navigator: [1, 2]\n").unwrap();
        let e = ros.parameters("/kobuki_navigator").unwrap_err().to_string();
        assert!(e.contains("p.yaml") && e.contains("not a map"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
