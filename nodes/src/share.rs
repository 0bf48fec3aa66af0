//! Where the suite's shipped data is found — params files, the learned models, the URDF, the
//! bundled bags — so an installed binary finds its defaults without the source tree.
//!
//! A file `rel` (e.g. `params/models/handover_policy.yaml`) is looked up in, in order:
//! 1. `$HSR_HANDOVER_SHARE` (an operator's override);
//! 2. the install prefix next to the executable: `<prefix>/share/hsr_handover/` for
//!    `<prefix>/bin/<exe>` and `<prefix>/lib/hsr_handover/<exe>` (the layout
//!    `scripts/install.sh PREFIX` writes, which is also an ament/colcon install prefix);
//! 3. the source tree the binary was built from (`cargo run`).

use std::path::{Path, PathBuf};

/// The package's name in an install prefix (`share/<name>`, `lib/<name>`).
pub const PACKAGE: &str = "hsr_handover";
/// The environment variable that overrides where the shipped data is.
pub const SHARE_ENV: &str = "HSR_HANDOVER_SHARE";

/// A shipped file that is nowhere to be found.
#[derive(Debug, thiserror::Error)]
#[error("{rel} not found; looked in {}: set {SHARE_ENV} to the directory that holds params/, urdf/ and bags/ (scripts/install.sh PREFIX puts them in PREFIX/share/{PACKAGE})", .tried.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))]
pub struct NotFound {
    pub rel: String,
    pub tried: Vec<PathBuf>,
}

/// The directories searched, in order.
pub fn search_path() -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    if let Some(d) = std::env::var_os(SHARE_ENV).filter(|d| !d.is_empty()) {
        dirs.push(PathBuf::from(d));
    }
    if let Some(exe_dir) = std::env::current_exe()
        .ok()
        .and_then(|e| e.canonicalize().ok())
        .and_then(|e| e.parent().map(Path::to_path_buf))
    {
        dirs.extend(prefix_shares(&exe_dir));
    }
    dirs.push(source_tree());
    dirs
}

/// `<prefix>/share/hsr_handover` for an executable in `<prefix>/bin` or
/// `<prefix>/lib/hsr_handover`.
fn prefix_shares(exe_dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if exe_dir.file_name().is_some_and(|n| n == "bin") {
        if let Some(prefix) = exe_dir.parent() {
            out.push(prefix.join("share").join(PACKAGE));
        }
    }
    if exe_dir.file_name().is_some_and(|n| n == PACKAGE) {
        if let Some(prefix) = exe_dir.parent().and_then(Path::parent) {
            out.push(prefix.join("share").join(PACKAGE));
        }
    }
    out
}

/// The repository the binary was built from.
pub fn source_tree() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// The first existing `dir/rel` on the search path.
pub fn find(rel: &str) -> Result<PathBuf, NotFound> {
    let tried: Vec<PathBuf> = search_path().into_iter().map(|d| d.join(rel)).collect();
    tried
        .iter()
        .find(|p| p.exists())
        .cloned()
        .ok_or_else(|| NotFound {
            rel: rel.to_string(),
            tried,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_install_prefix_is_found_from_bin_and_from_lib_of_the_package() {
        assert_eq!(
            prefix_shares(Path::new("/opt/hsr/bin")),
            vec![PathBuf::from("/opt/hsr/share/hsr_handover")]
        );
        assert_eq!(
            prefix_shares(Path::new("/opt/hsr/lib/hsr_handover")),
            vec![PathBuf::from("/opt/hsr/share/hsr_handover")]
        );
        assert!(prefix_shares(Path::new("/work/target/release")).is_empty());
    }

    #[test]
    fn shipped_files_are_found_and_a_missing_one_names_where_it_looked() {
        assert!(find("params/dmp_executor.yaml").unwrap().exists());
        let e = find("params/no_such_file.yaml").unwrap_err().to_string();
        assert!(
            e.contains("no_such_file.yaml") && e.contains(SHARE_ENV),
            "{e}"
        );
    }
}
