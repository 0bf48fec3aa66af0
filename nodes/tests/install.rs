//! An installed suite finds its defaults without the source tree: `scripts/install.sh
//! --no-build PREFIX` lays out an ament prefix, and the installed policy node, started from
//! elsewhere, loads the policy from PREFIX/share/hsr_handover.

use std::{
    io::{BufRead, BufReader},
    path::Path,
    process::{Command, Stdio},
};

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

#[test]
fn an_installed_node_loads_its_defaults_from_the_prefix() {
    let prefix = std::env::temp_dir().join(format!("hsr_install_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&prefix);
    // the binaries this test run was built with
    let target = Path::new(env!("CARGO_BIN_EXE_handover"))
        .parent()
        .and_then(Path::parent)
        .expect("target/release");
    let out = Command::new(repo().join("scripts/install.sh"))
        .arg("--no-build")
        .arg(&prefix)
        .env("CARGO_TARGET_DIR", target)
        .output()
        .expect("install.sh runs");
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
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

    let mut node = Command::new(prefix.join("bin/handover_policy"))
        .current_dir(std::env::temp_dir())
        .env("ROS_DOMAIN_ID", "172")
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
    let _ = std::fs::remove_dir_all(&prefix);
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
