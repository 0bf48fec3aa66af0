//! Model-based C-REPS training of the hand-over policy (`handover train`).
//!
//! Each iteration draws `samples_per_iteration` contexts from the training distribution
//! (posture uniform over the three known ones, receiver position uniform in the configured
//! box, fragility uniform in [0, 1], counter with the configured probability), samples
//! `omega ~ pi(.|c)`, rehearses every roll-out ([`crate::learning::rehearsal`]) in parallel, scores it
//! ([`crate::learning::rewards`]) and updates the policy ([`crate::learning::creps`]). Sample `j` of iteration
//! `k` draws from its own generator seeded by `(seed, k, j)`, so the result does not depend
//! on the number of threads. After every iteration the mean policy is evaluated at the
//! evaluation contexts (the training receiver, fragility 0, no counter, one per posture);
//! those evaluation roll-outs are not used for learning and are counted apart.

use std::path::{Path, PathBuf};

use nalgebra::{DMatrix, DVector, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use crate::{
    handover::params::ExecutorParams,
    learning::creps::{Creps, CrepsConfig, CrepsError, GaussianPolicy, Sample, UpdateInfo},
    learning::rehearsal::{RehearsalModel, Rollout},
    learning::rewards::{terms, RewardTerms, RewardWeights, Targets},
    motion::kinematics::{whole_body, HsrKinematics},
    perception::posture::Posture,
    policy::context::{Body, HandoverContext, CONTEXT_DIM, NUM_POSTURES, STATURE},
    policy::domain::Domain,
    policy::upper_level::{FeatureMap, PolicyFile},
    rng::Rng,
    skill::dmp::PositionDmp,
};

/// `params/training/train.yaml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    pub seed: u64,
    pub iterations: usize,
    pub samples_per_iteration: usize,
    /// Worker threads for the roll-outs (results do not depend on it).
    pub threads: usize,
    pub creps: CrepsConfig,
    pub policy: PolicySetup,
    pub robot: RobotSetup,
    pub contexts: ContextDistribution,
    pub targets: Targets,
    pub rewards: RewardWeights,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicySetup {
    pub features: FeatureMap,
    pub outputs: Vec<String>,
    /// Initial mean of `omega` for every context.
    pub initial_mean: Vec<f64>,
    /// Initial exploration standard deviation per output.
    pub initial_std: Vec<f64>,
    /// Which features each output may depend on, by output-name prefix (the longest
    /// matching prefix wins), e.g. `goal_: [posture, receiver_x, receiver_y]`: `posture`
    /// stands for the three one-hot entries, a context label for its (shared) feature,
    /// `posture*<label>` for the per-posture copies of `posture_interaction`. Outputs
    /// without an entry use every feature. Not for the affine and quadratic maps.
    #[serde(default)]
    pub depends_on: std::collections::BTreeMap<String, Vec<String>>,
}

impl PolicySetup {
    /// The `outputs x features` mask from `depends_on` (`None` when it is empty).
    pub fn mask(&self) -> Result<Option<Vec<Vec<bool>>>, TrainError> {
        if self.depends_on.is_empty() {
            return Ok(None);
        }
        let m = self.features.dim();
        let labels: Vec<String> = (0..m)
            .map(|f| self.features.feature_label(f))
            .collect::<Option<_>>()
            .ok_or_else(|| {
                TrainError::Invalid(format!(
                    "policy.depends_on needs features with names (posture_onehot, posture_affine, posture_interaction), not {:?}",
                    self.features
                ))
            })?;
        let known = |d: &str| {
            d == "posture"
                || labels.iter().any(|l| l == d)
                || d.strip_prefix("posture*")
                    .is_some_and(|e| labels.iter().any(|l| l.ends_with(&format!("*{e}"))))
        };
        let mut mask = Vec::new();
        for out in &self.outputs {
            let rule = self
                .depends_on
                .iter()
                .filter(|(prefix, _)| out.starts_with(prefix.as_str()))
                .max_by_key(|(prefix, _)| prefix.len());
            let row = match rule {
                None => vec![true; m],
                Some((_, deps)) => {
                    if let Some(d) = deps.iter().find(|d| !known(d)) {
                        return Err(TrainError::Invalid(format!(
                            "policy.depends_on: {d:?} is not a feature of {:?} (posture, {}, posture*<entry>)",
                            self.features,
                            crate::policy::context::CONTEXT_LABELS[NUM_POSTURES..].join(", ")
                        )));
                    }
                    labels
                        .iter()
                        .map(|l| {
                            let onehot = crate::policy::context::CONTEXT_LABELS[..NUM_POSTURES]
                                .contains(&l.as_str());
                            let per_posture = l
                                .split_once('*')
                                .map(|(_, e)| deps.iter().any(|d| *d == format!("posture*{e}")))
                                .unwrap_or(false);
                            (onehot && deps.iter().any(|d| d == "posture"))
                                || deps.iter().any(|d| d == l)
                                || per_posture
                        })
                        .collect()
                }
            };
            mask.push(row);
        }
        Ok(Some(mask))
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSetup {
    /// The `dmp_executor` params file (relative to this config): the rehearsal plans with
    /// its limits and starts at its carry pose, so the policy predicts what the node does.
    pub executor_params: String,
    /// The parameters read from it (by [`TrainConfig::load`]).
    #[serde(skip)]
    pub executor: ExecutorParams,
    /// IK position tolerance of the rehearsal's executor (m); `None` (YAML `null`) = the
    /// executor's own default, so that the rehearsal predicts what `dmp_executor` does.
    #[serde(default)]
    pub ik_position_tolerance: Option<f64>,
    /// Sampling of the Cartesian path for PWTD/DLJ/clearance (s).
    pub path_dt: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContextDistribution {
    /// `[min, max]` of the receiver position (m, base_footprint).
    pub receiver_x: [f64; 2],
    pub receiver_y: [f64; 2],
    pub counter_probability: f64,
    /// The training receiver position (evaluation contexts, final table).
    pub training_receiver: [f64; 2],
    /// Receivers of every size (`None`: the body unknown, i.e. the thesis' 1.7 m adult).
    #[serde(default)]
    pub body: Option<BodyDistribution>,
}

/// The bodies the training draws (uniform): statures, and the seat or bed under them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyDistribution {
    /// Standing height (m).
    pub stature: [f64; 2],
    /// Seat height of a seated receiver (m).
    pub seat: [f64; 2],
    /// Bed height of a lying receiver (m).
    pub bed: [f64; 2],
}

impl BodyDistribution {
    /// Checks that the ranges lie within the bodies a resolved context is kept to
    /// ([`crate::perception::anthropometry`]): the policy is not trained on bodies it will
    /// never be asked about, nor asked about bodies it was not trained on.
    pub fn validate(&self) -> Result<(), String> {
        use crate::perception::anthropometry::{BED_RANGE, SEAT_RANGE, STATURE_RANGE};
        for (name, r, lim) in [
            ("stature", self.stature, STATURE_RANGE),
            ("seat", self.seat, SEAT_RANGE),
            ("bed", self.bed, BED_RANGE),
        ] {
            if !(r[0] <= r[1] && r[0] >= lim[0] && r[1] <= lim[1]) {
                return Err(format!(
                    "contexts.body.{name}: [{}, {}] must be ordered and within [{}, {}] (src/perception/anthropometry.rs)",
                    r[0], r[1], lim[0], lim[1]
                ));
            }
        }
        Ok(())
    }

    /// The body of a receiver of stature `s` in `posture` on a support at `u` in [0, 1] of
    /// its range.
    pub fn body(&self, posture: Posture, s: f64, u: f64) -> Body {
        let support = match posture {
            Posture::Sitting => self.seat[0] + (self.seat[1] - self.seat[0]) * u,
            Posture::Lying => self.bed[0] + (self.bed[1] - self.bed[0]) * u,
            _ => 0.0,
        };
        Body::of(posture, s, support)
    }
}

/// Why training cannot run.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error("cannot read {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("{path} is not a valid training config: {source}")]
    Parse {
        path: String,
        source: serde_yaml::Error,
    },
    #[error("training config: {0}")]
    Invalid(String),
    #[error("rehearsal: {0}")]
    Rehearsal(#[from] crate::learning::rehearsal::RehearsalError),
    #[error(transparent)]
    Creps(#[from] CrepsError),
    #[error("a roll-out thread panicked")]
    WorkerPanicked,
    #[error("robot.executor_params: {0}")]
    ExecutorParams(#[from] crate::handover::params::ParamsFileError),
}

impl TrainConfig {
    pub fn load(path: &Path) -> Result<TrainConfig, TrainError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| TrainError::Read {
            path: p.clone(),
            source,
        })?;
        let mut cfg: TrainConfig =
            serde_yaml::from_str(&text).map_err(|source| TrainError::Parse { path: p, source })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        cfg.robot.executor = ExecutorParams::from_params_file(
            &dir.join(&cfg.robot.executor_params),
            "dmp_executor",
        )?;
        cfg.validate()?;
        Ok(cfg)
    }

    pub fn validate(&self) -> Result<(), TrainError> {
        let bad = |m: String| Err(TrainError::Invalid(m));
        self.creps.validate()?;
        self.targets.validate().map_err(TrainError::Invalid)?;
        self.rewards.validate().map_err(TrainError::Invalid)?;
        let n = self.policy.outputs.len();
        if self.policy.initial_mean.len() != n || self.policy.initial_std.len() != n {
            return bad(format!(
                "policy.initial_mean and initial_std need {n} entries (one per output)"
            ));
        }
        if self
            .policy
            .initial_std
            .iter()
            .any(|s| !(s.is_finite() && *s > 0.0))
            || self.policy.initial_mean.iter().any(|v| !v.is_finite())
        {
            return bad("policy.initial_std must be > 0 and initial_mean finite".into());
        }
        crate::policy::upper_level::motion_from_omega(
            &self.policy.outputs,
            &self.policy.initial_mean,
        )
        .map_err(|e| TrainError::Invalid(format!("policy.outputs: {e}")))?;
        self.policy.mask()?;
        self.robot
            .executor
            .task_config()
            .map_err(|e| TrainError::Invalid(format!("robot.executor_params: {e}")))?;
        if !(self.robot.ik_position_tolerance.is_none_or(|t| t > 0.0) && self.robot.path_dt > 0.0) {
            return bad("robot.ik_position_tolerance and path_dt must be > 0".into());
        }
        let c = &self.contexts;
        let ordered = c.receiver_x[0] <= c.receiver_x[1] && c.receiver_y[0] <= c.receiver_y[1];
        if !ordered || !(0.0..=1.0).contains(&c.counter_probability) {
            return bad("contexts: ranges [min, max] and counter_probability in [0, 1]".into());
        }
        if let Some(b) = &c.body {
            b.validate().map_err(TrainError::Invalid)?;
        }
        if self.iterations == 0 || self.samples_per_iteration < 2 || self.threads == 0 {
            return bad("iterations >= 1, samples_per_iteration >= 2, threads >= 1".into());
        }
        Ok(())
    }
}

/// Progress after one iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    pub iteration: usize,
    pub iterations: usize,
    pub rollouts: usize,
    pub update: UpdateInfo,
    /// Reward of the mean policy at the evaluation contexts (one per posture, [`Posture::KNOWN`] order).
    pub eval_rewards: [f64; NUM_POSTURES],
    /// Position error of the mean policy there (m).
    pub eval_errors: [f64; NUM_POSTURES],
}

/// One row of the learning curve.
#[derive(Debug, Clone, PartialEq)]
pub struct CurvePoint {
    pub rollouts: usize,
    pub mean_reward: f64,
    pub eval_rewards: [f64; NUM_POSTURES],
    pub eval_errors: [f64; NUM_POSTURES],
    pub kl: f64,
    pub eta: f64,
}

/// Result of training.
#[derive(Debug, Clone)]
pub struct Trained {
    pub policy: GaussianPolicy,
    pub curve: Vec<CurvePoint>,
    pub rollouts: usize,
    pub eval_rollouts: usize,
}

/// The model and config together.
pub struct Trainer {
    pub config: TrainConfig,
    pub model: RehearsalModel,
}

/// One evaluated context.
#[derive(Debug)]
pub struct Evaluation {
    pub context: HandoverContext,
    pub omega: DVector<f64>,
    pub rollout: Rollout,
    pub terms: RewardTerms,
    pub reward: f64,
    pub target_position: Vector3<f64>,
    pub target_duration: f64,
    /// `omega` is outside the motion's parameter domain (e.g. `tau <= 0`): the policy node
    /// refuses such a plan. Rehearsed at the domain's edge and scored as refused, so a wide
    /// exploration draw (or an early mean) still says which way to go.
    pub out_of_domain: bool,
}

impl Evaluation {
    pub fn position_error(&self) -> f64 {
        (self.rollout.presented() - self.target_position).norm()
    }
}

/// Splitmix-style mixing of `(seed, iteration, index)` into one generator seed.
fn sample_seed(seed: u64, iteration: usize, index: usize) -> u64 {
    let mut r = Rng::new(seed ^ (iteration as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
    let a = r.next_u64();
    let mut r2 = Rng::new(a ^ (index as u64).wrapping_mul(0x8CB9_2BA7_2F3D_8DD7));
    r2.next_u64()
}

impl Trainer {
    pub fn new(config: TrainConfig, dmp: PositionDmp) -> Result<Trainer, TrainError> {
        config.validate()?;
        let task = config
            .robot
            .executor
            .task_config()
            .map_err(|e| TrainError::Invalid(format!("robot.executor_params: {e}")))?;
        let mut executor = task.executor;
        if let Some(t) = config.robot.ik_position_tolerance {
            executor.ik.position_tolerance = t;
        }
        let model = RehearsalModel {
            kin: HsrKinematics::default_model(),
            executor,
            start: whole_body([0.0; 3], task.carry_pose),
            goal_tolerance: task.goal_tolerance,
            dmp,
            outputs: config.policy.outputs.clone(),
            path_dt: config.robot.path_dt,
        };
        Ok(Trainer { config, model })
    }

    /// The initial policy: the configured mean for every context, diagonal covariance.
    pub fn initial_policy(&self) -> Result<GaussianPolicy, TrainError> {
        let p = &self.config.policy;
        let n = p.outputs.len();
        let m = p.features.dim();
        // A phi(c) = initial_mean for every known context: put the mean on the constant
        // feature (affine, quadratic) or on each one-hot posture feature.
        let mut gain = DMatrix::zeros(n, m);
        for i in 0..n {
            match p.features {
                FeatureMap::Affine | FeatureMap::Quadratic => gain[(i, 0)] = p.initial_mean[i],
                FeatureMap::PostureOnehot
                | FeatureMap::PostureAffine
                | FeatureMap::PostureInteraction
                | FeatureMap::PostureBody => {
                    for j in 0..NUM_POSTURES {
                        gain[(i, j)] = p.initial_mean[i];
                    }
                }
            }
        }
        let sigma = DMatrix::from_diagonal(&DVector::from_iterator(
            n,
            p.initial_std.iter().map(|s| s * s),
        ));
        Ok(GaussianPolicy::new(gain, sigma)?)
    }

    /// A context drawn from the training distribution.
    pub fn draw_context(&self, rng: &mut Rng) -> HandoverContext {
        let c = &self.config.contexts;
        let u = |rng: &mut Rng, r: [f64; 2]| r[0] + (r[1] - r[0]) * rng.uniform();
        let posture = Posture::KNOWN[(rng.next_u64() % NUM_POSTURES as u64) as usize];
        let receiver = Vector2::new(u(rng, c.receiver_x), u(rng, c.receiver_y));
        let fragility = rng.uniform();
        let counter = rng.uniform() < c.counter_probability;
        // drawn after the thesis' entries, so a config without bodies draws what it did
        let body = c.body.map_or(Body::UNKNOWN, |b| {
            let s = u(rng, b.stature);
            b.body(posture, s, rng.uniform())
        });
        HandoverContext {
            posture,
            receiver,
            fragility,
            counter,
            body,
        }
    }

    /// The evaluation contexts: the training receiver, fragility 0, no counter.
    pub fn eval_contexts(&self) -> [HandoverContext; NUM_POSTURES] {
        let r = self.config.contexts.training_receiver;
        Posture::KNOWN.map(|posture| HandoverContext {
            posture,
            receiver: Vector2::new(r[0], r[1]),
            fragility: 0.0,
            counter: false,
            body: Default::default(),
        })
    }

    pub fn phi(&self, c: &HandoverContext) -> Result<DVector<f64>, TrainError> {
        let v: [f64; CONTEXT_DIM] = c
            .vector()
            .map_err(|e| TrainError::Invalid(format!("context: {e}")))?;
        Ok(self.config.policy.features.phi(&v))
    }

    /// Rehearses `omega` in context `c` and scores it.
    pub fn evaluate(
        &self,
        c: &HandoverContext,
        omega: &DVector<f64>,
    ) -> Result<Evaluation, TrainError> {
        let feasible = crate::policy::upper_level::project_to_domain(
            &self.config.policy.outputs,
            omega.as_slice(),
        );
        let out_of_domain = feasible != omega.as_slice();
        let rollout = self.model.rollout(
            &feasible,
            Some(Vector3::new(c.receiver.x, c.receiver.y, 0.0)),
            true,
        )?;
        let mut t = terms(&self.config.targets, c, &rollout)
            .ok_or_else(|| TrainError::Invalid("unknown posture is never planned for".into()))?;
        if out_of_domain {
            t.refused = 1.0;
        }
        let target_position = self.config.targets.position(c).unwrap_or_default();
        let target_duration = self.config.targets.duration(c).unwrap_or_default();
        Ok(Evaluation {
            context: *c,
            omega: omega.clone(),
            rollout,
            reward: self.config.rewards.total(&t),
            terms: t,
            target_position,
            target_duration,
            out_of_domain,
        })
    }

    /// The mean policy's evaluation in a context.
    pub fn evaluate_mean(
        &self,
        policy: &GaussianPolicy,
        c: &HandoverContext,
    ) -> Result<Evaluation, TrainError> {
        let omega = policy.mean(&self.phi(c)?);
        self.evaluate(c, &omega)
    }

    /// Evaluates many `(context, omega)` pairs on `threads` threads, in order.
    pub fn evaluate_all(
        &self,
        jobs: &[(HandoverContext, DVector<f64>)],
    ) -> Vec<Result<Evaluation, TrainError>> {
        let threads = self.config.threads.min(jobs.len()).max(1);
        let chunk = jobs.len().div_ceil(threads);
        std::thread::scope(|s| {
            let handles: Vec<_> = jobs
                .chunks(chunk.max(1))
                .map(|part| {
                    s.spawn(move || {
                        part.iter()
                            .map(|(c, w)| self.evaluate(c, w))
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            handles
                .into_iter()
                .flat_map(|h| {
                    h.join()
                        .unwrap_or_else(|_| vec![Err(TrainError::WorkerPanicked)])
                })
                .collect()
        })
    }

    /// Runs the training; `progress` is called after every iteration.
    pub fn train(&self, mut progress: impl FnMut(&Progress)) -> Result<Trained, TrainError> {
        let cfg = &self.config;
        let mut learner = Creps::new(cfg.creps.clone(), self.initial_policy()?)?;
        if let Some(mask) = cfg.policy.mask()? {
            learner = learner.with_mask(mask)?;
        }
        let eval = self.eval_contexts();
        let mut curve = Vec::new();
        let mut rollouts = 0;
        let mut eval_rollouts = 0;
        for k in 0..cfg.iterations {
            let jobs: Vec<(HandoverContext, DVector<f64>)> = (0..cfg.samples_per_iteration)
                .map(|j| {
                    let mut rng = Rng::new(sample_seed(cfg.seed, k, j));
                    let c = self.draw_context(&mut rng);
                    let phi = self.phi(&c)?;
                    Ok((c, learner.policy().sample(&phi, &mut rng)))
                })
                .collect::<Result<_, TrainError>>()?;
            let results = self.evaluate_all(&jobs);
            let mut samples = Vec::with_capacity(jobs.len());
            for r in results {
                let e = r?;
                samples.push(Sample {
                    phi: self.phi(&e.context)?,
                    omega: e.omega,
                    reward: e.reward,
                });
            }
            rollouts += samples.len();
            let update = learner.update(samples)?;
            let evals: Vec<(HandoverContext, DVector<f64>)> = eval
                .iter()
                .map(|c| Ok((*c, learner.policy().mean(&self.phi(c)?))))
                .collect::<Result<_, TrainError>>()?;
            let ev = self.evaluate_all(&evals);
            eval_rollouts += ev.len();
            let mut eval_rewards = [0.0; NUM_POSTURES];
            let mut eval_errors = [0.0; NUM_POSTURES];
            for (i, e) in ev.into_iter().enumerate() {
                let e = e?;
                eval_rewards[i] = e.reward;
                eval_errors[i] = e.position_error();
            }
            let p = Progress {
                iteration: k + 1,
                iterations: cfg.iterations,
                rollouts,
                update: update.clone(),
                eval_rewards,
                eval_errors,
            };
            progress(&p);
            curve.push(CurvePoint {
                rollouts,
                mean_reward: update.mean_reward,
                eval_rewards,
                eval_errors,
                kl: update.kl,
                eta: update.eta,
            });
        }
        Ok(Trained {
            policy: learner.policy().clone(),
            curve,
            rollouts,
            eval_rollouts,
        })
    }

    /// The policy file of a trained policy (`a = 0`, `A` = the gain, `sigma`).
    pub fn policy_file(
        &self,
        t: &Trained,
        dmp_file: &Path,
        provenance: serde_yaml::Value,
    ) -> PolicyFile {
        let g = &t.policy.gain;
        let mut file = PolicyFile {
            frame: "base_footprint".into(),
            features: self.config.policy.features,
            outputs: self.config.policy.outputs.clone(),
            a: vec![0.0; g.nrows()],
            a_matrix: (0..g.nrows())
                .map(|i| g.row(i).iter().copied().collect())
                .collect(),
            sigma: Some(
                (0..t.policy.sigma.nrows())
                    .map(|i| t.policy.sigma.row(i).iter().copied().collect())
                    .collect(),
            ),
            dmp: PathBuf::from(dmp_file),
            version: None,
            parent: None,
            ancestors: Vec::new(),
            domain: Some(self.domain()),
            provenance: Some(provenance),
        };
        file.version = Some(crate::policy::upper_level::content_version(&file));
        file
    }

    /// The contexts the training draws its receivers from (the policy's domain).
    pub fn domain(&self) -> Domain {
        let c = &self.config.contexts;
        let body = c.body.map(|b| {
            (
                crate::policy::context::CONTEXT_LABELS[STATURE].to_string(),
                b.stature,
            )
        });
        Domain(
            [
                ("receiver_x".to_string(), c.receiver_x),
                ("receiver_y".to_string(), c.receiver_y),
            ]
            .into_iter()
            .chain(body)
            .collect(),
        )
    }
}

/// The learning curve as a figure: mean-policy reward and hand-over position error at the
/// evaluation contexts, and the mean reward of the training roll-outs, against roll-outs.
pub fn curve_figure(curve: &[CurvePoint]) -> crate::io::plot::Figure {
    use crate::io::plot::{Figure, Panel, Series};
    let per = |f: &dyn Fn(&CurvePoint) -> f64| -> Vec<(f64, f64)> {
        curve.iter().map(|p| (p.rollouts as f64, f(p))).collect()
    };
    let mut reward = Panel::new(
        "mean policy at the training receiver",
        "roll-outs",
        "reward",
    );
    let mut error = Panel::new("hand-over position error", "roll-outs", "error (cm)");
    for (i, posture) in Posture::KNOWN.iter().enumerate() {
        reward = reward.with(Series::line(posture.name(), per(&|p| p.eval_rewards[i])));
        error = error.with(Series::line(
            posture.name(),
            per(&|p| p.eval_errors[i] * 100.0),
        ));
    }
    let samples = Panel::new("training roll-outs", "roll-outs", "mean reward")
        .with(Series::line("all contexts", per(&|p| p.mean_reward)));
    Figure::new("C-REPS hand-over training", 3)
        .with(reward)
        .with(error)
        .with(samples)
}

/// One row of the final table.
#[derive(Debug)]
pub struct TableRow {
    pub label: String,
    pub eval: Evaluation,
}

/// Generalisation over held-out contexts.
#[derive(Debug, Clone, PartialEq)]
pub struct Generalisation {
    pub contexts: usize,
    pub max_position_error: f64,
    pub mean_position_error: f64,
    /// Largest `|T - T'| / T'`, `T' = max(T*, T_min)`: the context's target duration `T*`,
    /// or, when the target is faster than the planned path can be executed within the
    /// end-effector speed limit, that fastest execution `T_min` (the executor slows such a
    /// plan down to the limit; no policy can be both on target and within the limit).
    pub max_duration_error: f64,
    pub mean_duration_error: f64,
    /// Contexts whose target `T*` is below `T_min`, and their largest `(T - T*) / T*`.
    pub speed_limited: usize,
    pub max_speed_limited_excess: f64,
    /// Contexts the executor refused.
    pub refused: usize,
    /// `|z - z*|` of the hand-over point (m): how well its height follows the body.
    pub max_height_error: f64,
    pub mean_height_error: f64,
}

/// The mean policy for a receiver of one size (training receiver, fragility 0, no counter).
#[derive(Debug)]
pub struct BodyRow {
    pub posture: Posture,
    pub stature: f64,
    /// Seat or bed height (m; 0 standing).
    pub support: f64,
    /// The receiver's shoulder height (m): the point must stay below it (`None` lying).
    pub shoulder: Option<f64>,
    pub eval: Evaluation,
}

impl BodyRow {
    /// Height of the presented object (m).
    pub fn height(&self) -> f64 {
        self.eval.rollout.presented().z
    }

    /// `z - z*` (m).
    pub fn height_error(&self) -> f64 {
        self.height() - self.eval.target_position.z
    }
}

/// Fragility 0 vs 1 at the training receiver, per posture.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedContrast {
    pub posture: Posture,
    pub duration_0: f64,
    pub duration_1: f64,
    /// PWTD between the two paths (m).
    pub pwtd: f64,
}

impl Trainer {
    /// Mean policy at the training receiver: each posture with fragility 0 and 1, and with
    /// a counter.
    pub fn table(&self, policy: &GaussianPolicy) -> Result<Vec<TableRow>, TrainError> {
        let mut jobs = Vec::new();
        let mut labels = Vec::new();
        for c in self.eval_contexts() {
            for (f, counter) in [(0.0, false), (1.0, false), (0.0, true)] {
                let ctx = HandoverContext {
                    fragility: f,
                    counter,
                    ..c
                };
                labels.push(format!(
                    "{} f={f:.0}{}",
                    c.posture,
                    if counter { " counter" } else { "" }
                ));
                jobs.push((ctx, policy.mean(&self.phi(&ctx)?)));
            }
        }
        self.evaluate_all(&jobs)
            .into_iter()
            .zip(labels)
            .map(|(e, label)| Ok(TableRow { label, eval: e? }))
            .collect()
    }

    /// Held-out contexts from an independent stream (`seed`), without and with counter.
    pub fn generalisation(
        &self,
        policy: &GaussianPolicy,
        n: usize,
        seed: u64,
    ) -> Result<Generalisation, TrainError> {
        let mut rng = Rng::new(seed ^ 0x7E57_C0DE);
        let mut jobs = Vec::new();
        for _ in 0..n {
            let c = self.draw_context(&mut rng);
            jobs.push((c, policy.mean(&self.phi(&c)?)));
        }
        let evals = self
            .evaluate_all(&jobs)
            .into_iter()
            .collect::<Result<Vec<_>, _>>()?;
        let pos: Vec<f64> = evals.iter().map(|e| e.position_error()).collect();
        let height: Vec<f64> = evals
            .iter()
            .map(|e| (e.rollout.presented().z - e.target_position.z).abs())
            .collect();
        // the fastest the hand may move anywhere (far from the receiver)
        let allowed = self.model.executor.speed.speed_far * self.model.executor.velocity_margin;
        let mut dur = Vec::new();
        let mut limited = Vec::new();
        for e in &evals {
            let r = &e.rollout;
            let (Some(d), Some(peak), Some(scale)) = (r.duration, r.peak_speed, r.time_scale)
            else {
                continue;
            };
            // Already at the limits if the executor slowed it down (by the hand speed or a
            // joint's velocity limit); else at best the peak at the far speed (a lower bound).
            let fastest = if scale > 1.0 { d } else { d * peak / allowed };
            let target = e.target_duration.max(fastest);
            dur.push((d - target).abs() / target);
            if fastest > e.target_duration {
                limited.push((d - e.target_duration) / e.target_duration);
            }
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        Ok(Generalisation {
            contexts: n,
            max_position_error: pos.iter().copied().fold(0.0, f64::max),
            mean_position_error: mean(&pos),
            max_duration_error: dur.iter().copied().fold(0.0, f64::max),
            mean_duration_error: mean(&dur),
            speed_limited: limited.len(),
            max_speed_limited_excess: limited.iter().copied().fold(0.0, f64::max),
            refused: evals
                .iter()
                .filter(|e| e.rollout.refused.is_some() || e.out_of_domain)
                .count(),
            max_height_error: height.iter().copied().fold(0.0, f64::max),
            mean_height_error: mean(&height),
        })
    }

    /// The mean policy for receivers of each of `statures` in every posture, on the
    /// anchor's chair and bed, then on the lowest and highest seat and bed of the training
    /// distribution at 1.7 m (the training receiver, fragility 0, no counter).
    pub fn body_table(
        &self,
        policy: &GaussianPolicy,
        statures: &[f64],
    ) -> Result<Vec<BodyRow>, TrainError> {
        use crate::perception::anthropometry::{nominal_support, shoulder_height, ANCHOR_STATURE};
        let dist = self.config.contexts.body.ok_or_else(|| {
            TrainError::Invalid("contexts.body: the config trains for one body".into())
        })?;
        let mut cases = Vec::new();
        for p in Posture::KNOWN {
            cases.extend(statures.iter().map(|s| (p, *s, nominal_support(p))));
        }
        for (p, r) in [(Posture::Sitting, dist.seat), (Posture::Lying, dist.bed)] {
            cases.extend(r.map(|u| (p, ANCHOR_STATURE, u)));
        }
        let ctx = self.eval_contexts()[0];
        let mut jobs = Vec::new();
        for (p, s, u) in &cases {
            let c = HandoverContext {
                posture: *p,
                body: Body::of(*p, *s, *u),
                ..ctx
            };
            jobs.push((c, policy.mean(&self.phi(&c)?)));
        }
        self.evaluate_all(&jobs)
            .into_iter()
            .zip(cases)
            .map(|(e, (posture, stature, support))| {
                let e = e?;
                let shoulder = shoulder_height(posture, e.context.body.resolve(posture));
                Ok(BodyRow {
                    posture,
                    stature,
                    support,
                    shoulder,
                    eval: e,
                })
            })
            .collect()
    }

    /// Fragility 0 against 1 at the training receiver (no counter).
    pub fn speed_contrast(
        &self,
        policy: &GaussianPolicy,
    ) -> Result<Vec<SpeedContrast>, TrainError> {
        let mut out = Vec::new();
        for c in self.eval_contexts() {
            let e0 = self.evaluate_mean(policy, &c)?;
            let e1 = self.evaluate_mean(
                policy,
                &HandoverContext {
                    fragility: 1.0,
                    ..c
                },
            )?;
            out.push(SpeedContrast {
                posture: c.posture,
                duration_0: e0.rollout.duration.unwrap_or(f64::NAN),
                duration_1: e1.rollout.duration.unwrap_or(f64::NAN),
                pwtd: crate::skill::dmp::metrics::pwtd(&e0.rollout.path, &e1.rollout.path)
                    .unwrap_or(f64::NAN),
            });
        }
        Ok(out)
    }
}

/// Writes the learning curve as CSV: `rollouts,mean_reward,kl,eta,reward_<posture>...,error_<posture>_m...`.
pub fn curve_csv(curve: &[CurvePoint]) -> String {
    let mut s = String::from(
        "rollouts,mean_reward,kl,eta,reward_standing,reward_sitting,reward_lying,error_standing_m,error_sitting_m,error_lying_m\n",
    );
    for p in curve {
        s.push_str(&format!(
            "{},{:.6},{:.6},{:.6e},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}\n",
            p.rollouts,
            p.mean_reward,
            p.kl,
            p.eta,
            p.eval_rewards[0],
            p.eval_rewards[1],
            p.eval_rewards[2],
            p.eval_errors[0],
            p.eval_errors[1],
            p.eval_errors[2]
        ));
    }
    s
}

#[cfg(test)]
pub(crate) mod tests {

    /// The shipped policy predicts the shipped executor: it was trained with the planning
    /// settings params/dmp_executor.yaml has now (else: retrain with `handover train`).
    #[test]
    fn the_shipped_policy_was_trained_with_the_shipped_executor_params() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let policy: crate::policy::upper_level::PolicyFile = serde_yaml::from_str(
            &std::fs::read_to_string(root.join("params/models/handover_policy.yaml")).unwrap(),
        )
        .unwrap();
        let trained_with = policy
            .provenance
            .as_ref()
            .and_then(|p| p.get("executor"))
            .cloned()
            .expect("the policy records the executor settings it was trained with");
        let now = ExecutorParams::from_params_file(
            &root.join("params/dmp_executor.yaml"),
            "dmp_executor",
        )
        .unwrap()
        .planning_settings();
        assert_eq!(
            trained_with, now,
            "params/dmp_executor.yaml changed since the policy was trained: retrain it (handover train, see the README)"
        );
        // and it knows where its receivers were: the training config's
        let trainer = Trainer::new(
            config(),
            crate::skill::dmp::CartesianDmp::load_yaml(
                root.join("params/models/handover_dmp.yaml"),
            )
            .unwrap()
            .0
            .position()
            .clone(),
        )
        .unwrap();
        assert_eq!(policy.domain, Some(trainer.domain()));
    }
    use super::*;

    /// Issue 27's figures for the shipped policy (the README's table): the hand-over height
    /// follows the anthropometric target within 3 cm over statures 1.0-2.0 m in every
    /// posture and the seat and bed extremes, within 5 cm on held-out contexts (random
    /// bodies, positions, objects), the thesis' 1.7 m adult points within 2 cm, and no
    /// child or adult is handed anything above their shoulder.
    #[test]
    fn the_shipped_policy_scales_with_the_receiver() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let shipped = crate::policy::upper_level::LinearPolicy::load(
            &root.join("params/models/handover_policy.yaml"),
        )
        .unwrap();
        assert!(
            shipped.file.a.iter().all(|v| *v == 0.0),
            "the posture one-hot carries the offset"
        );
        let rows = shipped.gain().nrows();
        let policy =
            GaussianPolicy::new(shipped.gain().clone(), DMatrix::identity(rows, rows) * 1e-6)
                .unwrap();
        let trainer = Trainer::new(config(), dmp()).unwrap();
        let statures = [1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 1.8, 1.9, 2.0];
        let table = trainer.body_table(&policy, &statures).unwrap();
        assert_eq!(table.len(), 3 * statures.len() + 4);
        for r in &table {
            let at = format!("{:?} {:.2} m on {:.2} m", r.posture, r.stature, r.support);
            assert!(
                r.eval.rollout.refused.is_none() && !r.eval.out_of_domain,
                "{at}: refused"
            );
            assert!(
                r.height_error().abs() <= 0.03,
                "{at}: {:.3} m off",
                r.height_error()
            );
            if let Some(shoulder) = r.shoulder {
                assert!(r.height() < shoulder, "{at}: above the shoulder");
            }
        }
        for (p, z) in [
            (Posture::Standing, 1.0),
            (Posture::Sitting, 0.7),
            (Posture::Lying, 0.7),
        ] {
            let adult = table
                .iter()
                .find(|r| r.posture == p && r.stature == 1.7 && r.support != 0.38)
                .unwrap();
            assert!(
                (adult.height() - z).abs() <= 0.02,
                "{p:?}: {:.3} m",
                adult.height()
            );
        }
        let held_out = trainer.generalisation(&policy, 60, 27).unwrap();
        assert!(held_out.max_height_error <= 0.05, "{held_out:?}");
    }

    pub(crate) fn config() -> TrainConfig {
        TrainConfig::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("params/training/train.yaml"))
            .unwrap()
    }

    fn dmp() -> PositionDmp {
        crate::skill::dmp::CartesianDmp::load_yaml(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("params/models/handover_dmp.yaml"),
        )
        .unwrap()
        .0
        .position()
        .clone()
    }

    #[test]
    fn shipped_config_is_valid_and_bad_configs_are_refused() {
        let c = config();
        let mut bad = c.clone();
        bad.policy.initial_std.pop();
        assert!(matches!(bad.validate(), Err(TrainError::Invalid(_))));
        let mut bad = c.clone();
        bad.creps.epsilon = f64::NAN;
        assert!(bad.validate().is_err());
        let mut bad = c.clone();
        bad.contexts.counter_probability = 2.0;
        assert!(bad.validate().is_err());
        let mut bad = c.clone();
        bad.policy
            .depends_on
            .insert("tau".into(), vec!["weather".into()]);
        assert!(bad.validate().is_err());
        let mask = c.policy.mask().unwrap().unwrap();
        let goal_x = c.policy.outputs.iter().position(|o| o == "goal_x").unwrap();
        // goal: posture, receiver position and body, never fragility or counter
        let want: Vec<bool> = (0..c.policy.features.dim())
            .map(|f| {
                let l = c.policy.features.feature_label(f).unwrap();
                ["standing", "sitting", "lying", "receiver_x", "receiver_y"].contains(&l.as_str())
                    || l.ends_with("*stature")
                    || l.ends_with("*head_height")
            })
            .collect();
        assert_eq!(mask[goal_x], want);
        // per-posture counter slopes with the interaction features
        let mut pi = c.policy.clone();
        pi.features = FeatureMap::PostureInteraction;
        // (which has no body entries)
        for uses in pi.depends_on.values_mut() {
            uses.retain(|u| !u.contains("stature") && !u.contains("head_height"));
        }
        pi.depends_on.insert(
            "dw_".into(),
            vec!["posture".into(), "posture*counter".into()],
        );
        let m = pi.mask().unwrap().unwrap();
        let dw = pi
            .outputs
            .iter()
            .position(|o| o.starts_with("dw_"))
            .unwrap();
        let used: Vec<String> = (0..pi.features.dim())
            .filter(|f| m[dw][*f])
            .map(|f| pi.features.feature_label(f).unwrap())
            .collect();
        assert_eq!(
            used,
            [
                "standing",
                "sitting",
                "lying",
                "standing*counter",
                "sitting*counter",
                "lying*counter"
            ]
        );
        pi.features = FeatureMap::Affine;
        assert!(pi.mask().is_err());
    }

    #[test]
    fn an_out_of_domain_omega_is_scored_as_refused_not_an_error() {
        let t = Trainer::new(config(), dmp()).unwrap();
        let c = t.eval_contexts()[0];
        let mut omega = DVector::from_vec(t.config.policy.initial_mean.clone());
        let ok = t.evaluate(&c, &omega).unwrap();
        assert!(!ok.out_of_domain);
        let tau = t
            .config
            .policy
            .outputs
            .iter()
            .position(|o| o == "tau")
            .unwrap();
        omega[tau] = -1.0;
        let bad = t.evaluate(&c, &omega).unwrap();
        assert!(bad.out_of_domain);
        assert_eq!(bad.terms.refused, 1.0);
        assert_eq!(
            bad.omega[tau], -1.0,
            "the draw itself is what the learner sees"
        );
        // the same rehearsal as the motion at the domain's edge (there, the executor
        // refuses it too: far too fast for the limits), never better than the valid draw
        omega[tau] = 2.0 * crate::policy::upper_level::MIN_TAU;
        let edge = t.evaluate(&c, &omega).unwrap();
        assert!(!edge.out_of_domain);
        assert_eq!(edge.rollout.path, bad.rollout.path);
        assert!(
            bad.reward <= edge.reward && bad.reward < ok.reward,
            "bad {:?} {} edge {:?} {} ok {}",
            bad.terms,
            bad.reward,
            edge.terms,
            edge.reward,
            ok.reward
        );
    }

    #[test]
    fn training_is_deterministic_and_independent_of_threads() {
        let mut c = config();
        c.iterations = 2;
        c.samples_per_iteration = 6;
        c.threads = 1;
        let a = Trainer::new(c.clone(), dmp())
            .unwrap()
            .train(|_| {})
            .unwrap();
        c.threads = 2;
        let b = Trainer::new(c.clone(), dmp())
            .unwrap()
            .train(|_| {})
            .unwrap();
        assert_eq!(a.policy, b.policy);
        c.seed += 1;
        let d = Trainer::new(c, dmp()).unwrap().train(|_| {}).unwrap();
        assert_ne!(a.policy, d.policy);
        assert_eq!(a.rollouts, 12);
    }
}
