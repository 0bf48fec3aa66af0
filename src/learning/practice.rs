//! The loop a robot that learns from its hand-overs runs, in simulation: rounds of
//! hand-overs to a population of receivers with preferences, exploring, then
//! [`improve`](super::improve) — through the same code the nodes run (the policy's plans
//! with their exploration draws, the hand-over task, the fake HSR and its receivers, the
//! episodes the task emits). `handover simulate --receivers FILE --learn ROUNDS` prints it.

use hsr_handover_msgs::hsr_handover_msgs::{ExecuteHandoverResult as R, HandoverEpisode};
use nalgebra::{Vector2, Vector3};
use serde::Serialize;

use super::{
    episodes::Refused,
    improve::{improve, ImproveConfig, ImproveError, ImproveReport},
    training::Trainer,
};
use crate::{
    handover::task::TaskConfig,
    policy::{context::HandoverContext, exploration::Exploration, upper_level::LinearPolicy},
    rng::Rng,
    robot::{
        population::Population,
        receiver::Behaviour,
        simulation::{self, Scenario},
    },
    skill::dmp::PositionDmp,
};

/// What one round of hand-overs measured (before its update).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Round {
    pub round: usize,
    /// The exploration scale of its draws.
    pub exploration: f64,
    pub policy_version: String,
    pub hand_overs: usize,
    /// From the executed hand-over point to the receiver's preferred point (m): mean, max.
    pub mean_distance: f64,
    pub max_distance: f64,
    /// The same for the policy's mean point (no exploration), per receiver's context.
    pub mean_policy_distance: f64,
    /// Presenting to the receiver's pull (s), over the hand-overs they took.
    pub mean_reach_time: f64,
    pub not_taken: usize,
    /// Hand-overs in which a joint moved over its velocity limit or the hand faster than
    /// the speed allowed anywhere (speed and separation monitoring's far speed).
    pub violations: usize,
}

/// The loop's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct PracticeConfig {
    pub rounds: usize,
    pub per_round: usize,
    /// Round 0's exploration; each later round's scale is `decay` times the one before, down
    /// to `min_scale` (as an operator explores less once the point is where people want it:
    /// the executed points come closer to the learned one).
    pub exploration: Exploration,
    pub decay: f64,
    pub min_scale: f64,
    pub improve: ImproveConfig,
    pub seed: u64,
}

impl Default for PracticeConfig {
    /// Six rounds of 20 per receiver, from the full learned exploration down to a fifth.
    fn default() -> Self {
        PracticeConfig {
            rounds: 6,
            per_round: 20,
            exploration: Exploration {
                scale: 1.0,
                ..Exploration::default()
            },
            decay: 0.8,
            min_scale: 0.2,
            improve: ImproveConfig::default(),
            seed: 1,
        }
    }
}

/// Why the loop stopped.
#[derive(Debug, thiserror::Error)]
pub enum PracticeError {
    #[error("simulation: {0}")]
    Simulation(#[from] simulation::SimulationError),
    #[error("round {round}: {source}")]
    Improve { round: usize, source: ImproveError },
    #[error("the improved policy: {0}")]
    Policy(#[from] crate::policy::upper_level::PolicyError),
}

/// The rounds measured and the improvement of each (the last round is measured only).
pub struct Practice {
    pub rounds: Vec<Round>,
    /// Every hand-over's episode, all rounds (the last, measuring one too).
    pub episodes: Vec<HandoverEpisode>,
    pub updates: Vec<ImproveReport>,
    pub policy: LinearPolicy,
}

/// Runs `cfg.rounds` rounds plus a last one that only measures: `rounds + 1` rows, round 0
/// before any update. `progress` is told each round.
pub fn practice(
    population: &Population,
    policy: &LinearPolicy,
    dmp: &PositionDmp,
    task: &TaskConfig,
    trainer: &Trainer,
    cfg: &PracticeConfig,
    mut progress: impl FnMut(&Round),
) -> Result<Practice, PracticeError> {
    let mut policy = policy.clone();
    let mut rng = Rng::new(cfg.seed);
    let mut rounds = Vec::new();
    let mut updates = Vec::new();
    // every episode so far: the reward model learns from all of them
    let mut history: Vec<HandoverEpisode> = Vec::new();
    for round in 0..=cfg.rounds {
        let exploration = Exploration {
            scale: (cfg.exploration.scale * cfg.decay.powi(round as i32))
                .max(cfg.min_scale.min(cfg.exploration.scale)),
            ..cfg.exploration
        };
        let mut episodes: Vec<HandoverEpisode> = Vec::new();
        let (mut distances, mut policy_distances, mut reach) = (vec![], vec![], vec![]);
        let (mut not_taken, mut violations) = (0, 0);
        for (m, member) in population.receivers.iter().enumerate() {
            let preference = member.preference();
            let ctx = HandoverContext {
                posture: member.posture(),
                receiver: Vector2::from(member.position),
                fragility: 0.0,
                counter: false,
                body: Default::default(),
            };
            if let Ok(mean) = policy.motion(&ctx) {
                policy_distances.push((mean.goal - preference.point).norm());
            }
            for k in 0..cfg.per_round {
                let draw = policy
                    .mean_omega(&ctx)
                    .map(|mean| exploration.draw(&policy, &mean, &mut rng))
                    .unwrap_or_default();
                let s = Scenario {
                    posture: ctx.posture,
                    receiver: ctx.receiver,
                    behaviour: Behaviour::Takes,
                    preference: Some(preference),
                    exploration: draw,
                    pull_timeout: 3.0,
                    receiver_timeout: 5.0,
                    seed: cfg.seed
                        ^ ((round * 1000 + m * 100 + k) as u64).wrapping_mul(0x9E37_79B9),
                    ..Scenario::default()
                };
                let r = simulation::run(&s, &policy, dmp, task)?;
                let speed_far = task.executor.speed.speed_far;
                if r.peak_joint_speed_ratio > 1.0 + 1e-6
                    || r.peak_hand_speed > speed_far * (1.0 + 1e-6)
                {
                    violations += 1;
                }
                let Some(e) = r.episode else { continue };
                let p = Vector3::new(e.handover_point.x, e.handover_point.y, e.handover_point.z);
                if p.iter().all(|v| v.is_finite()) {
                    distances.push((p - preference.point).norm());
                }
                match e.outcome {
                    R::HANDED_OVER if e.reach_time.is_finite() => reach.push(e.reach_time),
                    R::NOT_TAKEN => not_taken += 1,
                    _ => {}
                }
                episodes.push(e);
            }
        }
        let mean = |v: &[f64]| {
            if v.is_empty() {
                f64::NAN
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            }
        };
        let row = Round {
            round,
            exploration: exploration.scale,
            policy_version: policy.version(),
            hand_overs: episodes.len(),
            mean_distance: mean(&distances),
            max_distance: distances.iter().copied().fold(0.0, f64::max),
            mean_policy_distance: mean(&policy_distances),
            mean_reach_time: mean(&reach),
            not_taken,
            violations,
        };
        progress(&row);
        rounds.push(row);
        history.extend(episodes);
        if round == cfg.rounds {
            break;
        }
        let (file, report) = improve(
            &policy,
            trainer,
            &history,
            Vec::<Refused>::new(),
            &cfg.improve,
        )
        .map_err(|source| PracticeError::Improve { round, source })?;
        let base = policy
            .dmp_path
            .parent()
            .unwrap_or(std::path::Path::new("."))
            .to_path_buf();
        let mut file = file;
        file.dmp = policy.dmp_path.clone();
        policy = LinearPolicy::from_file(file, &base)?;
        updates.push(report);
    }
    Ok(Practice {
        rounds,
        episodes: history,
        updates,
        policy,
    })
}

/// The rounds as a figure: distance to the preferred point (executed and the policy's mean)
/// and reach time.
pub fn figure(rounds: &[Round], title: &str) -> crate::io::plot::Figure {
    use crate::io::plot::{Figure, Panel, Series};
    let per = |f: &dyn Fn(&Round) -> f64| -> Vec<(f64, f64)> {
        rounds.iter().map(|r| (r.round as f64, f(r))).collect()
    };
    let distance = Panel::new("distance to the preferred point", "round", "cm")
        .with(Series::line(
            "executed, mean",
            per(&|r| r.mean_distance * 100.0),
        ))
        .with(Series::faint(
            "executed, max",
            per(&|r| r.max_distance * 100.0),
        ))
        .with(Series::line(
            "the policy's mean point",
            per(&|r| r.mean_policy_distance * 100.0),
        ));
    let reach = Panel::new("receivers' reach time", "round", "s")
        .with(Series::line("mean", per(&|r| r.mean_reach_time)));
    Figure::new(title, 2).with(distance).with(reach)
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::handover::params::ExecutorParams;

    /// The loop's claim, on the population it was tuned on (`handover simulate --receivers
    /// params/receivers/preferences.yaml --learn 6` runs all of it; docs/learning.md has the
    /// figures for this one and for `held_out.yaml`).
    #[test]
    fn three_rounds_halve_the_distance_to_the_preferred_points_without_a_violation() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let population = Population::load(&root.join("params/receivers/preferences.yaml")).unwrap();
        let policy = LinearPolicy::load(&root.join("params/models/handover_policy.yaml")).unwrap();
        let dmp = crate::skill::dmp::CartesianDmp::load_yaml(&policy.dmp_path)
            .unwrap()
            .0
            .position()
            .clone();
        let task = ExecutorParams::from_params_file(
            &root.join("params/dmp_executor.yaml"),
            "dmp_executor",
        )
        .unwrap()
        .task_config()
        .unwrap();
        let trainer = Trainer::new(super::super::training::tests::config(), dmp.clone()).unwrap();
        let cfg = PracticeConfig {
            rounds: 3,
            ..PracticeConfig::default()
        };
        let r = practice(&population, &policy, &dmp, &task, &trainer, &cfg, |_| {}).unwrap();
        let (first, last) = (&r.rounds[0], &r.rounds[3]);
        assert_eq!(r.rounds.len(), 4);
        assert_eq!(r.updates.len(), 3);
        assert!(
            last.mean_distance <= 0.5 * first.mean_distance,
            "{:.3} m -> {:.3} m",
            first.mean_distance,
            last.mean_distance
        );
        assert!(last.mean_reach_time < first.mean_reach_time);
        assert!(r
            .rounds
            .iter()
            .all(|x| x.violations == 0 && x.hand_overs == 60));
        // each update names its parent: a lineage
        assert_eq!(r.updates[1].parent_version, r.updates[0].version);
        assert_eq!(r.policy.version(), r.updates[2].version);
    }
}
