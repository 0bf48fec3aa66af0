//! `--ros-args` command-line parsing, as rcl does it.
//!
//! Supported inside a `--ros-args ... [--]` section (several sections may appear):
//! `--params-file FILE`, `-p`/`--param NAME:=VALUE`, `-r`/`--remap [NODE:]FROM:=TO`
//! (including `__node:=NAME` and `__ns:=/NS`), `--log-level [NAME:=]LEVEL`,
//! `-e`/`--enclave E` (accepted and ignored). Everything outside a ROS section is
//! returned as `rest` for the program's own CLI.

use std::path::PathBuf;

/// What `--ros-args` said.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RosArgs {
    /// `-r __node:=NAME`
    pub node_name: Option<String>,
    /// `-r __ns:=/NS`
    pub namespace: Option<String>,
    /// `--params-file` in order of appearance (later files override earlier ones).
    pub params_files: Vec<PathBuf>,
    /// `-p NAME:=VALUE` in order (override params files).
    pub params: Vec<(String, String)>,
    /// `-r FROM:=TO` topic remappings (optionally restricted to one node: `node:from:=to`).
    pub remaps: Vec<Remap>,
    /// `--log-level`.
    pub log_level: Option<String>,
    /// `-e` / `--enclave`: the SROS2 enclave the node authenticates as ([`super::security`]).
    pub enclave: Option<String>,
    /// Arguments that are not ROS arguments.
    pub rest: Vec<String>,
}

/// One `-r` rule.
#[derive(Debug, Clone, PartialEq)]
pub struct Remap {
    pub node: Option<String>,
    pub from: String,
    pub to: String,
}

/// A malformed ROS argument.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ArgsError {
    #[error("{0} needs a value")]
    MissingValue(String),
    #[error("malformed {flag} argument {value:?}: expected NAME:=VALUE")]
    Malformed { flag: String, value: String },
    #[error("unknown ROS argument {0:?} (supported: --params-file, -p/--param, -r/--remap, --log-level, -e/--enclave)")]
    Unknown(String),
}

fn split_assign(flag: &str, v: &str) -> Result<(String, String), ArgsError> {
    match v.split_once(":=") {
        Some((a, b)) if !a.is_empty() => Ok((a.to_string(), b.to_string())),
        _ => Err(ArgsError::Malformed {
            flag: flag.to_string(),
            value: v.to_string(),
        }),
    }
}

impl RosArgs {
    /// Parses the arguments after the program name.
    pub fn parse<I, S>(args: I) -> Result<RosArgs, ArgsError>
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        let mut out = RosArgs::default();
        let mut it = args.into_iter().map(Into::into).peekable();
        let mut in_ros = false;
        while let Some(a) = it.next() {
            if a == "--ros-args" {
                in_ros = true;
                continue;
            }
            if !in_ros {
                out.rest.push(a);
                continue;
            }
            let mut value = |flag: &str| {
                it.next()
                    .ok_or_else(|| ArgsError::MissingValue(flag.to_string()))
            };
            match a.as_str() {
                "--" => in_ros = false,
                "--params-file" => out
                    .params_files
                    .push(PathBuf::from(value("--params-file")?)),
                "-p" | "--param" => {
                    let v = value(&a)?;
                    out.params.push(split_assign(&a, &v)?);
                }
                "-r" | "--remap" => {
                    let v = value(&a)?;
                    let (lhs, to) = split_assign(&a, &v)?;
                    // `node:from` restricts the rule to one node; `/topic` names contain no ':'.
                    let (node, from) = match lhs.split_once(':') {
                        Some((n, f)) if !n.is_empty() && !f.is_empty() => {
                            (Some(n.to_string()), f.to_string())
                        }
                        _ => (None, lhs),
                    };
                    match from.as_str() {
                        "__node" | "__name" => out.node_name = Some(to),
                        "__ns" => out.namespace = Some(to),
                        _ => out.remaps.push(Remap { node, from, to }),
                    }
                }
                "--log-level" => {
                    let v = value("--log-level")?;
                    out.log_level = Some(v.rsplit(":=").next().unwrap_or(&v).to_string());
                }
                "-e" | "--enclave" => out.enclave = Some(value(&a)?),
                other => return Err(ArgsError::Unknown(other.to_string())),
            }
        }
        Ok(out)
    }

    /// Resolves a topic name for the node `node_name` in namespace `ns`, applying remaps.
    /// Relative names are put in the namespace (as rcl does); the result is absolute.
    pub fn resolve_topic(&self, node_name: &str, ns: &str, topic: &str) -> String {
        let absolute = |t: &str| -> String {
            if t.starts_with('/') {
                t.to_string()
            } else if let Some(rest) = t.strip_prefix("~/") {
                format!("{}/{}/{}", ns.trim_end_matches('/'), node_name, rest)
            } else {
                format!("{}/{}", ns.trim_end_matches('/'), t)
            }
        };
        let name = absolute(topic);
        for r in &self.remaps {
            if r.node.as_deref().is_some_and(|n| n != node_name) {
                continue;
            }
            if absolute(&r.from) == name {
                return absolute(&r.to);
            }
        }
        name
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_a_full_ros_section() {
        let a = RosArgs::parse([
            "--verbose",
            "--ros-args",
            "--params-file",
            "p.yaml",
            "-p",
            "rate:=50.0",
            "-r",
            "/joint_states:=/hsrb/joint_states",
            "-r",
            "__node:=hsr",
            "-r",
            "__ns:=/robot",
            "--log-level",
            "debug",
            "--enclave",
            "/hsr_handover/fake_hsr",
            "--",
            "tail",
        ])
        .unwrap();
        assert_eq!(a.enclave.as_deref(), Some("/hsr_handover/fake_hsr"));
        assert_eq!(a.rest, vec!["--verbose", "tail"]);
        assert_eq!(a.params_files, vec![PathBuf::from("p.yaml")]);
        assert_eq!(a.params, vec![("rate".into(), "50.0".into())]);
        assert_eq!(a.node_name.as_deref(), Some("hsr"));
        assert_eq!(a.namespace.as_deref(), Some("/robot"));
        assert_eq!(a.log_level.as_deref(), Some("debug"));
        assert_eq!(
            a.resolve_topic("hsr", "/robot", "/joint_states"),
            "/hsrb/joint_states"
        );
        assert_eq!(a.resolve_topic("hsr", "/robot", "status"), "/robot/status");
        assert_eq!(a.resolve_topic("hsr", "/", "/other"), "/other");
    }

    #[test]
    fn node_specific_remap_only_applies_to_that_node() {
        let a = RosArgs::parse(["--ros-args", "-r", "fake_hsr:/a:=/b"]).unwrap();
        assert_eq!(a.resolve_topic("fake_hsr", "/", "/a"), "/b");
        assert_eq!(a.resolve_topic("other", "/", "/a"), "/a");
    }

    #[test]
    fn malformed_arguments_are_errors() {
        assert_eq!(
            RosArgs::parse(["--ros-args", "-p"]),
            Err(ArgsError::MissingValue("-p".into()))
        );
        assert!(matches!(
            RosArgs::parse(["--ros-args", "-p", "novalue"]),
            Err(ArgsError::Malformed { .. })
        ));
        assert!(matches!(
            RosArgs::parse(["--ros-args", "--bogus"]),
            Err(ArgsError::Unknown(_))
        ));
    }
}
