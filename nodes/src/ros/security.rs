//! ROS 2 security (SROS2): which enclave of which keystore a node's DDS participant
//! authenticates as, decided from the environment and `--enclave` exactly as rcl does.
//!
//! - `ROS_SECURITY_ENABLE=true` turns security on (any other value, or none, leaves it off).
//! - `ROS_SECURITY_KEYSTORE` is the keystore: the enclave `/a/b` is the directory
//!   `$ROS_SECURITY_KEYSTORE/enclaves/a/b` with the six files of [`ENCLAVE_FILES`], the
//!   layout `ros2 security create_keystore` / `create_enclave` write.
//! - The enclave is `ROS_SECURITY_ENCLAVE_OVERRIDE`, else the node's `--ros-args --enclave`,
//!   else `/`.
//! - `ROS_SECURITY_STRATEGY=Enforce`: a node whose enclave is missing or incomplete does not
//!   start. Otherwise (Permissive, rcl's default) it starts unsecured and warns; in a secured
//!   domain such a node meets no secured peer.
//!
//! The participant then uses DDS Security's builtin plugins (RustDDS): PKI authentication
//! against `identity_ca.cert.pem`, the signed governance and permissions documents checked
//! against `permissions_ca.cert.pem`, and the data protection the governance asks for.

use std::path::{Path, PathBuf};

/// The files of one enclave (rmw_dds_common's names).
pub const ENCLAVE_FILES: [&str; 6] = [
    "identity_ca.cert.pem",
    "cert.pem",
    "key.pem",
    "permissions_ca.cert.pem",
    "governance.p7s",
    "permissions.p7s",
];

/// Security settings of a process: a keystore, and what to do if an enclave is not there.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Security {
    /// `ROS_SECURITY_KEYSTORE`.
    pub keystore: PathBuf,
    /// `ROS_SECURITY_STRATEGY=Enforce`.
    pub enforce: bool,
    /// `ROS_SECURITY_ENCLAVE_OVERRIDE`: this enclave for every node of the process.
    pub enclave_override: Option<String>,
}

/// A security setting that stops the node (Enforce, or a malformed setting).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SecurityError {
    #[error("ROS_SECURITY_ENABLE=true but ROS_SECURITY_KEYSTORE is not set: set it to the keystore (`ros2 security create_keystore`)")]
    NoKeystore,
    #[error(
        "invalid enclave name {0:?}: it must be an absolute name like /hsr_handover/dmp_executor"
    )]
    EnclaveName(String),
    #[error("SECURITY ERROR (ROS_SECURITY_STRATEGY=Enforce): {0}")]
    Enforced(String),
}

/// What a node's participant does when security is enabled.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Decision {
    /// Security enabled, but this enclave is missing or incomplete (Permissive): unsecured,
    /// with this warning.
    Unsecured(String),
    /// Authenticate as the enclave in this directory.
    Enclave { name: String, dir: PathBuf },
}

impl Security {
    /// `None` unless `ROS_SECURITY_ENABLE=true`.
    pub fn from_env() -> Result<Option<Security>, SecurityError> {
        let var = |k: &str| std::env::var(k).ok().filter(|v| !v.trim().is_empty());
        if var("ROS_SECURITY_ENABLE").as_deref().map(str::trim) != Some("true") {
            return Ok(None);
        }
        let keystore = var("ROS_SECURITY_KEYSTORE").ok_or(SecurityError::NoKeystore)?;
        Ok(Some(Security {
            keystore: PathBuf::from(keystore.trim()),
            enforce: var("ROS_SECURITY_STRATEGY").as_deref().map(str::trim) == Some("Enforce"),
            enclave_override: var("ROS_SECURITY_ENCLAVE_OVERRIDE").map(|s| s.trim().to_string()),
        }))
    }

    /// Enforced security with `keystore` (tests, and processes that set it up themselves).
    pub fn enforce(keystore: impl Into<PathBuf>) -> Security {
        Security {
            keystore: keystore.into(),
            enforce: true,
            enclave_override: None,
        }
    }

    /// Where the node with `--enclave` `enclave` (None: `/`) authenticates.
    pub fn decide(&self, enclave: Option<&str>) -> Result<Decision, SecurityError> {
        let name = self
            .enclave_override
            .as_deref()
            .or(enclave)
            .unwrap_or("/")
            .to_string();
        let Some(rel) = name.strip_prefix('/') else {
            return Err(SecurityError::EnclaveName(name));
        };
        if rel.split('/').any(|p| p == ".." || p == ".") || rel.contains("//") {
            return Err(SecurityError::EnclaveName(name));
        }
        let dir = self.keystore.join("enclaves").join(rel);
        let problem = match missing_files(&dir) {
            None => format!(
                "no enclave {name:?} in the keystore {}: {} is not a directory \
                 (create it with `ros2 security create_enclave {} {name}`, or pass --enclave)",
                self.keystore.display(),
                dir.display(),
                self.keystore.display()
            ),
            Some(m) if m.is_empty() => return Ok(Decision::Enclave { name, dir }),
            Some(m) => format!(
                "the enclave {name:?} in {} lacks {}",
                dir.display(),
                m.join(", ")
            ),
        };
        if self.enforce {
            Err(SecurityError::Enforced(problem))
        } else {
            Ok(Decision::Unsecured(format!(
                "{problem}; running WITHOUT security (ROS_SECURITY_STRATEGY is Permissive; \
                 set it to Enforce to refuse)"
            )))
        }
    }
}

/// `None` if `dir` is not a directory, else the enclave files it lacks.
fn missing_files(dir: &Path) -> Option<Vec<&'static str>> {
    if !dir.is_dir() {
        return None;
    }
    Some(
        ENCLAVE_FILES
            .into_iter()
            .filter(|f| !dir.join(f).is_file())
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keystore(enclaves: &[&str]) -> PathBuf {
        let root = std::env::temp_dir().join(format!(
            "hsr-keystore-{}-{}",
            std::process::id(),
            enclaves.join("+").replace('/', "_")
        ));
        let _ = std::fs::remove_dir_all(&root);
        for e in enclaves {
            let d = root.join("enclaves").join(e.trim_start_matches('/'));
            std::fs::create_dir_all(&d).unwrap();
            for f in ENCLAVE_FILES {
                std::fs::write(d.join(f), "x").unwrap();
            }
        }
        root
    }

    #[test]
    fn an_enclave_is_a_directory_of_the_keystore() {
        let root = keystore(&["/hsr_handover/dmp_executor"]);
        let s = Security::enforce(&root);
        assert_eq!(
            s.decide(Some("/hsr_handover/dmp_executor")).unwrap(),
            Decision::Enclave {
                name: "/hsr_handover/dmp_executor".into(),
                dir: root.join("enclaves/hsr_handover/dmp_executor"),
            }
        );
        // the override wins over --enclave
        let o = Security {
            enclave_override: Some("/hsr_handover/dmp_executor".into()),
            ..Security::enforce(&root)
        };
        assert!(matches!(
            o.decide(Some("/elsewhere")),
            Ok(Decision::Enclave { .. })
        ));
    }

    #[test]
    fn a_missing_enclave_is_refused_when_enforced_and_warned_about_when_permissive() {
        let root = keystore(&["/a"]);
        let e = Security::enforce(&root).decide(Some("/b")).unwrap_err();
        assert!(e.to_string().contains("no enclave \"/b\""), "{e}");
        // the default enclave "/" holds no identity in an sros2 keystore
        assert!(Security::enforce(&root).decide(None).is_err());
        let p = Security {
            enforce: false,
            ..Security::enforce(&root)
        };
        match p.decide(Some("/b")).unwrap() {
            Decision::Unsecured(w) => assert!(w.contains("WITHOUT security"), "{w}"),
            d => panic!("{d:?}"),
        }
        std::fs::remove_file(root.join("enclaves/a/permissions.p7s")).unwrap();
        let e = Security::enforce(&root).decide(Some("/a")).unwrap_err();
        assert!(e.to_string().contains("lacks permissions.p7s"), "{e}");
    }

    #[test]
    fn enclave_names_are_absolute_and_stay_inside_the_keystore() {
        let s = Security::enforce(keystore(&[]));
        for bad in ["relative", "/a/../../etc", "/a//b"] {
            assert_eq!(
                s.decide(Some(bad)),
                Err(SecurityError::EnclaveName(bad.into()))
            );
        }
    }
}
