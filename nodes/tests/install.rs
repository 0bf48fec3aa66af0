//! An installed suite finds its defaults without the source tree: `scripts/install.sh
//! --no-build PREFIX` lays out an ament prefix, and the installed policy node, started from
//! elsewhere, loads the policy from PREFIX/share/hsr_handover. `colcon build` of the package
//! (`nodes/package.xml`) installs the same, where `ros2 run` looks.

use std::{
    io::{BufRead, BufReader},
    path::{Path, PathBuf},
    process::{Command, Stdio},
};

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

#[test]
fn an_installed_node_loads_its_defaults_from_the_prefix() {
    let prefix = std::env::temp_dir().join(format!("hsr_install_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&prefix);
    let out = Command::new(repo().join("scripts/install.sh"))
        .arg("--no-build")
        .arg(&prefix)
        .env("CARGO_TARGET_DIR", target())
        .output()
        .expect("install.sh runs");
    succeeded(&out, "install.sh");
    let share = prefix.join("share/hsr_handover");
    for f in [
        "params/dmp_executor.yaml",
        "params/models/handover_policy.yaml",
        "params/models/handover_dmp.yaml",
        "urdf/hsrb.urdf",
        "bags/receiver_stand_sit_lie/metadata.yaml",
        "launch/handover.launch.xml",
        "package.xml",
    ] {
        assert!(share.join(f).exists(), "{f} installed");
    }
    assert!(prefix
        .join("share/ament_index/resource_index/packages/hsr_handover")
        .exists());

    loads_its_policy_from(&prefix.join("bin/handover_policy"), &share, 189);
    let _ = std::fs::remove_dir_all(&prefix);
}

/// `out` is a successful run of `what` (else its output is the failure).
fn succeeded(out: &std::process::Output, what: &str) {
    assert!(
        out.status.success(),
        "{what}: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The binaries this test run was built with (`target/release`).
fn target() -> &'static Path {
    Path::new(env!("CARGO_BIN_EXE_handover"))
        .parent()
        .and_then(Path::parent)
        .expect("target/release")
}

/// Starts the policy node `exe` from elsewhere (on its own `domain`) and checks it loads its
/// policy from `share`.
fn loads_its_policy_from(exe: &Path, share: &Path, domain: u16) {
    let mut node = Command::new(exe)
        .current_dir(std::env::temp_dir())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_LOCALHOST_ONLY", "1")
        .env_remove("HSR_HANDOVER_SHARE")
        .stderr(Stdio::piped())
        .spawn()
        .expect("the installed node starts");
    let mut seen = Vec::new();
    let mut loaded = None;
    for line in BufReader::new(node.stderr.take().unwrap()).lines() {
        let line = line.unwrap_or_default();
        if line.contains("handover_policy.yaml") {
            loaded = Some(line);
            break;
        }
        seen.push(line);
        if seen.len() > 50 {
            break;
        }
    }
    let _ = node.kill();
    let _ = node.wait();
    let loaded = loaded.unwrap_or_else(|| panic!("no policy line: {seen:?}"));
    let want = share.canonicalize().unwrap();
    assert!(
        loaded.contains(&want.display().to_string()),
        "the installed node loads {loaded}, not from {}",
        want.display()
    );
}

/// `colcon build` with the ROS 2 wheels' ament_cmake (the venv scripts/test.sh makes) builds
/// the package from `nodes/package.xml`; the ament index of the installed workspace then
/// resolves `hsr_handover` as `ros2 run` does (ament_index_python), and the node there finds
/// its defaults. The binaries are this test run's (`-DHSR_CARGO_BUILD=OFF`): cargo cannot
/// build inside `cargo test`.
#[test]
fn a_colcon_workspace_builds_the_package_where_ros2_run_finds_it() {
    let venv = hsr_handover_tests::ros_venv();
    let bin = venv.join("bin");
    assert!(
        bin.join("colcon").exists(),
        "{} has no colcon: run scripts/test.sh",
        venv.display()
    );
    let ws = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("colcon_ws");
    let _ = std::fs::remove_dir_all(&ws);
    std::fs::create_dir_all(&ws).unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let out = Command::new(bin.join("colcon"))
        .current_dir(&ws)
        .args(["build", "--base-paths"])
        .arg(repo().join("nodes"))
        .args([
            "--packages-select",
            "hsr_handover",
            "--event-handlers",
            "console_direct+",
            "--cmake-args",
            "-DHSR_CARGO_BUILD=OFF",
        ])
        .env("PATH", &path)
        .env("AMENT_PREFIX_PATH", &venv)
        .env("CMAKE_PREFIX_PATH", &venv)
        .env("CARGO_TARGET_DIR", target())
        .output()
        .expect("colcon runs");
    succeeded(&out, "colcon build");
    // what `ros2 run hsr_handover handover_policy` resolves, after sourcing the workspace
    let out = Command::new("sh")
        .current_dir(&ws)
        .arg("-c")
        .arg(format!(
            ". ./install/setup.sh && {} -c 'from ament_index_python.packages import \
             get_package_prefix; print(get_package_prefix(\"hsr_handover\"))'",
            bin.join("python").display()
        ))
        .env_remove("AMENT_PREFIX_PATH")
        .output()
        .unwrap();
    succeeded(&out, "get_package_prefix");
    let prefix = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    assert_eq!(prefix, ws.join("install/hsr_handover"));
    let lib = prefix.join("lib/hsr_handover");
    for exe in [
        "context_estimator",
        "handover_policy",
        "dmp_executor",
        "fake_hsr",
    ] {
        assert!(lib.join(exe).is_file(), "{exe} in {}", lib.display());
    }
    loads_its_policy_from(
        &lib.join("handover_policy"),
        &prefix.join("share/hsr_handover"),
        188,
    );
}

/// The launch file starts the suite's binaries with params files that exist.
#[test]
fn the_launch_file_names_real_executables_and_params_files() {
    let launch = std::fs::read_to_string(repo().join("launch/handover.launch.xml")).unwrap();
    let mut n = 0;
    for part in launch.split("<node ").skip(1) {
        let attr = |a: &str| {
            part.split(&format!("{a}=\""))
                .nth(1)
                .and_then(|s| s.split('"').next())
                .unwrap_or_else(|| panic!("node without {a}: {part}"))
                .to_string()
        };
        assert_eq!(attr("pkg"), "hsr_handover");
        let exec = attr("exec");
        assert!(
            repo().join(format!("nodes/src/bin/{exec}.rs")).exists(),
            "{exec} is a binary of nodes/"
        );
        let from = part
            .split("from=\"$(var params_dir)/")
            .nth(1)
            .and_then(|s| s.split('"').next())
            .expect("a params file");
        assert!(repo().join("params").join(from).exists(), "params/{from}");
        assert_eq!(from, format!("{exec}.yaml"));
        n += 1;
    }
    assert_eq!(n, 4, "the three nodes and the fake HSR");
}
