//! ROS 2 parameters: defaults < params files (`/**` first, then the node's own section) < `-p`.
//!
//! A params file has the ROS 2 layout:
//! ```yaml
//! fake_hsr:            # or /fake_hsr, /ns/fake_hsr, /**
//!   ros__parameters:
//!     rate_hz: 100.0
//!     initial_pose:    # nested keys become dotted names: initial_pose.arm_lift_joint
//!       arm_lift_joint: 0.05
//! ```
//! The merged parameters are deserialized into the node's typed config struct, so a
//! misspelt or mistyped parameter is a start-up error that names it.

use std::path::Path;

use serde::{de::DeserializeOwned, Serialize};
use serde_yaml::{Mapping, Value};

use super::args::RosArgs;

/// Why the parameters could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ParamsError {
    #[error("cannot read params file {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("params file {path} is not valid YAML: {source}")]
    Yaml {
        path: String,
        source: serde_yaml::Error,
    },
    #[error("params file {path}: section {section:?} has no `ros__parameters` mapping")]
    Layout { path: String, section: String },
    #[error("invalid parameters for node {node}: {source}")]
    Invalid {
        node: String,
        source: serde_yaml::Error,
    },
    #[error("parameter {name}: {reason}")]
    Value { name: String, reason: String },
}

/// Deep-merges `over` into `base` (mappings merge key by key, everything else replaces).
fn merge(base: &mut Value, over: Value) {
    match (base, over) {
        (Value::Mapping(b), Value::Mapping(o)) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

/// Sets a dotted name (`a.b.c`) in a nested mapping.
fn set_dotted(root: &mut Value, name: &str, v: Value) {
    let mut cur = root;
    let mut parts = name.split('.').peekable();
    while let Some(p) = parts.next() {
        if !cur.is_mapping() {
            *cur = Value::Mapping(Mapping::new());
        }
        let Value::Mapping(m) = cur else {
            unreachable!("just made a mapping")
        };
        let key = Value::String(p.to_string());
        if parts.peek().is_none() {
            m.insert(key, v);
            return;
        }
        cur = m
            .entry(key)
            .or_insert_with(|| Value::Mapping(Mapping::new()));
    }
}

/// Does a params-file section key apply to `fq_name` (e.g. `/fake_hsr`)?
fn section_matches(section: &str, fq_name: &str, base_name: &str) -> bool {
    if section == "/**" || section == "**" {
        return true;
    }
    if let Some(prefix) = section.strip_suffix("/**") {
        return fq_name.starts_with(prefix);
    }
    section == fq_name
        || section == base_name
        || format!("/{section}") == fq_name
        || section == format!("/**/{base_name}")
}

/// Loads the parameter overrides for one node as a nested YAML mapping.
pub fn load_overrides(
    args: &RosArgs,
    fq_name: &str,
    base_name: &str,
) -> Result<Value, ParamsError> {
    let mut merged = Value::Mapping(Mapping::new());
    for path in &args.params_files {
        let text = std::fs::read_to_string(path).map_err(|source| ParamsError::Read {
            path: path.display().to_string(),
            source,
        })?;
        let overrides = file_overrides(&text, path, fq_name, base_name)?;
        merge(&mut merged, overrides);
    }
    for (name, raw) in &args.params {
        // ROS parses `-p` values as YAML scalars/lists: 1 -> int, 1.0 -> double, [1, 2] -> array.
        let v: Value = serde_yaml::from_str(raw).unwrap_or_else(|_| Value::String(raw.clone()));
        set_dotted(&mut merged, name, v);
    }
    Ok(merged)
}

fn file_overrides(
    text: &str,
    path: &Path,
    fq_name: &str,
    base_name: &str,
) -> Result<Value, ParamsError> {
    let p = path.display().to_string();
    let doc: Value = serde_yaml::from_str(text).map_err(|source| ParamsError::Yaml {
        path: p.clone(),
        source,
    })?;
    let Value::Mapping(sections) = doc else {
        return Err(ParamsError::Layout {
            path: p,
            section: "<top level>".into(),
        });
    };
    // Wildcards first, the node's own section last, so it wins.
    let mut wild = Value::Mapping(Mapping::new());
    let mut own = Value::Mapping(Mapping::new());
    for (k, v) in sections {
        let key = k.as_str().unwrap_or_default().to_string();
        if !section_matches(&key, fq_name, base_name) {
            continue;
        }
        let params = v
            .get("ros__parameters")
            .cloned()
            .ok_or_else(|| ParamsError::Layout {
                path: p.clone(),
                section: key.clone(),
            })?;
        if key.contains("**") {
            merge(&mut wild, params);
        } else {
            merge(&mut own, params);
        }
    }
    merge(&mut wild, own);
    Ok(wild)
}

/// Builds the node's typed config: `P::default()` overridden by files and `-p`.
/// Unknown names are rejected when `P` uses `#[serde(deny_unknown_fields)]`.
pub fn load<P: Serialize + DeserializeOwned + Default>(
    args: &RosArgs,
    fq_name: &str,
    base_name: &str,
) -> Result<P, ParamsError> {
    load_with_sim_time(args, fq_name, base_name).map(|(p, _)| p)
}

/// [`load`], and `use_sim_time` (every ROS 2 node's parameter: follow `/clock`), from one
/// reading of the files and `-p`.
pub fn load_with_sim_time<P: Serialize + DeserializeOwned + Default>(
    args: &RosArgs,
    fq_name: &str,
    base_name: &str,
) -> Result<(P, bool), ParamsError> {
    let mut base = serde_yaml::to_value(P::default()).map_err(|source| ParamsError::Invalid {
        node: fq_name.into(),
        source,
    })?;
    let mut overrides = load_overrides(args, fq_name, base_name)?;
    let sim_time = match overrides
        .as_mapping_mut()
        .and_then(|m| m.remove("use_sim_time"))
    {
        None => false,
        Some(Value::Bool(b)) => b,
        Some(other) => {
            return Err(ParamsError::Value {
                name: "use_sim_time".into(),
                reason: format!("must be true or false, got {other:?}"),
            })
        }
    };
    merge(&mut base, overrides);
    let config = serde_yaml::from_value(base).map_err(|source| ParamsError::Invalid {
        node: fq_name.into(),
        source,
    })?;
    Ok((config, sim_time))
}

/// Flattens a config into `(dotted name, value)` pairs for declaring ROS parameters.
pub fn flatten(v: &Value) -> Vec<(String, Value)> {
    fn go(prefix: &str, v: &Value, out: &mut Vec<(String, Value)>) {
        match v {
            Value::Mapping(m) => {
                for (k, v) in m {
                    let key = k
                        .as_str()
                        .map(str::to_string)
                        .unwrap_or_else(|| format!("{k:?}"));
                    let name = if prefix.is_empty() {
                        key
                    } else {
                        format!("{prefix}.{key}")
                    };
                    go(&name, v, out);
                }
            }
            other => out.push((prefix.to_string(), other.clone())),
        }
    }
    let mut out = Vec::new();
    go("", v, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Serialize, Deserialize, PartialEq)]
    #[serde(default, deny_unknown_fields)]
    struct Cfg {
        rate_hz: f64,
        name: String,
        pose: Pose,
    }
    #[derive(Debug, Serialize, Deserialize, PartialEq, Default)]
    #[serde(default, deny_unknown_fields)]
    struct Pose {
        lift: f64,
        flex: f64,
    }
    impl Default for Cfg {
        fn default() -> Self {
            Cfg {
                rate_hz: 100.0,
                name: "x".into(),
                pose: Pose::default(),
            }
        }
    }

    fn write(text: &str) -> tempfile_path::TempFile {
        tempfile_path::TempFile::new(text)
    }

    mod tempfile_path {
        pub struct TempFile(pub std::path::PathBuf);
        impl TempFile {
            pub fn new(text: &str) -> Self {
                static N: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
                let n = N.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                let p = std::env::temp_dir()
                    .join(format!("hsr_params_{}_{n}.yaml", std::process::id()));
                std::fs::write(&p, text).unwrap();
                TempFile(p)
            }
        }
        impl Drop for TempFile {
            fn drop(&mut self) {
                let _ = std::fs::remove_file(&self.0);
            }
        }
    }

    #[test]
    fn precedence_defaults_file_wildcard_own_section_then_cli() {
        let f = write("/**:\n  ros__parameters:\n    rate_hz: 10.0\n    name: wild\nnode:\n  ros__parameters:\n    name: own\n    pose:\n      lift: 0.2\nother:\n  ros__parameters:\n    name: not_me\n");
        let args = RosArgs::parse([
            "--ros-args".to_string(),
            "--params-file".into(),
            f.0.display().to_string(),
            "-p".into(),
            "pose.flex:=-0.5".into(),
        ])
        .unwrap();
        let c: Cfg = load(&args, "/node", "node").unwrap();
        assert_eq!(
            c,
            Cfg {
                rate_hz: 10.0,
                name: "own".into(),
                pose: Pose {
                    lift: 0.2,
                    flex: -0.5
                }
            }
        );
    }

    #[test]
    fn unknown_or_mistyped_parameters_are_named() {
        let args = RosArgs::parse(["--ros-args", "-p", "rate_hx:=5.0"]).unwrap();
        let e = load::<Cfg>(&args, "/node", "node").unwrap_err().to_string();
        assert!(e.contains("rate_hx"), "{e}");
        let args = RosArgs::parse(["--ros-args", "-p", "rate_hz:=fast"]).unwrap();
        let e = load::<Cfg>(&args, "/node", "node").unwrap_err().to_string();
        assert!(e.contains("rate_hz") || e.contains("invalid type"), "{e}");
    }

    #[test]
    fn file_without_ros_parameters_is_a_layout_error() {
        let f = write("node:\n  rate_hz: 1.0\n");
        let args = RosArgs::parse([
            "--ros-args".to_string(),
            "--params-file".into(),
            f.0.display().to_string(),
        ])
        .unwrap();
        assert!(matches!(
            load::<Cfg>(&args, "/node", "node"),
            Err(ParamsError::Layout { .. })
        ));
    }

    #[test]
    fn flatten_gives_dotted_names() {
        let v = serde_yaml::to_value(Cfg::default()).unwrap();
        let names: Vec<String> = flatten(&v).into_iter().map(|(n, _)| n).collect();
        assert_eq!(names, vec!["rate_hz", "name", "pose.lift", "pose.flex"]);
    }
}

/// The config of a node without parameters of its own.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoParams {}
