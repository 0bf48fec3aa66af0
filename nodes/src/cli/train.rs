//! `handover train` (model-based C-REPS, or the synthetic benchmark) and `handover plan`
//! (the policy's plan for one context, the same code the `handover_policy` node runs).

use std::{
    io::Write,
    path::{Path, PathBuf},
    process::ExitCode,
};

use clap::{value_parser, Arg, ArgAction, ArgMatches, Command};
use hsr_handover::{
    learning::synthetic,
    learning::training::{curve_csv, curve_figure, Progress, TrainConfig, Trainer},
    perception::posture::Posture,
    policy::context::HandoverContext,
};
use nalgebra::Vector2;
use tokio::runtime::Runtime;

use super::{
    args::{count, number_arg, numbers, unit, usage},
    CmdResult,
};

pub fn commands() -> Vec<Command> {
    vec![
        Command::new("train")
            .about("Train the hand-over policy with model-based C-REPS (or run the synthetic C-REPS benchmark)")
            .arg(
                Arg::new("dmp")
                    .long("dmp")
                    .value_parser(value_parser!(PathBuf))
                    .required_unless_present("synthetic"),
            )
            .arg(
                Arg::new("config")
                    .long("config")
                    .value_parser(value_parser!(PathBuf))
                    .required_unless_present("synthetic"),
            )
            .arg(
                Arg::new("out")
                    .short('o')
                    .long("output")
                    .value_parser(value_parser!(PathBuf))
                    .required_unless_present("synthetic"),
            )
            .arg(
                Arg::new("seed")
                    .long("seed")
                    .value_parser(value_parser!(u64))
                    .help("overrides the config's seed (synthetic: the problem's seed, default 0)"),
            )
            .arg(
                Arg::new("curve")
                    .long("curve")
                    .value_parser(value_parser!(PathBuf))
                    .help("learning-curve CSV [default: <output>_curve.csv]"),
            )
            .arg(
                Arg::new("plot")
                    .long("plot")
                    .value_parser(value_parser!(PathBuf))
                    .help("learning-curve SVG [default: <output>_curve.svg]"),
            )
            .arg(
                Arg::new("synthetic")
                    .long("synthetic")
                    .action(ArgAction::SetTrue)
                    .help("the synthetic benchmark R = -|w - M s - b|^2 (src/learning/synthetic.rs); -o then writes its learning curve (CSV: rollouts,reward)"),
            )
            .arg(
                Arg::new("dim")
                    .long("dim")
                    .value_parser(count())
                    .default_value("10")
                    .help("synthetic: dimension of w"),
            ),
        Command::new("plan")
            .about("Print the policy's hand-over plan for one context as JSON")
            .arg(
                Arg::new("policy")
                    .long("policy")
                    .value_parser(value_parser!(PathBuf))
                    .required(true),
            )
            .arg(
                Arg::new("posture")
                    .long("posture")
                    .required(true)
                    .help("standing, sitting or lying"),
            )
            .arg(
                Arg::new("receiver")
                    .long("receiver")
                    .default_value("1.0,0.078")
                    .allow_hyphen_values(true)
                    .help("receiver x,y in base_footprint (m)"),
            )
            .arg(number_arg("fragility", unit(), "object/situation fragility in [0, 1]").default_value("0"))
            .arg(
                Arg::new("counter")
                    .long("counter")
                    .value_parser(["0", "1"])
                    .default_value("0"),
            ),
    ]
}

pub fn dispatch(name: &str, a: &ArgMatches, _rt: &Runtime) -> Option<CmdResult> {
    match name {
        "train" if a.get_flag("synthetic") => Some(train_synthetic(a)),
        "train" => Some(train(a)),
        "plan" => Some(plan(a)),
        _ => None,
    }
}

fn with_suffix(out: &Path, suffix: &str) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "policy".into());
    out.with_file_name(format!("{stem}{suffix}"))
}

fn progress_line(p: &Progress) {
    let width = 24;
    let done = p.iteration * width / p.iterations.max(1);
    let bar: String = "#".repeat(done) + &".".repeat(width - done);
    eprint!(
        "\r[{bar}] it {:>3}/{} roll-outs {:>5}  mean R {:>9.2}  KL {:.3}  eta {:>9.3e}  err cm {:.2}/{:.2}/{:.2} ",
        p.iteration,
        p.iterations,
        p.rollouts,
        p.update.mean_reward,
        p.update.kl,
        p.update.eta,
        p.eval_errors[0] * 100.0,
        p.eval_errors[1] * 100.0,
        p.eval_errors[2] * 100.0
    );
    let _ = std::io::stderr().flush();
}

/// The DMP path as the policy file should reference it: relative when it is next to the
/// output, else absolute.
pub(crate) fn dmp_reference(dmp: &Path, out: &Path) -> PathBuf {
    let abs = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let out_dir = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let dmp_abs = abs(dmp);
    match (dmp_abs.parent(), dmp_abs.file_name()) {
        (Some(parent), Some(name)) if parent == abs(out_dir) => PathBuf::from(name),
        _ => dmp_abs,
    }
}

fn train(a: &ArgMatches) -> CmdResult {
    let dmp_path = a.get_one::<PathBuf>("dmp").ok_or("--dmp is required")?;
    let config_path = a
        .get_one::<PathBuf>("config")
        .ok_or("--config is required")?;
    let out = a.get_one::<PathBuf>("out").ok_or("-o is required")?;
    let mut cfg = TrainConfig::load(config_path).map_err(|e| e.to_string())?;
    if let Some(seed) = a.get_one::<u64>("seed") {
        cfg.seed = *seed;
    }
    let dmp = hsr_handover::skill::dmp::CartesianDmp::load_yaml(dmp_path)
        .map(|(d, _)| d.position().clone())
        .map_err(|e| format!("DMP {}: {e}", dmp_path.display()))?;
    let curve_path = a
        .get_one::<PathBuf>("curve")
        .cloned()
        .unwrap_or_else(|| with_suffix(out, "_curve.csv"));
    let plot_path = a
        .get_one::<PathBuf>("plot")
        .cloned()
        .unwrap_or_else(|| with_suffix(out, "_curve.svg"));
    let trainer = Trainer::new(cfg.clone(), dmp).map_err(|e| e.to_string())?;
    eprintln!(
        "training: {} iterations x {} roll-outs, {:?} features, outputs {:?}, seed {}",
        cfg.iterations,
        cfg.samples_per_iteration,
        cfg.policy.features,
        cfg.policy.outputs,
        cfg.seed
    );
    let t0 = std::time::Instant::now();
    let trained = trainer.train(progress_line).map_err(|e| {
        eprintln!();
        e.to_string()
    })?;
    eprintln!();
    let secs = t0.elapsed().as_secs_f64();

    let table = trainer.table(&trained.policy).map_err(|e| e.to_string())?;
    let general = trainer
        .generalisation(&trained.policy, 60, cfg.seed)
        .map_err(|e| e.to_string())?;
    let contrast = trainer
        .speed_contrast(&trained.policy)
        .map_err(|e| e.to_string())?;
    let bodies = match cfg.contexts.body {
        Some(_) => trainer
            .body_table(&trained.policy, &STATURES)
            .map_err(|e| e.to_string())?,
        None => vec![],
    };

    let err = |label: &str| {
        table
            .iter()
            .find(|r| r.label == label)
            .map(|r| r.eval.position_error())
            .unwrap_or(f64::NAN)
    };
    let provenance = serde_yaml::to_value(serde_json::json!({
        "method": "model-based C-REPS (handover train)",
        "config": config_path.display().to_string(),
        "seed": cfg.seed,
        "learning_rollouts": trained.rollouts,
        "evaluation_rollouts": trained.eval_rollouts,
        // what the rehearsal planned with: a test fails if params/dmp_executor.yaml changes
        // without a retrain
        "executor": cfg.robot.executor.planning_settings(),
        "position_error_m_at_training_receiver": Posture::KNOWN
            .iter()
            .map(|p| (p.name().to_string(), serde_json::json!(err(&format!("{p} f=0")))))
            .collect::<serde_json::Map<_, _>>(),
    }))
    .map_err(|e| e.to_string())?;
    let file = trainer.policy_file(&trained, &dmp_reference(dmp_path, out), provenance);
    let text = serde_yaml::to_string(&file).map_err(|e| e.to_string())?;
    let header = format!(
        "# Hand-over policy omega = a + A phi(c), trained by `handover train --dmp {} --config {} -o {} --seed {}`\n# phi(c) = {:?} features of [{}] (src/policy/upper_level.rs)\n",
        dmp_path.display(),
        config_path.display(),
        out.display(),
        cfg.seed,
        cfg.policy.features,
        hsr_handover::policy::context::CONTEXT_LABELS.join(", ")
    );
    std::fs::write(out, header + &text)
        .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    std::fs::write(&curve_path, curve_csv(&trained.curve))
        .map_err(|e| format!("cannot write {}: {e}", curve_path.display()))?;
    curve_figure(&trained.curve)
        .save_svg(&plot_path)
        .map_err(|e| format!("cannot write {}: {e}", plot_path.display()))?;

    println!(
        "{} learning roll-outs (+{} evaluation roll-outs of the mean policy) in {:.1} s",
        trained.rollouts, trained.eval_rollouts, secs
    );
    println!(
        "{:<22} {:>22} {:>9} {:>7} {:>17} {:>10} {:>9} {:>7}",
        "context (receiver 1.0, 0.078)",
        "planned position (m)",
        "error cm",
        "tau s",
        "duration s (target)",
        "peak m/s",
        "clear cm",
        "PWTD cm"
    );
    for r in &table {
        let e = &r.eval;
        let p = e.rollout.presented();
        let clearance = if e.context.counter {
            let pen = trainer
                .config
                .targets
                .counter_penetration(&e.context, &e.rollout.path);
            format!("{:.1}", -pen * 100.0)
        } else {
            "-".into()
        };
        println!(
            "{:<30} ({:.3}, {:.3}, {:.3}) {:>9.2} {:>7.2} {:>8.2} ({:>6.2}) {:>10.3} {:>9} {:>7.2}{}",
            r.label,
            p.x,
            p.y,
            p.z,
            e.position_error() * 100.0,
            e.rollout.tau,
            e.rollout.duration.unwrap_or(f64::NAN),
            e.target_duration,
            e.rollout.peak_speed.unwrap_or(f64::NAN),
            clearance,
            e.rollout.pwtd * 100.0,
            match (&e.rollout.refused, e.out_of_domain) {
                (Some(r), _) => format!("  REFUSED: {r}"),
                (None, true) => format!(
                    "  REFUSED: omega {:?} outside the motion's domain",
                    e.omega.as_slice()
                ),
                (None, false) => String::new(),
            }
        );
    }
    println!(
        "held-out contexts ({}): position error mean {:.2} cm, max {:.2} cm; duration error mean {:.1} %, max {:.1} %; refused {}",
        general.contexts,
        general.mean_position_error * 100.0,
        general.max_position_error * 100.0,
        general.mean_duration_error * 100.0,
        general.max_duration_error * 100.0,
        general.refused
    );
    println!(
        "  (duration error vs. the target, or vs. the fastest the speed limit allows when the target is faster: {} contexts, up to {:.1} % over their target)",
        general.speed_limited,
        general.max_speed_limited_excess * 100.0
    );
    if !bodies.is_empty() {
        println!(
            "held-out contexts: hand-over height error mean {:.2} cm, max {:.2} cm",
            general.mean_height_error * 100.0,
            general.max_height_error * 100.0
        );
        println!(
            "{:<9} {:>9} {:>10} {:>10} {:>10} {:>9} {:>11}",
            "posture", "stature m", "support m", "target m", "height m", "error cm", "shoulder m"
        );
        for r in &bodies {
            println!(
                "{:<9} {:>9.2} {:>10.2} {:>10.3} {:>10.3} {:>9.2} {:>11}{}",
                r.posture.name(),
                r.stature,
                r.support,
                r.eval.target_position.z,
                r.height(),
                r.height_error() * 100.0,
                r.shoulder.map_or("-".into(), |v| format!("{v:.3}")),
                match &r.eval.rollout.refused {
                    Some(e) => format!("  REFUSED: {e}"),
                    None => String::new(),
                }
            );
        }
    }
    for c in &contrast {
        println!(
            "fragility 1 vs 0, {}: duration {:.2} s vs {:.2} s = {:.2}x slower, path PWTD {:.2} cm",
            c.posture,
            c.duration_1,
            c.duration_0,
            c.duration_1 / c.duration_0,
            c.pwtd * 100.0
        );
    }
    println!(
        "wrote {}, {}, {}",
        out.display(),
        curve_path.display(),
        plot_path.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// The statures of the body table `handover train` prints (m).
const STATURES: [f64; 6] = [1.0, 1.2, 1.4, 1.6, 1.8, 2.0];

fn train_synthetic(a: &ArgMatches) -> CmdResult {
    let dim = *a.get_one::<usize>("dim").unwrap_or(&10);
    let seed = a.get_one::<u64>("seed").copied().unwrap_or(0);
    let opts = synthetic::SyntheticOptions::default();
    let r = synthetic::run(dim, seed, &opts).map_err(|e| e.to_string())?;
    if let Some(out) = a.get_one::<PathBuf>("out") {
        let mut csv = String::from("rollouts,reward\n");
        for (n, reward) in &r.curve {
            csv.push_str(&format!("{n},{reward:.6}\n"));
        }
        std::fs::write(out, csv).map_err(|e| format!("{}: {e}", out.display()))?;
        eprintln!("wrote the learning curve to {}", out.display());
    }
    let last = r.curve.last().map(|c| c.1).unwrap_or(f64::NAN);
    println!(
        "synthetic d={dim} seed={seed}: rollouts_to_mark={} initial_reward={:.4} final_reward={:.5} updates={} median_update_us={:.1} dual_iterations={:?}",
        r.rollouts_to_mark
            .map(|n| n.to_string())
            .unwrap_or_else(|| format!("none(>{})", opts.max_rollouts)),
        r.initial_reward,
        last,
        r.update_seconds.len(),
        r.median_update_seconds() * 1e6,
        r.dual_iterations
    );
    Ok(if r.rollouts_to_mark.is_some() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    })
}

fn plan(a: &ArgMatches) -> CmdResult {
    let path = a
        .get_one::<PathBuf>("policy")
        .ok_or("--policy is required")?;
    let posture: Posture = a
        .get_one::<String>("posture")
        .ok_or("--posture is required")?
        .parse()
        .map_err(usage)?;
    let receiver = a
        .get_one::<String>("receiver")
        .map(String::as_str)
        .unwrap_or("1.0,0.078");
    let xy = numbers(receiver, 2, "--receiver")?;
    let ctx = HandoverContext {
        posture,
        receiver: Vector2::new(xy[0], xy[1]),
        fragility: *a.get_one::<f64>("fragility").unwrap_or(&0.0),
        counter: a
            .get_one::<String>("counter")
            .map(|s| s == "1")
            .unwrap_or(false),
        body: Default::default(),
    };
    let (policy, dmp) = crate::handover_policy::load_policy(path).map_err(|e| e.to_string())?;
    let plan = policy.plan(&dmp, &ctx).map_err(|e| e.to_string())?;
    let json = plan.to_json(&policy.file.frame);
    println!(
        "{}",
        serde_json::to_string_pretty(&json).map_err(|e| e.to_string())?
    );
    Ok(ExitCode::SUCCESS)
}
