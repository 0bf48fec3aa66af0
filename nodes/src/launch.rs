//! The suite's ROS 2 XML launch file (`launch/handover.launch.xml`), read without ROS: what
//! `handover launch` starts on a machine without `ros2 launch`. The subset this file uses:
//! `<arg name default>` (overridden by `name:=value`), `<node pkg exec name if ros_args>` with
//! `<param from>` (a params file) and `<param name value>`, and the substitutions
//! `$(var NAME)` and `$(find-pkg-share hsr_handover)`. Anything else is an error that names it.

use std::{
    collections::BTreeMap,
    path::{Path, PathBuf},
};

use quick_xml::events::{BytesStart, Event};

/// One node to start.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeLaunch {
    pub exec: String,
    pub name: String,
    pub params_files: Vec<PathBuf>,
    pub params: Vec<(String, String)>,
    /// The `ros_args` attribute, split at white space (e.g. `--enclave /hsr_handover/x`).
    pub extra_ros_args: Vec<String>,
}

impl NodeLaunch {
    /// Its `--ros-args`.
    pub fn ros_args(&self) -> Vec<String> {
        let mut a = vec![
            "--ros-args".to_string(),
            "-r".into(),
            format!("__node:={}", self.name),
        ];
        for f in &self.params_files {
            a.push("--params-file".into());
            a.push(f.display().to_string());
        }
        for (k, v) in &self.params {
            a.push("-p".into());
            a.push(format!("{k}:={v}"));
        }
        a.extend(self.extra_ros_args.iter().cloned());
        a
    }
}

/// Why a launch file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum LaunchError {
    #[error("cannot read {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: not valid XML: {reason}")]
    Xml { path: String, reason: String },
    #[error("{path}: {reason}")]
    Unsupported { path: String, reason: String },
    #[error("launch argument {0:?} is not declared by the launch file")]
    UnknownArg(String),
}

/// Reads `path`, with `args` overriding the file's `<arg>` defaults and `share` standing for
/// `$(find-pkg-share hsr_handover)`.
pub fn read(
    path: &Path,
    args: &BTreeMap<String, String>,
    share: &Path,
) -> Result<Vec<NodeLaunch>, LaunchError> {
    let text = std::fs::read_to_string(path).map_err(|source| LaunchError::Read {
        path: path.display().to_string(),
        source,
    })?;
    parse(&text, &path.display().to_string(), args, share)
}

/// [`read`] on the file's text (`origin` names it in errors).
pub fn parse(
    text: &str,
    origin: &str,
    overrides: &BTreeMap<String, String>,
    share: &Path,
) -> Result<Vec<NodeLaunch>, LaunchError> {
    let unsupported = |reason: String| LaunchError::Unsupported {
        path: origin.to_string(),
        reason,
    };
    let xml = |e: &dyn std::fmt::Display| LaunchError::Xml {
        path: origin.to_string(),
        reason: e.to_string(),
    };
    let mut vars: BTreeMap<String, String> = BTreeMap::new();
    let mut declared = Vec::new();
    let mut nodes = Vec::new();
    // the node being read and whether its `if` holds
    let mut current: Option<(NodeLaunch, bool)> = None;
    let mut reader = quick_xml::Reader::from_str(text);
    loop {
        let ev = reader.read_event().map_err(|e| xml(&e))?;
        let (e, empty) = match &ev {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(e) => {
                if e.name().as_ref() == b"node" {
                    if let Some((n, on)) = current.take() {
                        if on {
                            nodes.push(n);
                        }
                    }
                }
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let attrs = attributes(e).map_err(|r| xml(&r))?;
        let get = |k: &str| attrs.get(k).cloned();
        let subst = |v: &str, vars: &BTreeMap<String, String>| -> Result<String, LaunchError> {
            substitute(v, vars, share).map_err(unsupported)
        };
        match e.name().as_ref() {
            b"launch" => {}
            b"arg" => {
                let name = get("name").ok_or_else(|| unsupported("<arg> without a name".into()))?;
                let value = match overrides.get(&name) {
                    Some(v) => v.clone(),
                    None => subst(&get("default").unwrap_or_default(), &vars)?,
                };
                declared.push(name.clone());
                vars.insert(name, value);
            }
            b"node" => {
                if get("pkg").as_deref() != Some(crate::share::PACKAGE) {
                    return Err(unsupported(format!(
                        "<node> of package {:?}: only {} nodes can be started without ROS",
                        get("pkg").unwrap_or_default(),
                        crate::share::PACKAGE
                    )));
                }
                let exec = get("exec").ok_or_else(|| unsupported("<node> without exec".into()))?;
                let on = match get("if") {
                    None => true,
                    Some(c) => truthy(&subst(&c, &vars)?).map_err(unsupported)?,
                };
                let extra_ros_args = match get("ros_args") {
                    None => vec![],
                    Some(a) => subst(&a, &vars)?
                        .split_whitespace()
                        .map(str::to_string)
                        .collect(),
                };
                let n = NodeLaunch {
                    name: get("name").unwrap_or_else(|| exec.clone()),
                    exec,
                    params_files: vec![],
                    params: vec![],
                    extra_ros_args,
                };
                if empty {
                    if on {
                        nodes.push(n);
                    }
                } else {
                    current = Some((n, on));
                }
            }
            b"param" => {
                let Some((n, _)) = current.as_mut() else {
                    return Err(unsupported("<param> outside a <node>".into()));
                };
                match (get("from"), get("name"), get("value")) {
                    (Some(f), None, None) => n.params_files.push(PathBuf::from(subst(&f, &vars)?)),
                    (None, Some(k), Some(v)) => n.params.push((k, subst(&v, &vars)?)),
                    _ => {
                        return Err(unsupported(
                            "<param> needs from=, or name= and value=".into(),
                        ))
                    }
                }
            }
            other => {
                return Err(unsupported(format!(
                    "<{}> is not supported here (use ros2 launch)",
                    String::from_utf8_lossy(other)
                )))
            }
        }
    }
    if let Some(k) = overrides.keys().find(|k| !declared.contains(k)) {
        return Err(LaunchError::UnknownArg(k.clone()));
    }
    Ok(nodes)
}

fn attributes(e: &BytesStart) -> Result<BTreeMap<String, String>, String> {
    let mut out = BTreeMap::new();
    for a in e.attributes() {
        let a = a.map_err(|e| e.to_string())?;
        let v = a.unescape_value().map_err(|e| e.to_string())?;
        out.insert(
            String::from_utf8_lossy(a.key.as_ref()).into_owned(),
            v.into_owned(),
        );
    }
    Ok(out)
}

/// `$(var X)` and `$(find-pkg-share hsr_handover)` in `v`.
fn substitute(v: &str, vars: &BTreeMap<String, String>, share: &Path) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = v;
    while let Some(i) = rest.find("$(") {
        out.push_str(&rest[..i]);
        let after = &rest[i + 2..];
        let j = after
            .find(')')
            .ok_or_else(|| format!("unclosed substitution in {v:?}"))?;
        let mut words = after[..j].split_whitespace();
        match (words.next(), words.next(), words.next()) {
            (Some("var"), Some(name), None) => out.push_str(
                vars.get(name)
                    .ok_or_else(|| format!("$(var {name}): no such launch argument"))?,
            ),
            (Some("find-pkg-share"), Some(pkg), None) if pkg == crate::share::PACKAGE => {
                out.push_str(&share.display().to_string())
            }
            _ => {
                return Err(format!(
                    "substitution $({}) is not supported here (use ros2 launch)",
                    &after[..j]
                ))
            }
        }
        rest = &after[j + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

fn truthy(v: &str) -> Result<bool, String> {
    match v.trim().to_ascii_lowercase().as_str() {
        "true" | "1" => Ok(true),
        "false" | "0" => Ok(false),
        other => Err(format!("if=\"{other}\": must be true or false")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped(args: &[(&str, &str)]) -> Result<Vec<NodeLaunch>, LaunchError> {
        let path = crate::share::source_tree().join("launch/handover.launch.xml");
        let args = args
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        read(&path, &args, Path::new("/opt/x/share/hsr_handover"))
    }

    #[test]
    fn the_shipped_launch_file_starts_the_three_nodes_and_the_fake_hsr_on_request() {
        let nodes = shipped(&[]).unwrap();
        let names: Vec<&str> = nodes.iter().map(|n| n.name.as_str()).collect();
        assert_eq!(
            names,
            ["context_estimator", "handover_policy", "dmp_executor"]
        );
        assert_eq!(
            nodes[2].params_files,
            [PathBuf::from(
                "/opt/x/share/hsr_handover/params/dmp_executor.yaml"
            )]
        );
        assert_eq!(
            nodes[2].params,
            [
                ("use_sim_time".into(), "false".into()),
                ("thread_priority".into(), "0".into())
            ]
        );
        // each node its own SROS2 enclave
        let a = nodes[2].ros_args();
        assert_eq!(
            a[a.len() - 2..],
            ["--enclave", "/hsr_handover/dmp_executor"]
        );
        assert_eq!(
            crate::ros::RosArgs::parse(a).unwrap().enclave.as_deref(),
            Some("/hsr_handover/dmp_executor")
        );
        let nodes = shipped(&[("fake_hsr", "true"), ("use_sim_time", "true")]).unwrap();
        assert_eq!(nodes.len(), 4);
        assert_eq!(nodes[3].exec, "fake_hsr");
        assert!(nodes[3]
            .ros_args()
            .contains(&"use_sim_time:=true".to_string()));
        // the context estimator's input: boxes by default, a REP 155 detector on request
        let input = |nodes: &[NodeLaunch]| {
            crate::ros::RosArgs::parse(nodes[0].ros_args())
                .unwrap()
                .params
                .into_iter()
                .find(|(k, _)| k == "input")
                .map(|(_, v)| v)
        };
        assert_eq!(input(&shipped(&[]).unwrap()).as_deref(), Some("detections"));
        let hri = shipped(&[("perception", "ros4hri")]).unwrap();
        assert_eq!(input(&hri).as_deref(), Some("ros4hri"));
        // the real-time priority of every node, as ros2_control's controller_manager runs
        let nodes = shipped(&[("thread_priority", "50")]).unwrap();
        for n in &nodes {
            let p = crate::ros::RosArgs::parse(n.ros_args()).unwrap().params;
            assert!(
                p.contains(&("thread_priority".into(), "50".into())),
                "{}: {p:?}",
                n.name
            );
        }
    }

    #[test]
    fn unknown_arguments_and_constructs_are_named() {
        let e = shipped(&[("fake_robot", "true")]).unwrap_err().to_string();
        assert!(e.contains("fake_robot"), "{e}");
        let e = parse(
            "<launch><include file=\"x\"/></launch>",
            "t.xml",
            &BTreeMap::new(),
            Path::new("/s"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("<include>"), "{e}");
        let e = parse(
            "<launch><node pkg=\"hsr_handover\" exec=\"x\"><param name=\"a\" value=\"$(env HOME)\"/></node></launch>",
            "t.xml",
            &BTreeMap::new(),
            Path::new("/s"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("$(env HOME)"), "{e}");
        let e = parse("<launch><node", "t.xml", &BTreeMap::new(), Path::new("/s"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("t.xml"), "{e}");
    }
}
