//! The edges a new user meets with the `handover` command line, each as they met it: bad
//! numbers, negative values, output into a closed pipe, a policy asked about a receiver it was
//! never trained on, a bag cut short, JSON fields, and the documentation against `--help`.

use std::{
    io::Read,
    process::{Command, Output, Stdio},
};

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

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("hsr_cli_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Exit 2 for a wrong command line (clap's errors and the commands' own range checks
/// alike), with the offending option named; negative numbers parse (and are refused where
/// they make no sense).
#[test]
fn bad_numbers_are_usage_errors_with_exit_code_2() {
    let policy = repo("params/models/handover_policy.yaml");
    let policy = policy.to_str().unwrap();
    for (args, says) in [
        (vec!["simulate", "--noise", "nan"], "not a finite number"),
        (vec!["simulate", "--noise=-1"], "negative"),
        (vec!["simulate", "--runs", "0"], "at least 1"),
        (vec!["execute", "--fragility", "-1"], "outside [0, 1]"),
        (
            vec![
                "plan",
                "--policy",
                policy,
                "--posture",
                "standing",
                "--fragility",
                "2",
            ],
            "outside [0, 1]",
        ),
        (
            vec!["plan", "--policy", policy, "--posture", "walking"],
            "walking",
        ),
        (
            vec![
                "plan",
                "--policy",
                policy,
                "--posture",
                "standing",
                "--receiver",
                "1,nan",
            ],
            "--receiver",
        ),
        (
            vec![
                "release-detect",
                "--bag",
                "x",
                "--topic",
                "/w",
                "--start",
                "3",
                "--end",
                "2",
            ],
            "before --end",
        ),
        (
            vec!["rollout", "--dmp", "x", "-o", "y", "--dt", "0"],
            "above 0",
        ),
        (
            vec!["bag", "play", "x", "--rate", "inf"],
            "not a finite number",
        ),
        (
            vec!["fk", "--joints", "arm_lift_joint=5"],
            "outside its limits",
        ),
        (vec!["fk", "--joints", "elbow=1"], "unknown joint"),
        (vec!["demo", "--sim-rate", "-5"], "above 0"),
        (vec!["launch", "fake_hsr"], "NAME:=VALUE"),
    ] {
        let o = handover(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(says), "{args:?}: {}", text(&o));
    }
    // a command that runs and fails is 1
    let o = handover(&["bag", "info", "/nonexistent/bag"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    // a negative number where one makes sense parses
    let o = handover(&[
        "plan",
        "--policy",
        policy,
        "--posture",
        "standing",
        "--receiver",
        "1.0,-0.2",
    ]);
    assert!(o.status.success(), "{}", text(&o));
}

/// `handover fk ... | head -1`: the reader goes away, the program ends quietly (SIGPIPE),
/// no panic (exit 101) and no "Broken pipe" message.
#[test]
fn output_into_a_closed_pipe_ends_quietly() {
    use std::os::unix::process::ExitStatusExt;
    let mut child = Command::new(env!("CARGO_BIN_EXE_handover"))
        .args(["bag", "synth", "--list"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // as `head` exits before reading
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    assert_ne!(status.code(), Some(101), "panicked: {err}");
    assert!(
        !err.contains("panicked") && !err.contains("Broken pipe"),
        "{err}"
    );
    assert!(
        status.success() || status.signal() == Some(libc_sigpipe()),
        "{status:?}: {err}"
    );
}

fn libc_sigpipe() -> i32 {
    13
}

/// The policy outside what it was trained on: a receiver at the robot's centre gets no point
/// behind the robot but a refusal naming them; a far one the nearest trained receiver's speed.
#[test]
fn the_policy_refuses_a_point_behind_the_robot_and_says_when_it_extrapolates() {
    let policy = repo("params/models/handover_policy.yaml");
    let policy = policy.to_str().unwrap();
    let plan = |r: &str| {
        handover(&[
            "plan",
            "--policy",
            policy,
            "--posture",
            "standing",
            &format!("--receiver={r}"),
        ])
    };
    let o = plan("0,0");
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains("(0.00, 0.00) m is outside what the policy was trained on")
            && text(&o).contains("not in front of the robot"),
        "{}",
        text(&o)
    );
    let json = |o: &Output| -> serde_json::Value {
        assert!(o.status.success(), "{}", text(o));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let near = json(&plan("1,0"));
    let far = json(&plan("5,0"));
    assert_eq!(near["training_domain"]["inside"], true);
    assert_eq!(far["training_domain"]["inside"], false);
    assert_eq!(far["training_domain"]["evaluated_at_receiver"][0], 1.2);
    let tau = |v: &serde_json::Value| v["tau"].as_f64().unwrap();
    assert!(
        tau(&far) > 0.5 * tau(&near),
        "far {} near {}",
        tau(&far),
        tau(&near)
    );
    // the point moves with the receiver: 4 m further
    let gx = |v: &serde_json::Value| v["goal"][0].as_f64().unwrap();
    assert!(gx(&far) > gx(&near) + 3.5);
}

/// A bag cut at half its size (a recording that ended with the robot's power): `bag info`
/// says so, `release-detect` and `learn-dmp` read what it has, with a warning.
#[test]
fn a_bag_cut_short_is_read_up_to_the_cut() {
    let dir = scratch("cut");
    let kth = repo("../shared/bags/kth_handover_demo/kth_handover_demo.mcap");
    let data = std::fs::read(&kth).expect("the KTH bag in ../shared");
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &data[..data.len() / 2]).unwrap();
    let cut = cut.to_str().unwrap();
    let o = handover(&["bag", "info", cut]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("Cut short:") && text(&o).contains("/mocap/baton"),
        "{}",
        text(&o)
    );
    let o = handover(&[
        "release-detect",
        "--bag",
        cut,
        "--topic",
        "/wrench/interaction",
        "--start",
        "0.5",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("warning:"),
        "{}",
        text(&o)
    );
    let out = dir.join("dmp.yaml");
    let o = handover(&[
        "learn-dmp",
        "--bag",
        cut,
        "--start",
        "1.9",
        "--end",
        "2.9",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(out.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `handover simulate`'s JSON names its figures and says what the counts are; `train
/// --synthetic -o` writes its learning curve.
#[test]
fn json_outputs_have_named_rounded_fields_and_synthetic_writes_its_curve() {
    let o = handover(&["simulate", "--runs", "2"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    let b = &v["batches"][0];
    for k in ["median", "p95", "max"] {
        let x = b["pull_to_release_ms"][k].as_f64().unwrap();
        assert_eq!((x * 10.0).round() / 10.0, x, "{k} rounded: {x}");
    }
    for k in ["taken", "fell", "kept", "handed_over_but_fell"] {
        assert!(b["object"][k].is_u64(), "{k}: {b}");
    }
    assert!(b["results"].is_object() && b["false_releases"].is_u64());
    let dir = scratch("synthetic");
    let curve = dir.join("curve.csv");
    let o = handover(&[
        "train",
        "--synthetic",
        "--dim",
        "3",
        "-o",
        curve.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let csv = std::fs::read_to_string(&curve).expect("the curve was written");
    assert!(
        csv.starts_with("rollouts,reward\n") && csv.lines().count() > 2,
        "{csv}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// docs/cli.md and `--help` agree: every command of `handover --help` is documented, and
/// every `--option` docs/cli.md gives a command is one its `--help` knows.
#[test]
fn the_documented_cli_is_the_cli() {
    let doc = std::fs::read_to_string(repo("docs/cli.md")).unwrap();
    let top = text(&handover(&["--help"]));
    let commands: Vec<String> = top
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .filter(|c| c != "help")
        .collect();
    assert!(commands.len() >= 10, "{top}");
    for c in &commands {
        assert!(
            doc.contains(&format!("`handover {c}")),
            "docs/cli.md does not document `handover {c}`"
        );
    }
    // `handover <cmd> [<sub>] ...` lines of the documentation, with their --options
    for line in doc.lines().filter(|l| l.contains("`handover ")) {
        for usage in line.split("`handover ").skip(1) {
            let usage = usage.split('`').next().unwrap_or("");
            let mut words = usage.split_whitespace();
            let Some(cmd) = words.next() else { continue };
            if !commands.iter().any(|c| c == cmd) {
                continue;
            }
            let mut path = vec![cmd.to_string()];
            if cmd == "bag" {
                if let Some(sub) = words.next() {
                    path.push(
                        sub.trim_end_matches(['|', ','])
                            .split('|')
                            .next()
                            .unwrap()
                            .to_string(),
                    );
                }
            }
            let mut args: Vec<&str> = path.iter().map(String::as_str).collect();
            args.push("--help");
            let help = text(&handover(&args));
            for w in usage
                .split(|c: char| c.is_whitespace() || c == '[' || c == ']' || c == '|' || c == '=')
            {
                if let Some(opt) = w.strip_prefix("--") {
                    let opt =
                        opt.trim_end_matches(|c: char| !c.is_ascii_alphanumeric() && c != '-');
                    if opt.is_empty() {
                        continue;
                    }
                    assert!(
                        help.contains(&format!("--{opt}")),
                        "docs/cli.md: `handover {}` has --{opt}, its --help does not:\n{help}",
                        path.join(" ")
                    );
                }
            }
        }
    }
    // launch's arguments, as the docs give them
    let launch = text(&handover(&["launch", "--help"]));
    for a in [
        "fake_hsr:=",
        "use_sim_time:=",
        "thread_priority:=",
        "params_dir:=",
    ] {
        assert!(launch.contains(a), "launch --help lacks {a}:\n{launch}");
    }
    // help texts name files that exist
    for c in &commands {
        let help = text(&handover(&[c, "--help"]));
        for w in help.split(|ch: char| {
            ch.is_whitespace() || ch == '(' || ch == ')' || ch == ',' || ch == ';'
        }) {
            if w.starts_with("src/") && w.ends_with(".rs") {
                assert!(
                    repo(w).exists(),
                    "`handover {c} --help` names {w}, which does not exist"
                );
            }
        }
    }
}

/// `handover report` on a bag with no hand-over in it (a detections bag) or on no bag at all
/// says why and writes nothing; on a corrupt params file it names the file.
#[test]
fn a_report_of_a_bag_without_handovers_says_why_and_writes_nothing() {
    let dir = scratch("report");
    let page = dir.join("page.html");
    let path = |p: &std::path::Path| p.display().to_string();
    let (page_s, detections) = (path(&page), path(&repo("bags/receiver_standing")));
    let o = handover(&["report", &detections, "-o", &page_s]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("has no hand-over goal"), "{}", text(&o));
    let missing = path(&dir.join("no_such_bag"));
    let o = handover(&["report", &missing, "-o", &page_s]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("no_such_bag"), "{}", text(&o));
    let bad = dir.join("bad.yaml");
    std::fs::write(&bad, "dmp_executor: [not, a, map").expect("the scratch directory is writable");
    let o = handover(&[
        "report",
        &detections,
        "-o",
        &page_s,
        "--params",
        &path(&bad),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("bad.yaml"), "{}", text(&o));
    assert!(!page.exists(), "no page is written");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `bag synth --world` writes a furniture scenario's world file the fake HSR loads, with the
/// receiver's place in its header; an unknown name is a usage error naming the known ones.
#[test]
fn a_furniture_world_is_written_for_the_fake_hsr() {
    let dir = scratch("world");
    let file = dir.join("chair.yaml");
    let o = handover(&[
        "bag",
        "synth",
        "--world",
        "chair_pushed",
        "-o",
        file.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let written = std::fs::read_to_string(&file).unwrap();
    assert!(
        written.starts_with("# furniture scenario chair_pushed: a lying receiver"),
        "{written}"
    );
    let world = hsr_handover::robot::world::World::load(&file).unwrap();
    let names: Vec<&str> = world.obstacles.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["bed", "chair"]);
    assert_eq!(world.obstacles[1].after_base_moved, Some(0.05));
    let o = handover(&[
        "bag",
        "synth",
        "--world",
        "sofa",
        "-o",
        file.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("footstool_pushed"), "{}", text(&o));
    let _ = std::fs::remove_dir_all(&dir);
}
