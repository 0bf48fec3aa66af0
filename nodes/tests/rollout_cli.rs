//! `handover rollout` as a user post-processing roll-outs runs it: a batch of goals to CSV
//! and to a NumPy array, read back by NumPy (installed by the test command with
//! `rosbags`), the same numbers in both.

use std::process::Command;

fn repo(p: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(p)
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("hsr_rollout_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `handover rollout` of the suite's DMP to the goals in `goals`, with `args`, into `out`;
/// panics with its stderr if it fails.
fn rollout(goals: &std::path::Path, args: &[&str], out: &std::path::Path) {
    let st = Command::new(env!("CARGO_BIN_EXE_handover"))
        .arg("rollout")
        .arg("--dmp")
        .arg(repo("params/models/handover_dmp.yaml"))
        .arg("--goals")
        .arg(goals)
        .args(args)
        .arg("-o")
        .arg(out)
        .output()
        .expect("handover runs");
    assert!(
        st.status.success(),
        "{}: {}",
        out.display(),
        String::from_utf8_lossy(&st.stderr)
    );
}

#[test]
fn a_batch_rolls_out_to_csv_and_to_npy_with_the_same_numbers() {
    let dir = scratch("cli");
    let goals = dir.join("goals.csv");
    std::fs::write(&goals, "x,y,z\n0.6,0.0,0.9\n0.7,0.1,0.8\n0.5,-0.1,1.0\n").unwrap();
    for out in ["out.csv", "out.npy"] {
        rollout(&goals, &[], &dir.join(out));
    }
    let check = "import sys, numpy as np\n\
                 a = np.load(sys.argv[1])\n\
                 c = np.loadtxt(sys.argv[2], delimiter=',', skiprows=1)\n\
                 assert a.dtype == np.float64 and a.shape == c.shape, (a.dtype, a.shape, c.shape)\n\
                 assert sorted(set(a[:, 0])) == [0.0, 1.0, 2.0]\n\
                 print(a.shape[0], a.shape[1], float(np.abs(a - c).max()))\n";
    let out = Command::new("python3")
        .args(["-c", check])
        .arg(dir.join("out.npy"))
        .arg(dir.join("out.csv"))
        .output()
        .expect("python3 runs (scripts/test.sh installs numpy with rosbags)");
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        out.status.success(),
        "numpy: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let v: Vec<f64> = text
        .split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(v[1], 9.0, "goal, t, x, y, z, qx, qy, qz, qw");
    assert!(v[0] >= 3.0 * 100.0, "rows: {}", v[0]);
    // the CSV has 6 decimals (t: 4): the arrays agree to its rounding
    assert!(v[2] <= 5.1e-5, "largest difference {}", v[2]);
}

/// The batch evaluates the position roll-out as an affine function of the goal and writes
/// the time and orientation text once per sample; `--independent` integrates every goal
/// from scratch and formats every number. The files must be the same, byte for byte.
#[test]
fn a_batch_writes_the_same_file_as_independent_roll_outs() {
    let dir = scratch("same");
    let goals = dir.join("goals.csv");
    // near the file's goal, and metres away from it
    std::fs::write(&goals, "0.6,0.0,0.9\n0.7,0.1,0.8\n-2.5,3.0,0.2\n").unwrap();
    for extra in [&[][..], &["--position-only"][..]] {
        let mut files = Vec::new();
        for mode in [None, Some("--independent")] {
            let out = dir.join(format!("{}{}.csv", extra.len(), mode.is_some()));
            let args: Vec<&str> = extra.iter().copied().chain(mode).collect();
            rollout(&goals, &args, &out);
            files.push(std::fs::read_to_string(&out).unwrap());
        }
        assert_eq!(files[0].lines().count(), 1 + 3 * 131, "{extra:?}");
        assert!(
            files[0] == files[1],
            "{extra:?}: batch and independent files differ"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
