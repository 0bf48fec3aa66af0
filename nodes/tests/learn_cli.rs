//! `handover improve` and `handover simulate --learn` as an operator runs them: on the
//! bundled episode bag (`bags/episodes_preferences`: two rounds of the loop, the second made
//! by an improved policy), the improved policy loads as the policy node would load it, the
//! episodes of the other version are refused by name, and the old file is never overwritten.

use std::process::{Command, Output};

fn repo(p: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(p)
}

fn handover(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_handover"))
        .args(args)
        .output()
        .expect("handover runs")
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("hsr_learn_cli_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn improve_writes_a_new_version_that_loads_and_refuses_the_other_versions_episodes() {
    let dir = scratch("improve");
    let out = dir.join("improved.yaml");
    let bag = repo("bags/episodes_preferences");
    let o = handover(&[
        "improve",
        "--episodes",
        bag.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("a JSON report");
    assert_eq!(report["episodes_used"], 30, "{report:#}");
    let refused = report["refused"].as_array().unwrap();
    assert_eq!(refused.len(), 30);
    assert!(refused
        .iter()
        .all(|r| r["what"].as_str().unwrap().starts_with("goal ")
            && r["why"].as_str().unwrap().contains("no importance weight")));
    assert!(
        report["largest_point_move_m"].as_f64().unwrap()
            <= report["bound_m"].as_f64().unwrap() + 1e-9
    );
    let contexts = report["contexts"].as_array().unwrap();
    assert_eq!(contexts.len(), 3, "one per receiver of the population");
    for c in contexts {
        for k in [
            "predicted_before",
            "predicted_after",
            "point_moved_m",
            "tau_moved_s",
        ] {
            assert!(c[k].as_f64().is_some_and(f64::is_finite), "{k}: {c}");
        }
    }
    // the new file: its version, its parent, and it loads as the policy node loads it
    let (policy, _) = hsr_handover_nodes::handover_policy::load_policy(&out).expect("it loads");
    assert_eq!(policy.version(), report["version"].as_str().unwrap());
    assert_eq!(
        policy.file.parent.as_deref(),
        report["parent_version"].as_str()
    );
    // again from the new one: the bag's second round was made by this very update
    // (`handover simulate --learn` runs the update `handover improve` does, same defaults),
    // so its episodes are the new policy's own and the first round's its parent's: all used
    let again = dir.join("again.yaml");
    let o = handover(&[
        "improve",
        "--episodes",
        bag.to_str().unwrap(),
        "--policy",
        out.to_str().unwrap(),
        "-o",
        again.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let r2: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r2["episodes_used"], 60, "{r2:#}");
    assert_eq!(r2["parent_version"], report["version"]);
    // never over the policy it improves
    let before = std::fs::read(&out).unwrap();
    let o = handover(&[
        "improve",
        "--episodes",
        bag.to_str().unwrap(),
        "--policy",
        out.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("roll back"));
    assert_eq!(std::fs::read(&out).unwrap(), before);
    // no usable episode: exit 1, nothing written
    let empty = dir.join("empty");
    hsr_handover::learning::episodes::write_bag(&[], &empty).unwrap();
    let none = dir.join("none.yaml");
    let o = handover(&[
        "improve",
        "--episodes",
        empty.to_str().unwrap(),
        "-o",
        none.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(!none.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn simulate_learn_prints_the_rounds_records_the_episodes_and_plots_them() {
    let dir = scratch("simulate");
    let bag = dir.join("episodes");
    let plot = dir.join("learning.svg");
    let o = handover(&[
        "simulate",
        "--receivers",
        repo("params/receivers/held_out.yaml").to_str().unwrap(),
        "--learn",
        "1",
        "--per-round",
        "5",
        "--record",
        bag.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rounds = v["rounds"].as_array().unwrap();
    assert_eq!(rounds.len(), 2);
    for r in rounds {
        for k in [
            "round",
            "mean_distance",
            "max_distance",
            "mean_reach_time",
            "not_taken",
            "violations",
        ] {
            assert!(!r[k].is_null(), "{k} in {r}");
        }
        assert_eq!(r["violations"], 0);
    }
    let (episodes, refused) = hsr_handover::learning::episodes::read_bags(&[bag.as_path()]);
    assert!(refused.is_empty());
    let receivers =
        hsr_handover::robot::population::Population::load(&repo("params/receivers/held_out.yaml"))
            .unwrap()
            .receivers
            .len();
    assert_eq!(episodes.len(), 2 * 5 * receivers);
    assert!(std::fs::read_to_string(&plot).unwrap().contains("<svg"));
    let _ = std::fs::remove_dir_all(&dir);
}
