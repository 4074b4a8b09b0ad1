//! The node's ROS parameters: every FMU parameter by its FMU name, and the node's own
//! settings, each with its type, range, description and whether it may change at run time,
//! served through the six `rcl_interfaces` parameter services as rclcpp serves them.
//!
//! An FMU parameter of FMI variability `fixed` (the robot's and the lidar's geometry) is
//! read-only once the node runs: it is set at start (`--ros-args -p`, `--params-file`). A
//! `tunable` one is set on the running FMU when the request arrives, so it acts from the
//! next tick; the FMU checks the value, and a refused one is answered with the FMU's
//! message while the FMU keeps its value.

use std::collections::BTreeMap;

use anyhow::Result;
use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces as srv;
use ros2_client::service::{Server, ServiceMapping};
use ros2_client::{Name, Node, QosProfile, ServiceTypeName};

use crate::rosargs::Value;

/// A parameter's type and valid values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// `double` in `[min, max]`.
    Double {
        /// Smallest valid value.
        min: f64,
        /// Largest valid value.
        max: f64,
    },
    /// `integer` in `[min, max]`.
    Integer {
        /// Smallest valid value.
        min: i64,
        /// Largest valid value.
        max: i64,
    },
    /// `bool`.
    Bool,
    /// `string`.
    Text,
}

/// Who acts on a parameter's value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Owner {
    /// The FMU: the parameter of that name.
    Fmu,
    /// The node itself.
    Node,
}

/// One ROS parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// Its name: the FMU variable's, or the node setting's.
    pub name: String,
    /// Its type and range.
    pub kind: Kind,
    /// What it is, with its unit.
    pub description: String,
    /// Set only at start.
    pub read_only: bool,
    /// Its value now.
    pub value: Value,
    /// Who acts on it.
    pub owner: Owner,
}

impl Param {
    /// `v` as this parameter's type, or why it is refused: another type, or, for the
    /// node's own settings, outside the range (the FMU checks the ranges of its own).
    pub fn accept(&self, v: &Value) -> Result<Value, String> {
        let typed = match (self.kind, v) {
            (Kind::Double { .. }, Value::Double(_) | Value::Integer(_)) => {
                Value::Double(v.as_f64().unwrap_or(f64::NAN))
            }
            (Kind::Integer { .. }, Value::Integer(_))
            | (Kind::Bool, Value::Bool(_))
            | (Kind::Text, Value::Text(_)) => v.clone(),
            _ => {
                return Err(format!(
                    "parameter `{}` = {} ({}) is invalid: valid is {}",
                    self.name,
                    v.show(),
                    v.type_name(),
                    self.valid()
                ));
            }
        };
        if self.owner == Owner::Node {
            let inside = match (self.kind, &typed) {
                (Kind::Double { min, max }, Value::Double(d)) => *d >= min && *d <= max,
                (Kind::Integer { min, max }, Value::Integer(i)) => *i >= min && *i <= max,
                _ => true,
            };
            if !inside {
                return Err(format!(
                    "parameter `{}` = {} is invalid: valid is {}",
                    self.name,
                    typed.show(),
                    self.valid()
                ));
            }
        }
        Ok(typed)
    }

    /// The valid values in words.
    fn valid(&self) -> String {
        match self.kind {
            Kind::Double { min, max } => format!("a double in [{min}, {max}]"),
            Kind::Integer { min, max } => format!("an integer in [{min}, {max}]"),
            Kind::Bool => "a bool".into(),
            Kind::Text => "a string".into(),
        }
    }

    /// The `rcl_interfaces/msg/ParameterDescriptor`.
    pub fn descriptor(&self) -> raw::ParameterDescriptor {
        let (floating_point_range, integer_range) = match self.kind {
            Kind::Double { min, max } => (
                vec![raw::FloatingPointRange {
                    from_value: min,
                    to_value: max,
                    step: 0.0,
                }],
                vec![],
            ),
            Kind::Integer { min, max } => (
                vec![],
                vec![raw::IntegerRange {
                    from_value: min,
                    to_value: max,
                    step: 1,
                }],
            ),
            Kind::Bool | Kind::Text => (vec![], vec![]),
        };
        raw::ParameterDescriptor {
            name: self.name.clone(),
            r#type: type_code(self.kind),
            description: self.description.clone(),
            additional_constraints: if self.read_only {
                "read-only while the node runs: set it at start with --ros-args -p or \
                 --params-file"
                    .into()
            } else {
                String::new()
            },
            read_only: self.read_only,
            dynamic_typing: false,
            floating_point_range,
            integer_range,
        }
    }
}

fn type_code(kind: Kind) -> u8 {
    match kind {
        Kind::Bool => raw::ParameterType::BOOL,
        Kind::Integer { .. } => raw::ParameterType::INTEGER,
        Kind::Double { .. } => raw::ParameterType::DOUBLE,
        Kind::Text => raw::ParameterType::STRING,
    }
}

/// `v` on the wire.
pub fn to_raw(v: &Value) -> raw::ParameterValue {
    let mut r = raw::ParameterValue {
        ptype: raw::ParameterType::NOT_SET,
        boolean_value: false,
        int_value: 0,
        double_value: 0.0,
        string_value: String::new(),
        byte_array: vec![],
        bool_array: vec![],
        int_array: vec![],
        double_array: vec![],
        string_array: vec![],
    };
    match v {
        Value::Bool(b) => (r.ptype, r.boolean_value) = (raw::ParameterType::BOOL, *b),
        Value::Integer(i) => (r.ptype, r.int_value) = (raw::ParameterType::INTEGER, *i),
        Value::Double(d) => (r.ptype, r.double_value) = (raw::ParameterType::DOUBLE, *d),
        Value::Text(s) => (r.ptype, r.string_value) = (raw::ParameterType::STRING, s.clone()),
    }
    r
}

/// The value on the wire, or why it has none of the four types the node has.
pub fn from_raw(r: &raw::ParameterValue) -> Result<Value, String> {
    match r.ptype {
        raw::ParameterType::BOOL => Ok(Value::Bool(r.boolean_value)),
        raw::ParameterType::INTEGER => Ok(Value::Integer(r.int_value)),
        raw::ParameterType::DOUBLE => Ok(Value::Double(r.double_value)),
        raw::ParameterType::STRING => Ok(Value::Text(r.string_value.clone())),
        raw::ParameterType::NOT_SET => Err("its parameters cannot be undeclared".into()),
        t => Err(format!(
            "type code {t} (an array) is invalid: valid are bool, integer, double and string"
        )),
    }
}

/// Every parameter of the node, by name.
#[derive(Clone, Debug, Default)]
pub struct Table {
    params: BTreeMap<String, Param>,
}

impl Table {
    /// A table of `params`; a later one of the same name replaces an earlier one.
    pub fn new(params: impl IntoIterator<Item = Param>) -> Self {
        Self {
            params: params.into_iter().map(|p| (p.name.clone(), p)).collect(),
        }
    }

    /// The parameter `name`.
    pub fn get(&self, name: &str) -> Option<&Param> {
        self.params.get(name)
    }

    /// Every parameter, by name.
    pub fn iter(&self) -> impl Iterator<Item = &Param> {
        self.params.values()
    }

    /// `v` as the value of `name`, or why not: an unknown name (the message lists a few
    /// valid ones), another type, a read-only parameter (when `running`), or a node
    /// setting out of range.
    pub fn check(&self, name: &str, v: &Value, running: bool) -> Result<Value, String> {
        let p = self.params.get(name).ok_or_else(|| {
            format!(
                "parameter `{name}` is not declared: valid are the FMU's parameters (e.g. \
                 k_rho, lidar.mount.yaw, robot.latency) and the node's ({})",
                self.iter()
                    .filter(|p| p.owner == Owner::Node)
                    .map(|p| p.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })?;
        if running && p.read_only {
            return Err(format!(
                "parameter `{name}` is read-only while the node runs: set it at start with \
                 --ros-args -p {name}:=VALUE or --params-file"
            ));
        }
        p.accept(v)
    }

    /// Stores `v` (already checked) as the value of `name`.
    pub fn store(&mut self, name: &str, v: Value) {
        if let Some(p) = self.params.get_mut(name) {
            p.value = v;
        }
    }

    /// `ListParameters`, as rclcpp answers it: with no prefixes, the names with fewer than
    /// `depth` dots (0: all); else the names equal to or under a prefix within `depth`
    /// further levels.
    fn list(&self, prefixes: &[String], depth: u64) -> srv::ListParametersResult {
        let within = |rest: &str| depth == 0 || (rest.matches('.').count() as u64) < depth;
        let mut names = Vec::new();
        let mut namespaces: Vec<String> = Vec::new();
        for name in self.params.keys() {
            let hit = if prefixes.is_empty() {
                within(name)
            } else {
                prefixes.iter().any(|p| {
                    name == p
                        || name
                            .strip_prefix(p.as_str())
                            .and_then(|r| r.strip_prefix('.'))
                            .is_some_and(within)
                })
            };
            if hit {
                names.push(name.clone());
                if let Some((ns, _)) = name.rsplit_once('.')
                    && !namespaces.iter().any(|n| n == ns)
                {
                    namespaces.push(ns.to_string());
                }
            }
        }
        srv::ListParametersResult {
            names,
            prefixes: namespaces,
        }
    }
}

/// The six parameter services of one node, and its `/parameter_events` publisher.
pub struct Services {
    get: Server<srv::GetParametersRequest, srv::GetParametersResponse>,
    types: Server<srv::GetParameterTypesRequest, srv::GetParameterTypesResponse>,
    set: Server<srv::SetParametersRequest, srv::SetParametersResponse>,
    set_atomically: Server<srv::SetParametersRequest, srv::SetParametersAtomicallyResponse>,
    list: Server<srv::ListParametersRequest, srv::ListParametersResponse>,
    describe: Server<srv::DescribeParametersRequest, srv::DescribeParametersResponse>,
    events: ros2_client::Publisher<crate::msgs::ParameterEvent>,
    fqn: String,
}

/// Services: reliable, volatile, as rclcpp's `rmw_qos_profile_services_default`.
fn service_qos() -> QosProfile {
    crate::dds::reliable_qos()
}

impl Services {
    /// The services of the node `fqn` (e.g. `/kobuki_navigator`): `<fqn>/get_parameters` and
    /// the others.
    pub fn new(node: &mut Node, fqn: &str) -> Result<Self> {
        fn server<Q, P>(node: &mut Node, fqn: &str, service: &str, ty: &str) -> Result<Server<Q, P>>
        where
            Q: ros2_client::Message + Clone + 'static,
            P: ros2_client::Message + 'static,
        {
            let name = Name::new(fqn, service)
                .map_err(|e| anyhow::anyhow!("service name {fqn}/{service}: {e:?}"))?;
            node.create_server(
                ServiceMapping::Enhanced,
                &name,
                &ServiceTypeName::new("rcl_interfaces", ty),
                service_qos(),
                service_qos(),
            )
            .map_err(|e| anyhow::anyhow!("service {fqn}/{service}: {e:?}"))
        }
        let events = crate::dds::publisher::<crate::msgs::ParameterEvent>(
            node,
            ros2_control_loop::recording::PARAMETER_EVENTS,
            &crate::dds::reliable_qos(),
        )?;
        Ok(Self {
            get: server(node, fqn, "get_parameters", "GetParameters")?,
            types: server(node, fqn, "get_parameter_types", "GetParameterTypes")?,
            set: server(node, fqn, "set_parameters", "SetParameters")?,
            set_atomically: server(
                node,
                fqn,
                "set_parameters_atomically",
                "SetParametersAtomically",
            )?,
            list: server(node, fqn, "list_parameters", "ListParameters")?,
            describe: server(node, fqn, "describe_parameters", "DescribeParameters")?,
            events,
            fqn: fqn.to_string(),
        })
    }

    /// Answers every request that has arrived. A set is checked by `table`, then applied by
    /// `apply` (which may refuse it, e.g. the FMU), then stored and announced on
    /// `/parameter_events`. `stamp` stamps the events. Returns the event announced, if any
    /// parameter was set.
    pub fn poll(
        &self,
        table: &mut Table,
        stamp: crate::msgs::Time,
        apply: &mut dyn FnMut(&Param, &Value) -> Result<(), String>,
    ) -> Option<crate::msgs::ParameterEvent> {
        let mut changed = Vec::new();
        serve(&self.get, |req| srv::GetParametersResponse {
            values: req
                .names
                .iter()
                .map(|n| match table.get(n) {
                    Some(p) => to_raw(&p.value),
                    None => raw::ParameterValue {
                        ptype: raw::ParameterType::NOT_SET,
                        ..to_raw(&Value::Bool(false))
                    },
                })
                .collect(),
        });
        serve(&self.types, |req| srv::GetParameterTypesResponse {
            values: req
                .names
                .iter()
                .map(|n| {
                    table
                        .get(n)
                        .map_or(raw::ParameterType::NOT_SET, |p| type_code(p.kind))
                })
                .collect(),
        });
        serve(&self.list, |req| srv::ListParametersResponse {
            result: table.list(&req.prefixes, req.depth),
        });
        serve(&self.describe, |req| srv::DescribeParametersResponse {
            values: req
                .names
                .iter()
                .map(|n| match table.get(n) {
                    Some(p) => p.descriptor(),
                    None => raw::ParameterDescriptor {
                        name: n.clone(),
                        r#type: raw::ParameterType::NOT_SET,
                        description: String::new(),
                        additional_constraints: String::new(),
                        read_only: false,
                        dynamic_typing: false,
                        floating_point_range: vec![],
                        integer_range: vec![],
                    },
                })
                .collect(),
        });
        serve(&self.set, |req| {
            let mut results = Vec::new();
            for p in &req.parameter {
                let r = from_raw(&p.value)
                    .map_err(|e| format!("parameter `{}`: {e}", p.name))
                    .and_then(|v| table.check(&p.name, &v, true))
                    .and_then(|v| apply_checked(table, &p.name, v, apply));
                if r.is_ok() {
                    changed.push(p.name.clone());
                }
                results.push(result(r));
            }
            srv::SetParametersResponse { results }
        });
        serve(&self.set_atomically, |req| {
            // All are checked before any is applied; the FMU's own check comes with the
            // apply, so a refusal there leaves the ones before it applied.
            let checked: Result<Vec<_>, String> = req
                .parameter
                .iter()
                .map(|p| {
                    let v = from_raw(&p.value).map_err(|e| format!("`{}`: {e}", p.name))?;
                    table.check(&p.name, &v, true).map(|v| (p.name.clone(), v))
                })
                .collect();
            let r = checked.and_then(|all| {
                for (n, v) in all {
                    apply_checked(table, &n, v, apply)?;
                    changed.push(n);
                }
                Ok(())
            });
            srv::SetParametersAtomicallyResponse { result: result(r) }
        });
        if changed.is_empty() {
            return None;
        }
        let event = crate::msgs::ParameterEvent {
            stamp,
            node: self.fqn.clone(),
            new_parameters: vec![],
            changed_parameters: changed
                .iter()
                .filter_map(|n| table.get(n))
                .map(|p| crate::msgs::Parameter {
                    name: p.name.clone(),
                    value: event_value(&p.value),
                })
                .collect(),
            deleted_parameters: vec![],
        };
        let _ = self.events.publish(event.clone());
        Some(event)
    }
}

/// `v` in a `/parameter_events` message.
pub fn event_value(v: &Value) -> crate::msgs::ParameterValue {
    let r = to_raw(v);
    crate::msgs::ParameterValue {
        type_: r.ptype,
        bool_value: r.boolean_value,
        integer_value: r.int_value,
        double_value: r.double_value,
        string_value: r.string_value,
        ..Default::default()
    }
}

/// Answers every request that has arrived at `server` with `answer`.
fn serve<Q, P>(server: &Server<Q, P>, mut answer: impl FnMut(Q) -> P)
where
    Q: ros2_client::Message + Clone + 'static,
    P: ros2_client::Message + 'static,
{
    while let Ok(Some((id, req))) = server.receive_request() {
        let _ = server.send_response(id, answer(req));
    }
}

/// Applies the checked value `v` of `name` with `apply`, then stores it.
fn apply_checked(
    table: &mut Table,
    name: &str,
    v: Value,
    apply: &mut dyn FnMut(&Param, &Value) -> Result<(), String>,
) -> Result<(), String> {
    let p = table.get(name).cloned().expect("checked");
    apply(&p, &v)?;
    table.store(name, v);
    Ok(())
}

fn result(r: Result<(), String>) -> raw::SetParametersResult {
    match r {
        Ok(()) => raw::SetParametersResult {
            successful: true,
            reason: String::new(),
        },
        Err(reason) => raw::SetParametersResult {
            successful: false,
            reason,
        },
    }
}

/// The parameters of an FMI 2.0 `modelDescription.xml` as ROS parameters: name, type,
/// range from `min` and `max` (unbounded without them), description with the unit, the
/// start value, and the `fixed` ones read-only.
pub fn fmu_parameters(xml: &str) -> Result<Vec<Param>, String> {
    let doc = roxmltree::Document::parse(xml).map_err(|e| format!("modelDescription.xml: {e}"))?;
    let mut out = Vec::new();
    for v in doc
        .descendants()
        .filter(|n| n.has_tag_name("ScalarVariable"))
    {
        if v.attribute("causality") != Some("parameter") {
            continue;
        }
        let name = v.attribute("name").unwrap_or_default().to_string();
        let Some(ty) = v.children().find(|c| c.is_element()) else {
            continue;
        };
        let num = |a: &str| ty.attribute(a).and_then(|s| s.parse::<f64>().ok());
        let (kind, value) = match ty.tag_name().name() {
            "Real" => (
                Kind::Double {
                    min: num("min").unwrap_or(-f64::MAX),
                    max: num("max").unwrap_or(f64::MAX),
                },
                Value::Double(num("start").unwrap_or(0.0)),
            ),
            "Integer" => (
                Kind::Integer {
                    min: num("min").map_or(i64::from(i32::MIN), |m| m as i64),
                    max: num("max").map_or(i64::from(i32::MAX), |m| m as i64),
                },
                Value::Integer(num("start").unwrap_or(0.0) as i64),
            ),
            "Boolean" => (
                Kind::Bool,
                Value::Bool(matches!(ty.attribute("start"), Some("true" | "1"))),
            ),
            _ => continue,
        };
        let mut description = v.attribute("description").unwrap_or_default().to_string();
        if let Some(u) = ty.attribute("unit")
            && !description.contains(&format!("[{u}]"))
        {
            description = format!("{description} [{u}]");
        }
        out.push(Param {
            name,
            kind,
            description,
            read_only: v.attribute("variability") == Some("fixed"),
            value,
            owner: Owner::Fmu,
        });
    }
    Ok(out)
}

/// The parameters of the FMU at `path` ([`fmu_parameters`]), without instantiating it.
pub fn fmu_parameters_of(path: &std::path::Path) -> Result<Vec<Param>> {
    use fmi::traits::FmiImport as _;
    use fmu_importer::Standard as _;
    let import = fmu_importer::Fmi2::load(path)?;
    let xml = import.archive_path().join("modelDescription.xml");
    let text =
        std::fs::read_to_string(&xml).map_err(|e| anyhow::anyhow!("{}: {e}", xml.display()))?;
    fmu_parameters(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Table {
        Table::new([
            Param {
                name: "k_rho".into(),
                kind: Kind::Double {
                    min: 0.0,
                    max: f64::MAX,
                },
                description: "gain".into(),
                read_only: false,
                value: Value::Double(0.5),
                owner: Owner::Fmu,
            },
            Param {
                name: "lidar.mount.yaw".into(),
                kind: Kind::Double {
                    min: -f64::MAX,
                    max: f64::MAX,
                },
                description: "yaw [rad]".into(),
                read_only: true,
                value: Value::Double(0.0),
                owner: Owner::Fmu,
            },
            Param {
                name: "rate".into(),
                kind: Kind::Double {
                    min: 0.5,
                    max: 1000.0,
                },
                description: "Hz".into(),
                read_only: false,
                value: Value::Double(20.0),
                owner: Owner::Node,
            },
        ])
    }

    #[test]
    fn checks_name_type_read_only_and_the_nodes_ranges() {
        let t = table();
        assert_eq!(
            t.check("k_rho", &Value::Integer(2), true),
            Ok(Value::Double(2.0)),
            "an integer for a double"
        );
        for (name, v, running, says) in [
            (
                "k_rhoo",
                Value::Double(1.0),
                true,
                "`k_rhoo` is not declared",
            ),
            ("k_rho", Value::Text("x".into()), true, "valid is a double"),
            ("lidar.mount.yaw", Value::Double(1.0), true, "read-only"),
            (
                "rate",
                Value::Double(0.1),
                true,
                "valid is a double in [0.5, 1000]",
            ),
        ] {
            let e = t.check(name, &v, running).unwrap_err();
            assert!(e.contains(says), "{name}: {e}");
        }
        assert!(
            t.check("lidar.mount.yaw", &Value::Double(1.0), false)
                .is_ok()
        );
        assert!(
            t.check("k_rho", &Value::Double(-1.0), true).is_ok(),
            "the FMU checks"
        );
    }

    #[test]
    fn lists_by_prefix_and_depth_as_rclcpp() {
        let t = table();
        let all = t.list(&[], 0);
        assert_eq!(all.names, ["k_rho", "lidar.mount.yaw", "rate"]);
        assert_eq!(all.prefixes, ["lidar.mount"]);
        assert_eq!(t.list(&[], 1).names, ["k_rho", "rate"]);
        assert_eq!(t.list(&["lidar".into()], 0).names, ["lidar.mount.yaw"]);
    }

    #[test]
    fn descriptors_carry_the_range_and_read_only() {
        let t = table();
        let d = t.get("rate").unwrap().descriptor();
        assert_eq!(d.r#type, raw::ParameterType::DOUBLE);
        assert_eq!(d.floating_point_range[0].from_value, 0.5);
        assert_eq!(d.floating_point_range[0].to_value, 1000.0);
        assert!(t.get("lidar.mount.yaw").unwrap().descriptor().read_only);
    }
}
