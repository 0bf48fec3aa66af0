//! The node's parameter services (`rcl_interfaces`: list, get, get types, describe, set,
//! set atomically) and `/parameter_events`, served by the suite instead of ros2-client's
//! `Spinner`, so that a set tells the truth:
//! - a parameter the node reads only at start-up is `read_only` in its descriptor, and a set
//!   of it is refused with the reason;
//! - a live parameter's new value is checked exactly as at start-up ([`NodeParams::check`]
//!   on the whole config with the value in place), then reaches the running node through a
//!   `watch` channel and is reported on `/parameter_events`;
//! - types are fixed (as rclcpp without dynamic typing), ranges are shown and enforced;
//! - descriptions are the comments of the node's shipped params file.
//!
//! [`ParamStore`] is the pure part (no DDS); [`serve`] puts it on the ROS graph.

use std::collections::BTreeMap;

use ros2_client::{
    parameters::raw, rcl_interfaces as rcl, Name, Node, ParameterValue, ServiceMapping,
    ServiceTypeName,
};
use serde::{de::DeserializeOwned, Serialize};
use serde_yaml::Value;

use super::params::{self, ParamsError};

/// A node's typed parameters, as the parameter services need to know them.
pub trait NodeParams:
    Serialize + DeserializeOwned + Default + Clone + Send + Sync + 'static
{
    /// The node's shipped params file (`params/<node>.yaml`): each parameter's trailing
    /// comment is its description.
    const FILE: &'static str;
    /// Dotted names of the parameters that take effect while the node runs. All others are
    /// read-only after start-up.
    const LIVE: &'static [&'static str];
    /// The node's checks of a whole config: the same at start-up and for every set.
    fn check(&self) -> Result<(), String>;
    /// The allowed range of a numeric parameter (shown in its descriptor, enforced on set).
    fn range(_name: &str) -> Option<(f64, f64)> {
        None
    }
    /// The node's `thread_priority` (0 = normal scheduling; see [`super::realtime`]), for
    /// the nodes that have one.
    fn thread_priority(&self) -> i64 {
        0
    }
}

/// The config of a node without parameters of its own (the CLI's helper nodes).
impl NodeParams for params::NoParams {
    const FILE: &'static str = "";
    const LIVE: &'static [&'static str] = &[];
    fn check(&self) -> Result<(), String> {
        Ok(())
    }
}

/// `use_sim_time` is declared by every ROS 2 node; it is chosen at start-up.
const USE_SIM_TIME: &str = "use_sim_time";

struct Declared {
    value: ParameterValue,
    descriptor: raw::ParameterDescriptor,
}

/// The declared parameters of one node and its current typed config.
pub struct ParamStore<P> {
    config: P,
    yaml: Value,
    declared: BTreeMap<String, Declared>,
}

impl<P: NodeParams> ParamStore<P> {
    /// Declares every field of `config` (dotted names) plus `use_sim_time`.
    pub fn new(config: P, use_sim_time: bool) -> Result<ParamStore<P>, ParamsError> {
        let yaml = serde_yaml::to_value(&config).map_err(|e| ParamsError::Value {
            name: "<config>".into(),
            reason: e.to_string(),
        })?;
        let descriptions = descriptions(P::FILE);
        let mut declared = BTreeMap::new();
        for (name, v) in params::flatten(&yaml) {
            let value = to_parameter_value(&v);
            let live = P::LIVE.contains(&name.as_str());
            let description = descriptions.get(&name).cloned().unwrap_or_default();
            let descriptor = descriptor::<P>(&name, &value, description, live);
            declared.insert(name, Declared { value, descriptor });
        }
        let sim = ParameterValue::Boolean(use_sim_time);
        declared.insert(
            USE_SIM_TIME.into(),
            Declared {
                descriptor: descriptor::<P>(
                    USE_SIM_TIME,
                    &sim,
                    "follow /clock (rosgraph_msgs/msg/Clock) instead of the system clock".into(),
                    false,
                ),
                value: sim,
            },
        );
        Ok(ParamStore {
            config,
            yaml,
            declared,
        })
    }

    /// The current typed config.
    pub fn config(&self) -> &P {
        &self.config
    }

    /// `rcl_interfaces/srv/ListParameters` with rclcpp's prefix and depth rules.
    pub fn list(&self, prefixes: &[String], depth: u64) -> rcl::ListParametersResult {
        let within_depth = |s: &str| depth == 0 || (s.matches('.').count() as u64) < depth;
        let mut out = rcl::ListParametersResult {
            names: vec![],
            prefixes: vec![],
        };
        for name in self.declared.keys() {
            let all = prefixes.is_empty() && within_depth(name);
            let under = prefixes.iter().any(|p| {
                name == p
                    || name
                        .strip_prefix(p.as_str())
                        .and_then(|rest| rest.strip_prefix('.'))
                        .is_some_and(|rest| within_depth(&format!(".{rest}")))
            });
            if all || under {
                out.names.push(name.clone());
                if let Some((ns, _)) = name.rsplit_once('.') {
                    if !out.prefixes.iter().any(|p| p == ns) {
                        out.prefixes.push(ns.to_string());
                    }
                }
            }
        }
        out
    }

    /// Values (NOT_SET for unknown names, as rclcpp).
    pub fn get(&self, names: &[String]) -> Vec<raw::ParameterValue> {
        names
            .iter()
            .map(|n| {
                self.declared
                    .get(n)
                    .map_or(ParameterValue::NotSet, |d| d.value.clone())
                    .into()
            })
            .collect()
    }

    /// Types (NOT_SET = 0 for unknown names).
    pub fn types(&self, names: &[String]) -> Vec<u8> {
        names
            .iter()
            .map(|n| {
                self.declared
                    .get(n)
                    .map_or(raw::ParameterType::NOT_SET, |d| d.descriptor.r#type)
            })
            .collect()
    }

    /// Descriptors; `None` if any name is not declared (rclcpp answers with an empty list).
    pub fn describe(&self, names: &[String]) -> Option<Vec<raw::ParameterDescriptor>> {
        names
            .iter()
            .map(|n| self.declared.get(n).map(|d| d.descriptor.clone()))
            .collect()
    }

    /// Why `value` may not become `name`'s value, or the config it makes (with its YAML);
    /// `None` when it is the value already (accepted, no change — also for read-only ones).
    fn try_one(
        &self,
        yaml: &Value,
        name: &str,
        value: &ParameterValue,
    ) -> Result<Option<(Value, P)>, String> {
        let Some(d) = self.declared.get(name) else {
            return Err(format!("parameter {name:?} is not declared by this node"));
        };
        let want = d.descriptor.r#type;
        let got = ParameterValue::to_parameter_type_raw(value);
        if want != got {
            return Err(format!(
                "Wrong parameter type, parameter {{{name}}} is of type {{{}}}, setting it to {{{}}} is not allowed.",
                type_name(want),
                type_name(got)
            ));
        }
        if &d.value == value {
            return Ok(None);
        }
        if d.descriptor.read_only {
            return Err(if name == USE_SIM_TIME {
                "use_sim_time is read-only: the clock is chosen at start-up (-p use_sim_time:=true follows /clock); restart the node to change it".into()
            } else {
                format!(
                    "parameter {name:?} is read-only: it is read at start-up only; set it in the params file or with -p {name}:=VALUE and restart the node"
                )
            });
        }
        if let (Some((lo, hi)), Some(x)) = (P::range(name), as_f64(value)) {
            if !(lo..=hi).contains(&x) {
                return Err(format!(
                    "parameter {name:?} = {x} is outside its range [{lo}, {hi}]"
                ));
            }
        }
        let mut next = yaml.clone();
        set_dotted(&mut next, name, to_yaml(value));
        let config: P =
            serde_yaml::from_value(next.clone()).map_err(|e| format!("parameter {name:?}: {e}"))?;
        config.check().map_err(|e| {
            if e.contains(name) {
                e
            } else {
                format!("parameter {name:?}: {e}")
            }
        })?;
        Ok(Some((next, config)))
    }

    fn commit(&mut self, (yaml, config): (Value, P), changed: &[raw::Parameter]) {
        self.config = config;
        self.yaml = yaml;
        for p in changed {
            if let Some(d) = self.declared.get_mut(&p.name) {
                d.value = p.value.clone().into();
            }
        }
    }

    /// `rcl_interfaces/srv/SetParameters`: each parameter on its own, in order. Returns the
    /// per-parameter results and the accepted changes (for `/parameter_events`).
    pub fn set(
        &mut self,
        params: Vec<raw::Parameter>,
    ) -> (Vec<raw::SetParametersResult>, Vec<raw::Parameter>) {
        let mut results = Vec::with_capacity(params.len());
        let mut changed = Vec::new();
        for p in params {
            let value = ParameterValue::from(p.value.clone());
            results.push(match self.try_one(&self.yaml, &p.name, &value) {
                Ok(None) => ok(),
                Ok(Some(next)) => {
                    self.commit(next, std::slice::from_ref(&p));
                    changed.push(p);
                    ok()
                }
                Err(reason) => refused(reason),
            });
        }
        (results, changed)
    }

    /// `rcl_interfaces/srv/SetParametersAtomically`: all or nothing.
    pub fn set_atomically(
        &mut self,
        params: Vec<raw::Parameter>,
    ) -> (raw::SetParametersResult, Vec<raw::Parameter>) {
        let mut next: Option<(Value, P)> = None;
        let mut changed = Vec::new();
        for p in params {
            let value = ParameterValue::from(p.value.clone());
            let yaml = next.as_ref().map_or(&self.yaml, |(y, _)| y);
            match self.try_one(yaml, &p.name, &value) {
                Ok(None) => {}
                Ok(Some(n)) => {
                    next = Some(n);
                    changed.push(p);
                }
                Err(reason) => return (refused(reason), vec![]),
            }
        }
        if let Some(n) = next {
            self.commit(n, &changed);
        }
        (ok(), changed)
    }
}

fn ok() -> raw::SetParametersResult {
    raw::SetParametersResult {
        successful: true,
        reason: String::new(),
    }
}

fn refused(reason: String) -> raw::SetParametersResult {
    raw::SetParametersResult {
        successful: false,
        reason,
    }
}

fn descriptor<P: NodeParams>(
    name: &str,
    value: &ParameterValue,
    description: String,
    live: bool,
) -> raw::ParameterDescriptor {
    let floating_point_range = match (P::range(name), value) {
        (Some((lo, hi)), ParameterValue::Double(_)) => vec![raw::FloatingPointRange {
            from_value: lo,
            to_value: hi,
            step: 0.0,
        }],
        _ => vec![],
    };
    let integer_range = match (P::range(name), value) {
        (Some((lo, hi)), ParameterValue::Integer(_)) => vec![raw::IntegerRange {
            from_value: lo as i64,
            to_value: hi as i64,
            step: 1,
        }],
        _ => vec![],
    };
    raw::ParameterDescriptor {
        name: name.to_string(),
        r#type: ParameterValue::to_parameter_type_raw(value),
        description,
        additional_constraints: if live {
            "takes effect while the node runs; checked as at start-up".into()
        } else {
            "read-only: read at start-up (params file or -p); restart the node to change it".into()
        },
        read_only: !live,
        dynamic_typing: false,
        floating_point_range,
        integer_range,
    }
}

fn type_name(t: u8) -> &'static str {
    match t {
        raw::ParameterType::BOOL => "bool",
        raw::ParameterType::INTEGER => "integer",
        raw::ParameterType::DOUBLE => "double",
        raw::ParameterType::STRING => "string",
        raw::ParameterType::BYTE_ARRAY => "byte_array",
        raw::ParameterType::BOOL_ARRAY => "bool_array",
        raw::ParameterType::INTEGER_ARRAY => "integer_array",
        raw::ParameterType::DOUBLE_ARRAY => "double_array",
        raw::ParameterType::STRING_ARRAY => "string_array",
        _ => "not set",
    }
}

fn as_f64(v: &ParameterValue) -> Option<f64> {
    match v {
        ParameterValue::Double(x) => Some(*x),
        ParameterValue::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// A YAML value as a ROS parameter value (YAML ints are integers, other numbers doubles).
pub fn to_parameter_value(v: &Value) -> ParameterValue {
    use ParameterValue as P;
    match v {
        Value::Bool(b) => P::Boolean(*b),
        Value::Number(n) if n.is_i64() => P::Integer(n.as_i64().unwrap_or_default()),
        Value::Number(n) => P::Double(n.as_f64().unwrap_or(f64::NAN)),
        Value::String(s) => P::String(s.clone()),
        Value::Sequence(s) if s.iter().all(|x| x.is_bool()) && !s.is_empty() => {
            P::BooleanArray(s.iter().filter_map(Value::as_bool).collect())
        }
        Value::Sequence(s) if s.iter().all(|x| x.is_i64()) && !s.is_empty() => {
            P::IntegerArray(s.iter().filter_map(Value::as_i64).collect())
        }
        Value::Sequence(s) if s.iter().all(|x| x.is_number()) && !s.is_empty() => {
            P::DoubleArray(s.iter().filter_map(Value::as_f64).collect())
        }
        Value::Sequence(s) if s.iter().all(|x| x.is_string()) => P::StringArray(
            s.iter()
                .filter_map(|x| x.as_str().map(str::to_string))
                .collect(),
        ),
        other => P::String(
            serde_yaml::to_string(other)
                .unwrap_or_default()
                .trim()
                .to_string(),
        ),
    }
}

fn to_yaml(v: &ParameterValue) -> Value {
    use ParameterValue as P;
    let seq = |it: Vec<Value>| Value::Sequence(it);
    match v {
        P::NotSet => Value::Null,
        P::Boolean(b) => Value::Bool(*b),
        P::Integer(i) => Value::from(*i),
        P::Double(x) => Value::from(*x),
        P::String(s) => Value::String(s.clone()),
        P::ByteArray(b) => seq(b.iter().map(|&x| Value::from(x)).collect()),
        P::BooleanArray(b) => seq(b.iter().map(|&x| Value::Bool(x)).collect()),
        P::IntegerArray(a) => seq(a.iter().map(|&x| Value::from(x)).collect()),
        P::DoubleArray(a) => seq(a.iter().map(|&x| Value::from(x)).collect()),
        P::StringArray(a) => seq(a.iter().map(|x| Value::String(x.clone())).collect()),
    }
}

fn set_dotted(root: &mut Value, name: &str, v: Value) {
    let mut cur = root;
    let parts: Vec<&str> = name.split('.').collect();
    for (i, p) in parts.iter().enumerate() {
        let Value::Mapping(m) = cur else { return };
        let key = Value::String((*p).to_string());
        if i + 1 == parts.len() {
            m.insert(key, v);
            return;
        }
        let Some(next) = m.get_mut(&key) else { return };
        cur = next;
    }
}

/// Descriptions of a params file's parameters: the trailing `# comment` of each key under
/// `ros__parameters`, by dotted name. A key without a comment of its own gets its parent's.
pub fn descriptions(file: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut stack: Vec<(usize, String)> = Vec::new();
    for line in file.lines() {
        let trimmed = line.trim_start();
        if trimmed.is_empty() || trimmed.starts_with('#') || trimmed.starts_with('-') {
            continue;
        }
        let indent = line.len() - trimmed.len();
        let (code, comment) = split_comment(trimmed);
        let Some((key, _)) = code.split_once(':') else {
            continue;
        };
        let key = key.trim().trim_matches('"').trim_matches('\'').to_string();
        while stack.last().is_some_and(|(i, _)| *i >= indent) {
            stack.pop();
        }
        stack.push((indent, key));
        let Some(at) = stack.iter().position(|(_, k)| k == "ros__parameters") else {
            continue;
        };
        let path: Vec<&str> = stack[at + 1..].iter().map(|(_, k)| k.as_str()).collect();
        if path.is_empty() {
            continue;
        }
        let name = path.join(".");
        let text = if comment.is_empty() {
            path[..path.len() - 1]
                .iter()
                .rev()
                .enumerate()
                .find_map(|(up, _)| {
                    let parent = path[..path.len() - 1 - up].join(".");
                    out.get(&parent).cloned()
                })
                .unwrap_or_default()
        } else {
            comment.to_string()
        };
        out.insert(name, text);
    }
    out
}

/// `key: "a # b"   # the comment` → (`key: "a # b"`, `the comment`).
fn split_comment(line: &str) -> (&str, &str) {
    let mut quote: Option<char> = None;
    let mut prev_space = true;
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '#') if prev_space => {
                return (line[..i].trim_end(), line[i + 1..].trim());
            }
            _ => {}
        }
        prev_space = c.is_whitespace();
    }
    (line.trim_end(), "")
}

/// Puts the store on the graph: the six `rcl_interfaces` services under the node's name and
/// `/parameter_events` (rclcpp's QoS: reliable, volatile, depth 1000). Accepted configs go
/// to `live`. Runs until the node is dropped (the task is aborted with it).
pub fn serve<P: NodeParams>(
    node: &mut Node,
    events_topic: &ros2_client::dds::rustdds::Topic,
    fq_name: &str,
    mut store: ParamStore<P>,
    live: tokio::sync::watch::Sender<P>,
    log: super::Logger,
) -> Result<tokio::task::JoinHandle<()>, String> {
    use futures::StreamExt;
    let q = super::qos::reliable(10);
    let events = node
        .create_publisher::<raw::ParameterEvent>(events_topic, Some(super::qos::reliable(1000)))
        .map_err(|e| format!("/parameter_events: {e}"))?;
    let name = |service: &str| {
        Name::new(fq_name, service).map_err(|e| format!("{fq_name}/{service}: {e}"))
    };
    let ty = |t: &str| ServiceTypeName::new("rcl_interfaces", t);
    let m = ServiceMapping::Enhanced;
    macro_rules! server {
        ($service:literal, $ty:literal) => {
            node.create_server(m, &name($service)?, &ty($ty), q.clone(), q.clone())
                .map_err(|e| format!("{fq_name}/{}: {e}", $service))?
        };
    }
    let list: ros2_client::Server<rcl::ListParametersRequest, rcl::ListParametersResponse> =
        server!("list_parameters", "ListParameters");
    let get: ros2_client::Server<rcl::GetParametersRequest, rcl::GetParametersResponse> =
        server!("get_parameters", "GetParameters");
    let types: ros2_client::Server<rcl::GetParameterTypesRequest, rcl::GetParameterTypesResponse> =
        server!("get_parameter_types", "GetParameterTypes");
    let describe: ros2_client::Server<
        rcl::DescribeParametersRequest,
        rcl::DescribeParametersResponse,
    > = server!("describe_parameters", "DescribeParameters");
    let set: ros2_client::Server<rcl::SetParametersRequest, rcl::SetParametersResponse> =
        server!("set_parameters", "SetParameters");
    let set_atomic: ros2_client::Server<
        rcl::SetParametersRequest,
        rcl::SetParametersAtomicallyResponse,
    > = server!("set_parameters_atomically", "SetParametersAtomically");
    let node_name = fq_name.to_string();
    Ok(tokio::spawn(async move {
        let mut list_rq = list.receive_request_stream();
        let mut get_rq = get.receive_request_stream();
        let mut types_rq = types.receive_request_stream();
        let mut describe_rq = describe.receive_request_stream();
        let mut set_rq = set.receive_request_stream();
        let mut atomic_rq = set_atomic.receive_request_stream();
        let publish = |changed: Vec<raw::Parameter>, store: &ParamStore<P>| {
            if changed.is_empty() {
                return;
            }
            let names: Vec<&str> = changed.iter().map(|p| p.name.as_str()).collect();
            log.info(format!("parameters changed: {names:?}"));
            let _ = live.send(store.config().clone());
            let _ = events.publish(raw::ParameterEvent {
                stamp: ros2_client::builtin_interfaces::Time::now(),
                node: node_name.clone(),
                new_parameters: vec![],
                changed_parameters: changed,
                deleted_parameters: vec![],
            });
        };
        let warn = |what: &str, e: &dyn std::fmt::Debug| log.warn(format!("{what}: {e:?}"));
        loop {
            tokio::select! {
                Some(r) = list_rq.next() => match r {
                    Ok((id, rq)) => {
                        let result = store.list(&rq.prefixes, rq.depth);
                        if let Err(e) = list.async_send_response(id, rcl::ListParametersResponse { result }).await {
                            warn("list_parameters response", &e);
                        }
                    }
                    Err(e) => warn("list_parameters request", &e),
                },
                Some(r) = get_rq.next() => match r {
                    Ok((id, rq)) => {
                        let values = store.get(&rq.names);
                        if let Err(e) = get.async_send_response(id, rcl::GetParametersResponse { values }).await {
                            warn("get_parameters response", &e);
                        }
                    }
                    Err(e) => warn("get_parameters request", &e),
                },
                Some(r) = types_rq.next() => match r {
                    Ok((id, rq)) => {
                        let values = store.types(&rq.names);
                        if let Err(e) = types.async_send_response(id, rcl::GetParameterTypesResponse { values }).await {
                            warn("get_parameter_types response", &e);
                        }
                    }
                    Err(e) => warn("get_parameter_types request", &e),
                },
                Some(r) = describe_rq.next() => match r {
                    Ok((id, rq)) => {
                        let values = store.describe(&rq.names).unwrap_or_default();
                        if let Err(e) = describe.async_send_response(id, rcl::DescribeParametersResponse { values }).await {
                            warn("describe_parameters response", &e);
                        }
                    }
                    Err(e) => warn("describe_parameters request", &e),
                },
                Some(r) = set_rq.next() => match r {
                    Ok((id, rq)) => {
                        let (results, changed) = store.set(rq.parameter);
                        for r in results.iter().filter(|r| !r.successful) {
                            log.warn(format!("set_parameters refused: {}", r.reason));
                        }
                        publish(changed, &store);
                        if let Err(e) = set.async_send_response(id, rcl::SetParametersResponse { results }).await {
                            warn("set_parameters response", &e);
                        }
                    }
                    Err(e) => warn("set_parameters request", &e),
                },
                Some(r) = atomic_rq.next() => match r {
                    Ok((id, rq)) => {
                        let (result, changed) = store.set_atomically(rq.parameter);
                        if !result.successful {
                            log.warn(format!("set_parameters_atomically refused: {}", result.reason));
                        }
                        publish(changed, &store);
                        if let Err(e) = set_atomic.async_send_response(id, rcl::SetParametersAtomicallyResponse { result }).await {
                            warn("set_parameters_atomically response", &e);
                        }
                    }
                    Err(e) => warn("set_parameters_atomically request", &e),
                },
                else => break,
            }
        }
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
    #[serde(default, deny_unknown_fields)]
    struct Cfg {
        rate_hz: f64,
        mode: String,
        pose: Pose,
    }
    #[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
    #[serde(default, deny_unknown_fields)]
    struct Pose {
        lift: f64,
    }
    impl Default for Cfg {
        fn default() -> Self {
            Cfg {
                rate_hz: 100.0,
                mode: "a".into(),
                pose: Pose { lift: 0.1 },
            }
        }
    }
    impl NodeParams for Cfg {
        const FILE: &'static str = "# header\nnode:\n  ros__parameters:\n    rate_hz: 100.0   # publish rate (Hz)\n    mode: a          # \"a\" or \"b\" # not a second comment\n    pose:            # the start pose\n      lift: 0.1\n";
        const LIVE: &'static [&'static str] = &["rate_hz", "pose.lift"];
        fn check(&self) -> Result<(), String> {
            if !(self.rate_hz > 0.0) {
                return Err(format!("rate_hz must be > 0, got {}", self.rate_hz));
            }
            if self.mode != "a" && self.mode != "b" {
                return Err(format!("mode must be a or b, got {:?}", self.mode));
            }
            Ok(())
        }
        fn range(name: &str) -> Option<(f64, f64)> {
            (name == "pose.lift").then_some((0.0, 0.69))
        }
    }

    fn p(name: &str, v: ParameterValue) -> raw::Parameter {
        raw::Parameter {
            name: name.into(),
            value: v.into(),
        }
    }

    #[test]
    fn a_live_set_takes_effect_and_a_bad_one_is_refused_with_the_start_up_check() {
        let mut s = ParamStore::new(Cfg::default(), false).unwrap();
        let (r, changed) = s.set(vec![p("rate_hz", ParameterValue::Double(50.0))]);
        assert!(r[0].successful, "{:?}", r[0]);
        assert_eq!(changed.len(), 1);
        assert_eq!(s.config().rate_hz, 50.0);
        let (r, changed) = s.set(vec![p("rate_hz", ParameterValue::Double(-5.0))]);
        assert!(!r[0].successful && r[0].reason.contains("rate_hz must be > 0"));
        assert!(changed.is_empty());
        assert_eq!(s.config().rate_hz, 50.0, "a refused set changes nothing");
        // rclcpp: no implicit integer -> double.
        let (r, _) = s.set(vec![p("rate_hz", ParameterValue::Integer(5))]);
        assert!(!r[0].successful && r[0].reason.contains("Wrong parameter type"));
        // ranges are enforced
        let (r, _) = s.set(vec![p("pose.lift", ParameterValue::Double(0.8))]);
        assert!(
            !r[0].successful && r[0].reason.contains("range"),
            "{:?}",
            r[0]
        );
        // setting the same value again is accepted and reports no change
        let (r, changed) = s.set(vec![p("rate_hz", ParameterValue::Double(50.0))]);
        assert!(r[0].successful && changed.is_empty());
    }

    #[test]
    fn read_only_and_unknown_parameters_are_refused_with_the_reason() {
        let mut s = ParamStore::new(Cfg::default(), false).unwrap();
        let (r, _) = s.set(vec![
            p("mode", ParameterValue::String("b".into())),
            p("use_sim_time", ParameterValue::Boolean(true)),
            p("nope", ParameterValue::Double(1.0)),
            p("use_sim_time", ParameterValue::Boolean(false)),
        ]);
        assert!(!r[0].successful && r[0].reason.contains("read-only"));
        assert!(!r[1].successful && r[1].reason.contains("start-up"));
        assert!(!r[2].successful && r[2].reason.contains("not declared"));
        assert!(
            r[3].successful,
            "setting a read-only one to its value is no change"
        );
        assert_eq!(s.config().mode, "a");
        let d = s.describe(&["mode".into(), "rate_hz".into()]).unwrap();
        assert!(d[0].read_only && !d[1].read_only);
        assert_eq!(d[1].description, "publish rate (Hz)");
        assert_eq!(d[0].description, "\"a\" or \"b\" # not a second comment");
        assert!(s.describe(&["nope".into()]).is_none());
        let d = s.describe(&["pose.lift".into()]).unwrap();
        assert_eq!(
            d[0].description, "the start pose",
            "inherits the parent's comment"
        );
        assert_eq!(d[0].floating_point_range[0].to_value, 0.69);
    }

    #[test]
    fn atomic_sets_are_all_or_nothing() {
        let mut s = ParamStore::new(Cfg::default(), false).unwrap();
        let (r, changed) = s.set_atomically(vec![
            p("rate_hz", ParameterValue::Double(20.0)),
            p("pose.lift", ParameterValue::Double(2.0)),
        ]);
        assert!(!r.successful && changed.is_empty());
        assert_eq!(s.config(), &Cfg::default());
        let (r, changed) = s.set_atomically(vec![
            p("rate_hz", ParameterValue::Double(20.0)),
            p("pose.lift", ParameterValue::Double(0.3)),
        ]);
        assert!(r.successful);
        assert_eq!(changed.len(), 2);
        assert_eq!((s.config().rate_hz, s.config().pose.lift), (20.0, 0.3));
        let v = s.get(&["pose.lift".into(), "x".into()]);
        assert_eq!(v[0].double_value, 0.3);
        assert_eq!(v[1].ptype, raw::ParameterType::NOT_SET);
    }

    #[test]
    fn list_follows_rclcpp_prefix_and_depth_rules() {
        let s = ParamStore::new(Cfg::default(), false).unwrap();
        let all = s.list(&[], 0);
        assert_eq!(all.names, ["mode", "pose.lift", "rate_hz", "use_sim_time"]);
        assert_eq!(all.prefixes, ["pose"]);
        assert_eq!(s.list(&[], 1).names, ["mode", "rate_hz", "use_sim_time"]);
        assert_eq!(s.list(&["pose".into()], 0).names, ["pose.lift"]);
        assert_eq!(
            s.types(&["rate_hz".into(), "mode".into()]),
            [raw::ParameterType::DOUBLE, raw::ParameterType::STRING]
        );
    }
}
