//! `handover improve` (a better policy from the episodes of bags) and `handover rate` (an
//! operator's rating of a hand-over, into its episode).

use std::{
    path::{Path, PathBuf},
    process::ExitCode,
    time::Duration,
};

use clap::{value_parser, Arg, ArgAction, ArgMatches, Command};
use futures::StreamExt;
use hsr_handover::learning::{
    episodes::{read_bags, EPISODE_TOPIC},
    improve::{improve, ImproveConfig, ImproveError},
    training::{TrainConfig, Trainer},
};
use hsr_handover_msgs::hsr_handover_msgs::{HandoverEpisode, HandoverRating};
use tokio::runtime::Runtime;

use super::{
    args::{number_arg, positive, usage},
    CmdResult,
};
use crate::ros::{qos, DdsOptions, RosArgs, RosNode};

/// The topic ratings go to (dmp_executor subscribes).
pub const RATING_TOPIC: &str = "/handover/ratings";

pub fn commands() -> Vec<Command> {
    vec![
        Command::new("improve")
            .about("A better policy from the hand-overs the robot did: model-based C-REPS on the episodes (/handover/episodes) of bags; writes the new policy (a new version naming its parent; the old file is untouched) and prints a JSON report; exit 1 if no episode can be used")
            .arg(Arg::new("episodes").long("episodes").value_name("BAG").required(true).num_args(1..).value_parser(value_parser!(PathBuf)).help("rosbag2 bags (directories or .mcap) with /handover/episodes"))
            .arg(Arg::new("policy").long("policy").value_name("IN").value_parser(value_parser!(PathBuf)).help("the policy the episodes were made with (or one improved from it) [default: params/models/handover_policy.yaml]"))
            .arg(Arg::new("output").short('o').long("output").value_name("OUT").required(true).value_parser(value_parser!(PathBuf)).help("the new policy file (not IN: keep the old one to roll back to)"))
            .arg(Arg::new("config").long("config").value_parser(value_parser!(PathBuf)).help("training config: the rehearsal terms that keep motions smooth and within the limits [default: params/training/train.yaml]"))
            .arg(number_arg("bound", positive(), "the most the mean hand-over point may move at any episode's context (m) [default: 0.05]"))
            .arg(number_arg("epsilon", positive(), "KL bound of the C-REPS update [default: 1.5]"))
            .arg(Arg::new("seed").long("seed").value_parser(value_parser!(u64)).default_value("1").help("seed of the artificial roll-outs"))
            .arg(Arg::new("report").long("report").value_name("FILE").value_parser(value_parser!(PathBuf)).help("also write the JSON report here")),
        Command::new("rate")
            .about("Rate a hand-over 1 (worst) to 5 (best): publish a HandoverRating on /handover/ratings (ROS_DOMAIN_ID) and wait for the episode record that carries it; exit 0 once it came")
            .arg(Arg::new("score").required(true).value_parser(value_parser!(u8).range(1..=5)).help("1 = worst … 5 = best"))
            .arg(Arg::new("goal").long("goal").value_name("ID").conflicts_with("last").help("the goal's id (UUID hex, as in its episode and result)"))
            .arg(Arg::new("last").long("last").action(ArgAction::SetTrue).help("the goal running, or else the last one that ended [the default]"))
            .arg(number_arg("timeout", positive(), "s to wait for the episode record (a goal still running carries the rating when it ends) [default: 30]")),
    ]
}

pub fn dispatch(name: &str, a: &ArgMatches, rt: &Runtime) -> Option<CmdResult> {
    match name {
        "improve" => Some(improve_cmd(a)),
        "rate" => Some(rt.block_on(rate(a))),
        _ => None,
    }
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

fn improve_cmd(a: &ArgMatches) -> CmdResult {
    let shipped = |rel: &str| crate::share::find(rel).map_err(|e| e.to_string());
    let bags: Vec<&Path> = a
        .get_many::<PathBuf>("episodes")
        .ok_or("--episodes is required")?
        .map(PathBuf::as_path)
        .collect();
    let policy_path = a
        .get_one::<PathBuf>("policy")
        .cloned()
        .map_or_else(|| shipped("params/models/handover_policy.yaml"), Ok)?;
    let out = a.get_one::<PathBuf>("output").ok_or("-o is required")?;
    if same_file(&policy_path, out) {
        return Err(usage(format!(
            "-o {} is the policy being improved: write the new one elsewhere and keep the old one to roll back to",
            out.display()
        )));
    }
    let config_path = a
        .get_one::<PathBuf>("config")
        .cloned()
        .map_or_else(|| shipped("params/training/train.yaml"), Ok)?;
    let (policy, dmp) =
        crate::handover_policy::load_policy(&policy_path).map_err(|e| e.to_string())?;
    let trainer = Trainer::new(
        TrainConfig::load(&config_path).map_err(|e| e.to_string())?,
        dmp,
    )
    .map_err(|e| e.to_string())?;
    let defaults = ImproveConfig::default();
    let cfg = ImproveConfig {
        bound: a.get_one::<f64>("bound").copied().unwrap_or(defaults.bound),
        epsilon: a
            .get_one::<f64>("epsilon")
            .copied()
            .unwrap_or(defaults.epsilon),
        seed: a.get_one::<u64>("seed").copied().unwrap_or(1),
        ..defaults
    };
    let started = std::time::Instant::now();
    let (records, refused) = read_bags(&bags);
    eprintln!(
        "[improve] {} episode records from {} bag(s), {} refused on reading; policy {} ({})",
        records.len(),
        bags.len(),
        refused.len(),
        policy.version(),
        policy_path.display()
    );
    let (mut file, report) = match improve(&policy, &trainer, &records, refused, &cfg) {
        Ok(r) => r,
        Err(ImproveError::NoEpisodes { refused }) => {
            eprintln!(
                "[improve] no episode can be learned from ({refused} refused); nothing written"
            );
            return Ok(ExitCode::FAILURE);
        }
        Err(e) => return Err(e.to_string().into()),
    };
    file.dmp = super::train::dmp_reference(&policy.dmp_path, out);
    let text = serde_yaml::to_string(&file).map_err(|e| e.to_string())?;
    let header = format!(
        "# Hand-over policy improved by `handover improve` from {} ({}) on {} episodes; roll back by setting policy_file back to the parent\n",
        report.parent_version,
        policy_path.display(),
        report.episodes_used
    );
    std::fs::write(out, header + &text)
        .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    let json = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
    if let Some(path) = a.get_one::<PathBuf>("report") {
        std::fs::write(path, &json).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    eprintln!(
        "[improve] {} → {} in {:.2} s: {} episodes used, {} refused, the mean point moved {:.1} cm at most (bound {:.1} cm); wrote {}",
        report.parent_version,
        report.version,
        started.elapsed().as_secs_f64(),
        report.episodes_used,
        report.refused.len(),
        report.largest_point_move_m * 100.0,
        report.bound_m * 100.0,
        out.display()
    );
    println!("{json}");
    Ok(ExitCode::SUCCESS)
}

/// Does `e` carry `score` for the goal asked (`goal` empty: any goal)?
fn confirms(e: &HandoverEpisode, goal: &str, score: u8) -> bool {
    e.rated && e.rating == score && (goal.is_empty() || e.goal_id == goal)
}

async fn rate(a: &ArgMatches) -> CmdResult {
    let score = a
        .get_one::<u8>("score")
        .copied()
        .ok_or("SCORE is required")?;
    let goal = a.get_one::<String>("goal").cloned().unwrap_or_default();
    let timeout = a.get_one::<f64>("timeout").copied().unwrap_or(30.0);
    let dds = DdsOptions::from_env().map_err(|e| e.to_string())?;
    let what = if goal.is_empty() {
        "the running or last hand-over".to_string()
    } else {
        format!("hand-over {goal}")
    };
    println!(
        "rating {score} for {what} on {RATING_TOPIC} (domain {})",
        dds.domain_id
    );
    match rate_on(&dds, &goal, score, Duration::from_secs_f64(timeout)).await? {
        Some(id) => {
            println!("hand-over {id} rated {score}: its episode record carries it");
            Ok(ExitCode::SUCCESS)
        }
        None => {
            eprintln!("no episode record carried the rating within {timeout} s: is dmp_executor running on domain {} (ROS_DOMAIN_ID)? A goal still running carries it in its episode when it ends", dds.domain_id);
            Ok(ExitCode::FAILURE)
        }
    }
}

/// Publishes a rating of `goal` (empty: the running or last one) on `dds` and waits up to
/// `timeout` for the episode record that carries it: its goal id, or `None` if none came.
///
/// The records already there (transient local) are not the answer: only one received after
/// the rating went out. The rating is sent again every half second until then (the executor
/// takes a repeat as the same rating), so a subscriber that matches late still gets it.
pub async fn rate_on(
    dds: &DdsOptions,
    goal: &str,
    score: u8,
    timeout: Duration,
) -> Result<Option<String>, String> {
    let (mut node, _): (RosNode, crate::ros::params::NoParams) =
        RosNode::start("handover_rate", &RosArgs::default(), dds).map_err(|e| e.to_string())?;
    let episodes = node
        .subscription::<HandoverEpisode>(EPISODE_TOPIC, qos::history(qos::EPISODE_HISTORY))
        .map_err(|e| e.to_string())?;
    let publisher = node
        .publisher::<HandoverRating>(RATING_TOPIC, qos::reliable(10))
        .map_err(|e| e.to_string())?;
    let msg = HandoverRating {
        header: Default::default(),
        goal_id: goal.to_string(),
        rating: score,
    };
    let mut stream = std::pin::pin!(episodes.async_stream());
    let deadline = tokio::time::Instant::now() + timeout;
    // let the history arrive before the first rating goes out
    let settle = tokio::time::Instant::now() + Duration::from_millis(500);
    loop {
        tokio::select! {
            _ = tokio::time::sleep_until(settle) => break,
            Some(_) = stream.next() => {}
        }
    }
    let mut resend = tokio::time::interval(Duration::from_millis(500));
    loop {
        tokio::select! {
            _ = tokio::time::sleep_until(deadline) => return Ok(None),
            _ = resend.tick() => {
                if let Err(e) = publisher.publish(msg.clone()) {
                    node.log.warn(format!("cannot publish the rating: {e:?}"));
                }
            }
            Some(m) = stream.next() => match m {
                Ok((e, _)) if confirms(&e, goal, score) => return Ok(Some(e.goal_id)),
                Ok(_) => {}
                Err(e) => node.log.warn(format!("undecodable episode record ignored: {e}")),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_confirms_the_rating_of_its_goal_only() {
        let e = HandoverEpisode {
            goal_id: "ab".into(),
            rated: true,
            rating: 4,
            ..Default::default()
        };
        assert!(confirms(&e, "", 4));
        assert!(confirms(&e, "ab", 4));
        assert!(!confirms(&e, "cd", 4));
        assert!(!confirms(&e, "ab", 3));
        let unrated = HandoverEpisode { rated: false, ..e };
        assert!(!confirms(&unrated, "ab", 4));
    }
}
