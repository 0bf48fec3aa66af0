//! `handover execute` (a client of the hand-over action), `handover release-detect` (a
//! recorded wrench through the release detector) and `handover simulate` (many simulated
//! hand-overs, the detector's statistics).

use std::{path::PathBuf, process::ExitCode, time::Duration};

use clap::{value_parser, Arg, ArgAction, ArgMatches, Command};
use hsr_handover::{
    handover::{
        params::ExecutorParams,
        release::{self, CusumFz, PullDetector, PullSettings},
        task::{DetectorKind, TaskConfig},
    },
    perception::posture::Posture,
    robot::{
        receiver::Behaviour,
        simulation::{self, Scenario},
    },
};
use hsr_handover_msgs::hsr_handover_msgs::{ExecuteHandoverGoal, ExecuteHandoverResult};
use tokio::runtime::Runtime;

use super::{
    args::{count, non_negative, number_arg, positive, unit, usage},
    CmdResult,
};
use crate::{
    handover_client::{feedback_line, HandoverClient},
    ros::{DdsOptions, RosArgs, RosNode},
};

pub fn commands() -> Vec<Command> {
    vec![
        Command::new("execute")
            .about("Hand the held object over: send an ExecuteHandover goal (ROS_DOMAIN_ID), print its feedback and result; exit 0 if HANDED_OVER")
            .arg(number_arg("fragility", unit(), "object/situation fragility in [0, 1] (1 = full cup) [default: 0]"))
            .arg(Arg::new("counter").long("counter").action(ArgAction::SetTrue).help("a counter stands between robot and receiver"))
            .arg(number_arg("object-mass", non_negative(), "kg [default: the executor's parameter]"))
            .arg(number_arg("receiver-timeout", non_negative(), "s to wait for a receiver [default: the executor's parameter]"))
            .arg(number_arg("pull-timeout", non_negative(), "s to wait for the pull [default: the executor's parameter]"))
            .arg(Arg::new("action").long("action").default_value("/handover/execute").help("the action's name")),
        Command::new("release-detect")
            .about("Replay a wrench topic of a bag through the release detector (and the original CUSUM); print JSON with fired_at_s (s from the bag's first message)")
            .arg(Arg::new("bag").long("bag").required(true).value_parser(value_parser!(PathBuf)))
            .arg(Arg::new("topic").long("topic").required(true).help("a geometry_msgs/msg/WrenchStamped topic"))
            .arg(number_arg("start", non_negative(), "arm the detector at this time (s from the bag's first message) [default: 0]"))
            .arg(number_arg("end", positive(), "stop at this time (s) [default: the end]")),
        Command::new("simulate")
            .about("Many simulated hand-overs (task + fake HSR + policy, no DDS) per receiver behaviour, with the suite's release detector and the original CUSUM; print their statistics as JSON; exit 0 if the suite's never released falsely")
            .arg(Arg::new("runs").long("runs").value_parser(count()).default_value("1000").help("hand-overs per behaviour (at least 1)"))
            .arg(number_arg("noise", non_negative(), "wrist force noise per axis (N) [default: 0.5]"))
            .arg(Arg::new("policy").long("policy").value_parser(value_parser!(PathBuf)).help("policy file [default: params/models/handover_policy.yaml]"))
            .arg(Arg::new("params").long("params").value_parser(value_parser!(PathBuf)).help("dmp_executor params file [default: params/dmp_executor.yaml]"))
            .arg(Arg::new("receivers").long("receivers").value_parser(value_parser!(PathBuf)).help("a population of receivers with preferences (params/receivers/*.yaml): their hand-overs instead of the detector batches"))
            .arg(Arg::new("learn").long("learn").value_name("ROUNDS").value_parser(value_parser!(usize)).requires("receivers").help("with --receivers: ROUNDS rounds of hand-overs with exploration, each followed by `handover improve`; prints {\"rounds\": [...]}"))
            .arg(Arg::new("per-round").long("per-round").value_name("N").value_parser(count()).default_value("20").help("hand-overs per receiver and round"))
            .arg(Arg::new("seed").long("seed").value_parser(value_parser!(u64)).default_value("1").help("seed of the exploration and the simulated world"))
            .arg(Arg::new("config").long("config").value_parser(value_parser!(PathBuf)).help("training config for the rehearsal terms [default: params/training/train.yaml]"))
            .arg(Arg::new("plot").long("plot").value_parser(value_parser!(PathBuf)).help("with --learn: SVG of the distance to the preferred points and the reach time per round"))
            .arg(Arg::new("record").long("record").value_name("BAG").value_parser(value_parser!(PathBuf)).requires("receivers").help("with --receivers: write every hand-over's episode (/handover/episodes) to this rosbag2 bag, for `handover improve --episodes`")),
    ]
}

pub fn dispatch(name: &str, a: &ArgMatches, rt: &Runtime) -> Option<CmdResult> {
    match name {
        "execute" => Some(rt.block_on(execute(a))),
        "release-detect" => Some(release_detect(a)),
        "simulate" => Some(simulate(a)),
        _ => None,
    }
}

async fn execute(a: &ArgMatches) -> CmdResult {
    let get = |n: &str| a.get_one::<f64>(n).copied().unwrap_or(0.0);
    let goal = ExecuteHandoverGoal {
        fragility: get("fragility"),
        counter_present: a.get_flag("counter"),
        object_mass: get("object-mass"),
        receiver_timeout: get("receiver-timeout"),
        pull_timeout: get("pull-timeout"),
    };
    let action = a
        .get_one::<String>("action")
        .cloned()
        .unwrap_or_else(|| "/handover/execute".into());
    let dds = DdsOptions::from_env().map_err(|e| e.to_string())?;
    let (mut node, _): (RosNode, crate::ros::params::NoParams) =
        RosNode::start("handover_execute", &RosArgs::default(), &dds).map_err(|e| e.to_string())?;
    let client = HandoverClient::new(&mut node, &action, ros2_client::ServiceMapping::Enhanced)
        .map_err(|e| e.to_string())?;
    println!(
        "goal: fragility {:.2}, counter {} on {action} (domain {})",
        goal.fragility, goal.counter_present, dds.domain_id
    );
    let mut last = u8::MAX;
    let result = client
        .execute(
            goal,
            |f| {
                if f.phase != last {
                    println!("{}", feedback_line(f));
                    last = f.phase;
                }
            },
            Duration::from_secs(15),
            Duration::from_secs(600),
        )
        .await
        .map_err(|e| e.to_string())?;
    let secs = |v: f64| {
        if v.is_finite() {
            format!("{v:.2} s")
        } else {
            "-".into()
        }
    };
    let p = &result.handover_point;
    println!(
        "result: {} ({})\n  receiver {}, hand-over point ({:.3}, {:.3}, {:.3}) m in {}\n  approach {}, pull onset to gripper open {}, total {}",
        ExecuteHandoverResult::outcome_name(result.outcome),
        result.reason,
        hsr_handover_msgs::hsr_handover_msgs::ReceiverContext::posture_name(result.posture),
        p.x,
        p.y,
        p.z,
        result.header.frame_id,
        secs(result.approach_time),
        secs(result.release_delay),
        secs(result.total_time)
    );
    Ok(if result.outcome == ExecuteHandoverResult::HANDED_OVER {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

fn release_detect(a: &ArgMatches) -> CmdResult {
    let bag = a.get_one::<PathBuf>("bag").ok_or("--bag is required")?;
    let topic = a.get_one::<String>("topic").ok_or("--topic is required")?;
    let start = a.get_one::<f64>("start").copied().unwrap_or(0.0);
    let end = a.get_one::<f64>("end").copied().unwrap_or(f64::INFINITY);
    if end <= start {
        return Err(usage(format!("--start {start} must be before --end {end}")));
    }
    let forces = release::forces_of(&super::bag::open(bag)?, topic).map_err(|e| e.to_string())?;
    if forces.is_empty() {
        return Err(format!("{topic} has no messages in {}", bag.display()).into());
    }
    let pull = release::replay(
        &mut PullDetector::new(PullSettings::default()),
        &forces,
        start,
        end,
    );
    let original = release::replay(&mut CusumFz::new(0.3), &forces, start, end);
    // times to the millisecond, forces to 0.01 N, statistics to 0.001
    let r = |v: f64, d: i32| (v * 10f64.powi(d)).round() / 10f64.powi(d);
    let ms = |v: Option<f64>| v.map(|v| r(v, 3));
    let out = serde_json::json!({
        "bag": bag.display().to_string(),
        "topic": topic,
        "detector": pull.detector,
        "armed_at_s": r(pull.armed_at, 3),
        "fired_at_s": ms(pull.fired_at),
        "onset_s": ms(pull.onset),
        "force_change_at_fire_n": pull.force_change_at_fire.map(|v| r(v, 2)),
        "peak_statistic": r(pull.peak_statistic, 3),
        "samples": pull.samples,
        "original_cusum_fz": {
            "fired_at_s": ms(original.fired_at),
            "onset_s": ms(original.onset),
            "peak_statistic": r(original.peak_statistic, 3),
        },
    });
    println!(
        "{}",
        serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?
    );
    Ok(ExitCode::SUCCESS)
}

fn simulate(a: &ArgMatches) -> CmdResult {
    if a.contains_id("receivers") {
        return simulate_receivers(a);
    }
    let shipped = |rel: &str| crate::share::find(rel).map_err(|e| e.to_string());
    let runs = a.get_one::<usize>("runs").copied().unwrap_or(1000);
    let noise = a.get_one::<f64>("noise").copied().unwrap_or(0.5);
    let policy_path = a
        .get_one::<PathBuf>("policy")
        .cloned()
        .map_or_else(|| shipped("params/models/handover_policy.yaml"), Ok)?;
    let params_path = a
        .get_one::<PathBuf>("params")
        .cloned()
        .map_or_else(|| shipped("params/dmp_executor.yaml"), Ok)?;
    let (policy, dmp) =
        crate::handover_policy::load_policy(&policy_path).map_err(|e| e.to_string())?;
    let cfg = ExecutorParams::from_params_file(&params_path, "dmp_executor")
        .map_err(|e| e.to_string())?
        .task_config()
        .map_err(|e| e.to_string())?;
    let postures = Posture::KNOWN;
    // receivers around the training one, every posture, random object masses (the goal
    // does not say: the executor's prior is 0.3 kg), 5 N pulls in random directions
    let make = |behaviour: Behaviour| {
        move |seed: u64| {
            let mut rng = hsr_handover::rng::Rng::new(seed ^ 0x51_u64);
            Scenario {
                posture: postures[(seed % postures.len() as u64) as usize],
                receiver: nalgebra::Vector2::new(rng.range(0.9, 1.2), rng.range(-0.1, 0.25)),
                behaviour,
                fragility: rng.uniform(),
                object_mass: rng.range(0.1, 1.0),
                // receivers lift and pull sideways, not only straight toward them
                pull_lift: rng.range(0.0, 1.5),
                pull_sideways: rng.range(-1.0, 1.0),
                // a bump knocks the object from any side
                bump_angle: rng.range(-std::f64::consts::PI, std::f64::consts::PI),
                noise,
                pull_timeout: 3.0,
                seed,
                ..Scenario::default()
            }
        }
    };
    let started = std::time::Instant::now();
    let mut batches = Vec::new();
    let mut ours_false = 0;
    for (detector, name) in [
        (DetectorKind::Pull, "pull"),
        (DetectorKind::CusumFz, "cusum_fz"),
    ] {
        let cfg = TaskConfig {
            detector,
            ..cfg.clone()
        };
        for (label, b) in [
            ("takes", Behaviour::Takes),
            ("grabs_early", Behaviour::GrabsEarly),
            ("bumps", Behaviour::Bumps),
            ("never_pulls", Behaviour::NeverPulls),
        ] {
            eprintln!("[simulate] {runs} hand-overs, detector {name}, receiver {label}...");
            let b = simulation::batch(
                &format!("{name}: {label}"),
                runs,
                make(b),
                &policy,
                &dmp,
                &cfg,
            )
            .map_err(|e| e.to_string())?;
            if detector == DetectorKind::Pull {
                ours_false += b.false_releases + b.object.fell;
            }
            batches.push(b);
        }
    }
    let out = serde_json::json!({
        "runs_per_behaviour": runs,
        "sensor_noise_n": noise,
        "seconds": (started.elapsed().as_secs_f64() * 10.0).round() / 10.0,
        "batches": batches,
    });
    println!(
        "{}",
        serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?
    );
    Ok(if ours_false == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// `handover simulate --receivers FILE [--learn ROUNDS]`: hand-overs to a population of
/// receivers with preferences; with `--learn` the loop of exploring and improving.
fn simulate_receivers(a: &ArgMatches) -> CmdResult {
    use hsr_handover::{
        learning::{
            improve::ImproveConfig,
            practice::{self, PracticeConfig},
            training::{TrainConfig, Trainer},
        },
        policy::exploration::Exploration,
        robot::population::Population,
    };
    let shipped = |rel: &str| crate::share::find(rel).map_err(|e| e.to_string());
    let file = a.get_one::<PathBuf>("receivers").ok_or("--receivers")?;
    let population = Population::load(file).map_err(usage)?;
    let policy_path = a
        .get_one::<PathBuf>("policy")
        .cloned()
        .map_or_else(|| shipped("params/models/handover_policy.yaml"), Ok)?;
    let params_path = a
        .get_one::<PathBuf>("params")
        .cloned()
        .map_or_else(|| shipped("params/dmp_executor.yaml"), Ok)?;
    let config_path = a
        .get_one::<PathBuf>("config")
        .cloned()
        .map_or_else(|| shipped("params/training/train.yaml"), Ok)?;
    let (policy, dmp) =
        crate::handover_policy::load_policy(&policy_path).map_err(|e| e.to_string())?;
    let task = ExecutorParams::from_params_file(&params_path, "dmp_executor")
        .map_err(|e| e.to_string())?
        .task_config()
        .map_err(|e| e.to_string())?;
    let trainer = Trainer::new(
        TrainConfig::load(&config_path).map_err(|e| e.to_string())?,
        dmp.clone(),
    )
    .map_err(|e| e.to_string())?;
    let rounds = a.get_one::<usize>("learn").copied().unwrap_or(0);
    let seed = a.get_one::<u64>("seed").copied().unwrap_or(1);
    let cfg = PracticeConfig {
        rounds,
        per_round: a.get_one::<usize>("per-round").copied().unwrap_or(20),
        exploration: Exploration {
            scale: if rounds > 0 { 1.0 } else { 0.0 },
            ..Exploration::default()
        },
        improve: ImproveConfig {
            seed,
            ..ImproveConfig::default()
        },
        seed,
        ..PracticeConfig::default()
    };
    let started = std::time::Instant::now();
    let result = practice::practice(&population, &policy, &dmp, &task, &trainer, &cfg, |r| {
        eprintln!(
            "[simulate] round {}: {} hand-overs, distance to the preferred point {:.1} cm mean ({:.1} cm the policy's mean point), reach {:.2} s, {} not taken",
            r.round,
            r.hand_overs,
            r.mean_distance * 100.0,
            r.mean_policy_distance * 100.0,
            r.mean_reach_time,
            r.not_taken
        );
    })
    .map_err(|e| e.to_string())?;
    let r3 = |v: f64| (v * 1000.0).round() / 1000.0;
    let rounds_json: Vec<serde_json::Value> = result
        .rounds
        .iter()
        .map(|r| {
            serde_json::json!({
                "round": r.round,
                "exploration": r3(r.exploration),
                "policy_version": r.policy_version,
                "hand_overs": r.hand_overs,
                "mean_distance": r3(r.mean_distance),
                "max_distance": r3(r.max_distance),
                "mean_policy_distance": r3(r.mean_policy_distance),
                "mean_reach_time": r3(r.mean_reach_time),
                "not_taken": r.not_taken,
                "violations": r.violations,
            })
        })
        .collect();
    let updates: Vec<serde_json::Value> = result
        .updates
        .iter()
        .map(|u| {
            serde_json::json!({
                "version": u.version,
                "parent": u.parent_version,
                "kl": r3(u.kl),
                "bound_scale": r3(u.bound_scale),
                "largest_point_move_m": r3(u.largest_point_move_m),
                "model_r2": r3(u.model_r2),
                "contexts": u.contexts.iter().map(|c| serde_json::json!({
                    "posture": c.posture,
                    "episodes": c.episodes,
                    "point_before": c.point_before.map(r3),
                    "point_after": c.point_after.map(r3),
                    "predicted_before": r3(c.predicted_before),
                    "predicted_after": r3(c.predicted_after),
                    "tau_moved_s": r3(c.tau_moved_s),
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    let out = serde_json::json!({
        "receivers": file.display().to_string(),
        "per_round": cfg.per_round,
        "seed": seed,
        "seconds": (started.elapsed().as_secs_f64() * 10.0).round() / 10.0,
        "rounds": rounds_json,
        "updates": updates,
    });
    println!(
        "{}",
        serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?
    );
    if let Some(bag) = a.get_one::<PathBuf>("record") {
        let written = hsr_handover::learning::episodes::write_bag(&result.episodes, bag)
            .map_err(|e| e.to_string())?;
        eprintln!(
            "wrote {} episodes to {}",
            written.message_count,
            bag.display()
        );
    }
    if let Some(plot) = a.get_one::<PathBuf>("plot") {
        practice::figure(
            &result.rounds,
            &format!("learning from hand-overs: {}", file.display()),
        )
        .save_svg(plot)
        .map_err(|e| format!("{}: {e}", plot.display()))?;
        eprintln!("wrote {}", plot.display());
    }
    let violations: usize = result.rounds.iter().map(|r| r.violations).sum();
    Ok(if violations == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
