//! A better policy from the hand-overs the robot did: model-based C-REPS on real executions
//! (`handover improve`), after GPREPS (Kupcsik, Deisenroth, Peters, Neumann, AAAI 2013 / AIJ
//! 2017): a model of the reward is fitted to the few real roll-outs, it scores many
//! artificial ones, and one KL-bounded C-REPS update learns from those.
//!
//! 1. **Episodes** ([`episodes`](super::episodes)): the usable ones of the policy and of the
//!    versions it was improved from (the reward model learns from all real roll-outs ever
//!    made, as in GPREPS), each with its measured reward (reach time, release delay, not
//!    taken, rating).
//! 2. **A reward model**: `R_measured ≈ ψ(c, ω)ᵀ β`, a weighted ridge regression, with `ψ`
//!    the context's features `φ(c)`, their products with the hand-over point's offset `δg`
//!    from the old policy's mean at `c`, the squares and cross products of `δg`, and tau's
//!    offset and its square: a quadratic in the point with a context-dependent centre (a
//!    receiver's preferred point, seen through their reach times). It is local: an episode
//!    `|δg|` from the current mean weighs `exp(-|δg|² / 2ℓ²)` (`locality` ℓ, 3 cm), since a
//!    reach time that grows linearly with the distance is a cone no quadratic follows
//!    over the whole way the point has come. A Gaussian process on its residuals (the 300
//!    nearest episodes) adds the cone's tip. The ridge is a prior, worth `ridge` episodes,
//!    that every coefficient is 0 (the flat model, where the rehearsal terms below decide).
//! 3. **Artificial roll-outs**: the episodes' distinct contexts (up to `contexts`), `ω` from
//!    the policy with its `Σ` floored (a goal coordinate: 1.5 times the spread the episodes
//!    explored, 1 cm to `sample_goal_std`, so the model is not extrapolated far from its
//!    data; tau: `sample_tau_std`), scored by the reward model plus the rehearsal terms of
//!    the training config that keep a motion smooth and within the limits (the executor's
//!    plan of each, as in training: jerk, counter clearance, slow-down by the limits,
//!    refusal; not the position, shape and duration terms, whose targets pull toward
//!    rehearsal's own hand-over point), and an anchor that keeps tau where it was unless a
//!    measured term says otherwise (`tau_anchor · ((τ − τ_old) / 0.5 s)²`).
//! 4. **The update**: C-REPS with the KL bound `epsilon` (1.5), the structure of `A` kept
//!    (an entry that is 0 stays 0). Then **the bound**: if the mean hand-over point moved
//!    by more than `bound` (5 cm) at any episode's context — or, where a context group
//!    (posture, 10 cm cell) has fewer than 10 episodes, more than `bound · n / 10` — the
//!    change of `A` is scaled down until it does not (the mean is linear in `A`): one
//!    update moves the point by at most `bound`, whatever the episodes say, and three
//!    hand-overs cannot carry it as far as thirty.
//!
//! The new policy file has a new version (its content hash) and names its parent.

use nalgebra::{DMatrix, DVector, Vector2};
use serde::Serialize;

use hsr_handover_msgs::hsr_handover_msgs::HandoverEpisode;

use super::{
    creps::{Creps, CrepsConfig, GaussianPolicy, Sample},
    episodes::{usable, Episode, OutcomeWeights, Refused},
    rewards::RewardWeights,
    training::{TrainError, Trainer},
};
use crate::{
    policy::{
        context::HandoverContext,
        upper_level::{content_version, LinearPolicy, PolicyFile},
    },
    rng::Rng,
};

/// Settings of one improvement.
#[derive(Debug, Clone, PartialEq)]
pub struct ImproveConfig {
    /// KL bound of the C-REPS update.
    pub epsilon: f64,
    /// The most the mean hand-over point may move at any episode's context (m).
    pub bound: f64,
    /// Artificial roll-outs: at most this many of the episodes' distinct contexts, and at
    /// least this many draws per context (`contexts × per_context` in all, spread over the
    /// contexts there are).
    pub contexts: usize,
    pub per_context: usize,
    /// The artificial draws' standard deviation of a goal coordinate: 1.5 times the spread
    /// of the episodes' exploration, between 1 cm and this (m); of tau, at least this (s).
    pub sample_goal_std: f64,
    pub sample_tau_std: f64,
    /// The reward model's prior toward flat (where the rehearsal terms decide), worth this
    /// many episodes.
    pub ridge: f64,
    pub weights: OutcomeWeights,
    /// Weight of tau's anchor `((tau - tau_old) / 0.5 s)²`.
    pub tau_anchor: f64,
    /// The reward model's reach around the current mean point (m): an episode `d` away
    /// weighs `exp(-d² / 2ℓ²)`.
    pub locality: f64,
    pub seed: u64,
}

/// The artificial draws' smallest standard deviation of a goal coordinate (m).
const MIN_SAMPLE_GOAL_STD: f64 = 0.01;
/// The artificial draws' standard deviation of a goal coordinate, in units of the spread
/// the episodes explored.
const SAMPLE_SPREAD: f64 = 1.5;

/// The unit of tau's anchor (s).
const TAU_ANCHOR_UNIT: f64 = 0.5;

impl Default for ImproveConfig {
    fn default() -> Self {
        ImproveConfig {
            epsilon: 1.5,
            bound: 0.05,
            contexts: 40,
            per_context: 5,
            sample_goal_std: 0.04,
            sample_tau_std: 0.3,
            ridge: 0.5,
            weights: OutcomeWeights::default(),
            tau_anchor: 1.0,
            locality: 0.03,
            seed: 1,
        }
    }
}

/// Why no improvement was made.
#[derive(Debug, thiserror::Error)]
pub enum ImproveError {
    #[error("no episode can be learned from ({refused} refused; the report lists why)")]
    NoEpisodes { refused: usize },
    #[error("improve settings: {0}")]
    Config(String),
    #[error(transparent)]
    Train(#[from] TrainError),
}

/// What one context group of the episodes saw.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContextReport {
    pub posture: String,
    /// The group's receiver position (m, base_footprint; rounded to 10 cm for grouping).
    pub receiver: [f64; 2],
    pub episodes: usize,
    pub mean_measured_reward: f64,
    /// The model's reward (measured part + rehearsal) of the old and the new mean.
    pub predicted_before: f64,
    pub predicted_after: f64,
    /// The mean hand-over point before and after (m) and how far it moved; tau's change (s).
    pub point_before: [f64; 3],
    pub point_after: [f64; 3],
    pub point_moved_m: f64,
    pub tau_moved_s: f64,
}

/// What `handover improve` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImproveReport {
    pub parent_version: String,
    pub version: String,
    pub episodes_used: usize,
    pub refused: Vec<Refused>,
    pub artificial_rollouts: usize,
    /// The reward model's fit on the episodes (R²).
    pub model_r2: f64,
    pub kl: f64,
    pub eta: f64,
    /// The bound (m), and the share of the C-REPS change kept to stay within it (1 = all).
    pub bound_m: f64,
    pub bound_scale: f64,
    pub largest_point_move_m: f64,
    pub contexts: Vec<ContextReport>,
}

/// One episode in the learner's terms: the context the policy was evaluated at (inside its
/// domain), its features, the executed omega less the policy's offset there (`a` and the
/// domain shift), and the measured reward.
struct Point {
    context: HandoverContext,
    shift: DVector<f64>,
    phi: DVector<f64>,
    omega: DVector<f64>,
    reward: f64,
}

/// The reward model: `ψ(φ, δ)ᵀ β` with `δ = ω - A_old φ` (see the module docs).
struct RewardModel {
    goal: [usize; 3],
    tau: Option<usize>,
    beta: DVector<f64>,
    /// A Gaussian process on what the quadratic leaves over (the kink of a reach time that
    /// grows with the distance from a point), over the points nearest the current mean:
    /// their scaled inputs and weights `(K + σ²I)⁻¹ r`.
    gp_inputs: Vec<DVector<f64>>,
    gp_alpha: DVector<f64>,
    gp_scale: f64,
}

/// The Gaussian process's length scales: of a hand-over point's offset (m), of tau's (s),
/// of a context feature (posture one-hot, receiver position, fragility, counter).
const GP_LENGTH_GOAL: f64 = 0.02;
const GP_LENGTH_TAU: f64 = 0.5;
const GP_LENGTH_CONTEXT: f64 = 0.5;
/// At most this many episodes (the nearest to the current mean) in the Gaussian process.
const GP_POINTS: usize = 300;

impl RewardModel {
    fn features(
        goal: &[usize; 3],
        tau: Option<usize>,
        phi: &DVector<f64>,
        delta: &DVector<f64>,
    ) -> DVector<f64> {
        let g: Vec<f64> = goal.iter().map(|&i| delta[i]).collect();
        let mut v = Vec::with_capacity(phi.len() * 4 + 10);
        v.extend(phi.iter());
        for gk in &g {
            v.extend(phi.iter().map(|p| p * gk));
        }
        v.extend(g.iter().map(|x| x * x));
        v.extend([g[0] * g[1], g[0] * g[2], g[1] * g[2]]);
        if let Some(t) = tau {
            v.extend([delta[t], delta[t] * delta[t]]);
        }
        DVector::from_vec(v)
    }

    /// Weighted ridge fit: each point weighs `exp(-|δg|² / 2ℓ²)`, `δg` its hand-over
    /// point's offset from the current mean — a local model around where the policy is (a
    /// quadratic cannot follow a reach time that grows linearly with the distance over the
    /// whole way the point has come).
    fn fit(
        goal: [usize; 3],
        tau: Option<usize>,
        points: &[(DVector<f64>, DVector<f64>, f64)],
        ridge: f64,
        locality: f64,
    ) -> (RewardModel, f64) {
        let rows: Vec<DVector<f64>> = points
            .iter()
            .map(|(phi, delta, _)| Self::features(&goal, tau, phi, delta))
            .collect();
        let weights: Vec<f64> = points
            .iter()
            .map(|(_, d, _)| {
                let g2: f64 = goal.iter().map(|&i| d[i] * d[i]).sum();
                (-g2 / (2.0 * locality * locality)).exp()
            })
            .collect();
        let p = rows[0].len();
        let x = DMatrix::from_fn(rows.len(), p, |i, j| rows[i][j] * weights[i].sqrt());
        let y = DVector::from_iterator(
            points.len(),
            points.iter().zip(&weights).map(|(t, w)| t.2 * w.sqrt()),
        );
        let mut xtx = x.transpose() * &x;
        // A prior worth `ridge` episodes that every coefficient is 0 (the flat model: the
        // rehearsal terms decide), per feature on its own scale (a point's squared offset,
        // 1e-3 m², is as free to fit as a context feature, 1): a few episodes move the
        // model little, many move it as far as they say.
        let n_eff = weights.iter().sum::<f64>().max(1e-12);
        for i in 0..p {
            xtx[(i, i)] += ridge * (xtx[(i, i)] / n_eff).max(1e-12);
        }
        let xty = x.transpose() * &y;
        let beta = xtx
            .cholesky()
            .map(|c| c.solve(&xty))
            .unwrap_or_else(|| DVector::zeros(p));
        // the process on the residuals of the episodes nearest the current mean
        let mut order: Vec<usize> = (0..points.len()).collect();
        order.sort_by(|&a, &b| weights[b].total_cmp(&weights[a]));
        order.truncate(GP_POINTS);
        let residual: Vec<f64> = order
            .iter()
            .map(|&i| points[i].2 - rows[i].dot(&beta))
            .collect();
        let inputs: Vec<DVector<f64>> = order
            .iter()
            .map(|&i| Self::scaled(&goal, tau, &points[i].0, &points[i].1))
            .collect();
        let k = residual.len();
        let var = residual.iter().map(|r| r * r).sum::<f64>() / k.max(1) as f64;
        let scale = var.max(1e-6);
        let noise = 0.25 * scale + 1e-4;
        let gram = DMatrix::from_fn(k, k, |i, j| {
            scale * (-0.5 * (&inputs[i] - &inputs[j]).norm_squared()).exp()
                + if i == j { noise } else { 0.0 }
        });
        let alpha = gram
            .cholesky()
            .map(|c| c.solve(&DVector::from_vec(residual.clone())))
            .unwrap_or_else(|| DVector::zeros(k));
        let model = RewardModel {
            goal,
            tau,
            beta,
            gp_inputs: inputs,
            gp_alpha: alpha,
            gp_scale: scale,
        };
        // R² on the episodes (unweighted)
        let ys: Vec<f64> = points.iter().map(|t| t.2).collect();
        let mean = ys.iter().sum::<f64>() / ys.len() as f64;
        let ss_tot: f64 = ys.iter().map(|v| (v - mean).powi(2)).sum();
        let ss_res: f64 = points
            .iter()
            .map(|(phi, d, y)| (y - model.predict(phi, d)).powi(2))
            .sum();
        let r2 = if ss_tot > 0.0 {
            1.0 - ss_res / ss_tot
        } else {
            0.0
        };
        (model, r2)
    }

    fn scaled(
        goal: &[usize; 3],
        tau: Option<usize>,
        phi: &DVector<f64>,
        delta: &DVector<f64>,
    ) -> DVector<f64> {
        let mut v: Vec<f64> = phi.iter().map(|p| p / GP_LENGTH_CONTEXT).collect();
        v.extend(goal.iter().map(|&i| delta[i] / GP_LENGTH_GOAL));
        if let Some(t) = tau {
            v.push(delta[t] / GP_LENGTH_TAU);
        }
        DVector::from_vec(v)
    }

    fn predict(&self, phi: &DVector<f64>, delta: &DVector<f64>) -> f64 {
        let quadratic = Self::features(&self.goal, self.tau, phi, delta).dot(&self.beta);
        let s = Self::scaled(&self.goal, self.tau, phi, delta);
        let gp: f64 = self
            .gp_inputs
            .iter()
            .zip(self.gp_alpha.iter())
            .map(|(x, a)| a * self.gp_scale * (-0.5 * (&s - x).norm_squared()).exp())
            .sum();
        quadratic + gp
    }
}

/// One improvement of `policy` from the episode records (see the module docs): the new
/// policy file and the report. `trainer` rehearses (the training config and the DMP).
pub fn improve(
    policy: &LinearPolicy,
    trainer: &Trainer,
    records: &[HandoverEpisode],
    mut refused: Vec<Refused>,
    cfg: &ImproveConfig,
) -> Result<(PolicyFile, ImproveReport), ImproveError> {
    if !(cfg.epsilon > 0.0 && cfg.bound > 0.0 && cfg.contexts > 0 && cfg.per_context > 1) {
        return Err(ImproveError::Config(format!("{cfg:?}")));
    }
    let version = policy.version();
    let labels = &policy.file.outputs;
    let lineage: Vec<String> = std::iter::once(version.clone())
        .chain(policy.file.ancestors.iter().rev().cloned())
        .collect();
    let episodes: Vec<Episode> = records
        .iter()
        .filter_map(|r| match usable(r, &lineage, labels) {
            Ok(e) => Some(e),
            Err(why) => {
                refused.push(Refused {
                    what: format!("goal {}", r.goal_id),
                    why,
                });
                None
            }
        })
        .collect();
    if episodes.is_empty() {
        return Err(ImproveError::NoEpisodes {
            refused: refused.len(),
        });
    }
    let n = labels.len();
    let a = DVector::from_column_slice(&policy.file.a);
    let gain_old = policy.gain().clone();
    let goal = policy.goal_outputs();
    let tau = (0..n).find(|&i| policy.is_tau(i));
    let features = policy.file.features;
    let phi_of = |c: &HandoverContext| -> Result<DVector<f64>, ImproveError> {
        let v = c
            .vector()
            .map_err(|e| ImproveError::Config(format!("context: {e}")))?;
        Ok(features.phi(&v))
    };
    let points: Vec<Point> = episodes
        .iter()
        .map(|e| {
            let (inside, shift) = match &policy.file.domain {
                Some(d) => {
                    let i = d.inside(&e.context);
                    (i.context, i.shift)
                }
                None => (e.context, Vector2::zeros()),
            };
            let mut s = DVector::zeros(n);
            s[goal[0]] = shift.x;
            s[goal[1]] = shift.y;
            let omega = DVector::from_column_slice(&e.omega) - &a - &s;
            Ok(Point {
                context: e.context,
                shift: s,
                phi: phi_of(&inside)?,
                omega,
                reward: e.reward(&cfg.weights),
            })
        })
        .collect::<Result<_, ImproveError>>()?;
    // 2. the reward model, on offsets from the old mean
    let fit_points: Vec<(DVector<f64>, DVector<f64>, f64)> = points
        .iter()
        .map(|p| (p.phi.clone(), &p.omega - &gain_old * &p.phi, p.reward))
        .collect();
    let (model, r2) = RewardModel::fit(goal, tau, &fit_points, cfg.ridge, cfg.locality);
    // the rehearsal terms that keep a motion smooth and within the limits; not the
    // position, shape and duration terms, which pull toward rehearsal's own targets (where
    // the episodes now say the receiver wants it)
    let rehearsal_weights = RewardWeights {
        position: 0.0,
        shape: 0.0,
        duration: 0.0,
        ..trainer.config.rewards
    };
    let absolute = |p: &Point, w: &DVector<f64>| w + &a + &p.shift;
    // tau stays where it was unless a measured term says otherwise
    let tau_anchor = |delta: &DVector<f64>| {
        tau.map_or(0.0, |t| {
            cfg.tau_anchor * (delta[t] / TAU_ANCHOR_UNIT).powi(2)
        })
    };
    // 3. artificial roll-outs from the policy with its Sigma floored
    let mut sigma = policy
        .sigma()
        .unwrap_or_else(|| DMatrix::identity(n, n) * 1e-6);
    // The model is fitted where the episodes explored: the artificial draws stay within
    // about that spread (1.5 times it, between 1 cm and sample_goal_std), so a model fitted
    // to a narrow exploration is not extrapolated far.
    let spread = |i: usize| {
        let d: Vec<f64> = fit_points.iter().map(|(_, delta, _)| delta[i]).collect();
        let m = d.iter().sum::<f64>() / d.len() as f64;
        (d.iter().map(|v| (v - m).powi(2)).sum::<f64>() / d.len() as f64).sqrt()
    };
    for i in 0..n {
        let floor = if goal.contains(&i) {
            (SAMPLE_SPREAD * spread(i)).clamp(
                MIN_SAMPLE_GOAL_STD.min(cfg.sample_goal_std),
                cfg.sample_goal_std,
            )
        } else if Some(i) == tau {
            cfg.sample_tau_std
        } else {
            0.0
        };
        sigma[(i, i)] = sigma[(i, i)].max(floor * floor);
    }
    let behaviour = GaussianPolicy::new(gain_old.clone(), sigma).map_err(TrainError::from)?;
    let mut rng = Rng::new(cfg.seed);
    let mut jobs: Vec<(usize, DVector<f64>)> = Vec::new();
    // The episodes' distinct contexts (the first episode of each), as many as `contexts`
    // (drawn when there are more), and the roll-out budget spread over them: C-REPS weighs
    // the draws of one context against each other, so more draws per context give it a
    // steadier step than more contexts with few draws each.
    let mut distinct: Vec<usize> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        if !distinct.iter().any(|&j| points[j].context == p.context) {
            distinct.push(i);
        }
    }
    while distinct.len() > cfg.contexts {
        let k = (rng.next_u64() % distinct.len() as u64) as usize;
        distinct.swap_remove(k);
    }
    let per_context = (cfg.contexts * cfg.per_context / distinct.len()).max(cfg.per_context);
    for &k in &distinct {
        for _ in 0..per_context {
            jobs.push((k, behaviour.sample(&points[k].phi, &mut rng)));
        }
    }
    let rehearse: Vec<(HandoverContext, DVector<f64>)> = jobs
        .iter()
        .map(|(k, w)| (points[*k].context, absolute(&points[*k], w)))
        .collect();
    let evaluations = trainer.evaluate_all(&rehearse);
    let mut samples = Vec::with_capacity(jobs.len());
    for ((k, w), ev) in jobs.iter().zip(evaluations) {
        let ev = ev?;
        let p = &points[*k];
        let delta = w - &gain_old * &p.phi;
        let measured = model.predict(&p.phi, &delta);
        samples.push(Sample {
            phi: p.phi.clone(),
            omega: w.clone(),
            reward: measured + rehearsal_weights.total(&ev.terms) - tau_anchor(&delta),
        });
    }
    // 4. the KL-bounded update, the structure of A kept, then the bound on the point
    let mask: Vec<Vec<bool>> = (0..n)
        .map(|i| {
            (0..gain_old.ncols())
                .map(|j| gain_old[(i, j)] != 0.0)
                .collect()
        })
        .collect();
    let mut learner = Creps::new(
        CrepsConfig {
            epsilon: cfg.epsilon,
            reuse_iterations: 0,
            ..trainer.config.creps.clone()
        },
        behaviour,
    )
    .map_err(TrainError::from)?
    .with_mask(mask)
    .map_err(TrainError::from)?;
    let info = learner.update(samples).map_err(TrainError::from)?;
    let updated = learner.policy().clone();
    let change = &updated.gain - &gain_old;
    let moved = |scale: f64, p: &Point| -> f64 {
        let d = &change * &p.phi * scale;
        goal.iter().map(|&i| d[i] * d[i]).sum::<f64>().sqrt()
    };
    // Each context may move by the bound, less where its episodes are few: by
    // `bound · min(1, n / FULL_EVIDENCE)` with `n` the episodes of its group (posture,
    // 10 cm cell), so three hand-overs cannot carry the point as far as thirty.
    let cells = group_sizes(&points);
    let allowed = |i: usize| cfg.bound * (cells[i] as f64 / FULL_EVIDENCE).min(1.0);
    let largest = points.iter().map(|p| moved(1.0, p)).fold(0.0, f64::max);
    let bound_scale = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let m = moved(1.0, p);
            if m > allowed(i) {
                allowed(i) / m
            } else {
                1.0
            }
        })
        .fold(1.0, f64::min);
    let gain_new = &gain_old + &change * bound_scale;
    // the new file
    let mut file = policy.file.clone();
    file.a_matrix = (0..n)
        .map(|i| gain_new.row(i).iter().copied().collect())
        .collect();
    file.sigma = Some(
        (0..n)
            .map(|i| updated.sigma.row(i).iter().copied().collect())
            .collect(),
    );
    file.parent = Some(version.clone());
    file.ancestors.push(version.clone());
    file.version = None;
    let new_version = content_version(&file);
    file.version = Some(new_version.clone());
    let mut prov = serde_yaml::Mapping::new();
    let put = |m: &mut serde_yaml::Mapping, k: &str, v: serde_yaml::Value| {
        m.insert(serde_yaml::Value::String(k.into()), v);
    };
    put(&mut prov, "improved_from", version.clone().into());
    put(&mut prov, "episodes", (episodes.len() as u64).into());
    put(&mut prov, "artificial_rollouts", (jobs.len() as u64).into());
    put(&mut prov, "kl", info.kl.into());
    put(&mut prov, "bound_m", cfg.bound.into());
    put(&mut prov, "bound_scale", bound_scale.into());
    if let Some(old) = &policy.file.provenance {
        put(&mut prov, "parent_provenance", old.clone());
    }
    file.provenance = Some(serde_yaml::Value::Mapping(prov));
    // the report, per context group
    let groups = group(&points);
    let means: Vec<(HandoverContext, DVector<f64>, DVector<f64>)> = groups
        .iter()
        .map(|(_, members)| {
            let p = &points[members[0]];
            (
                p.context,
                absolute(p, &(&gain_old * &p.phi)),
                absolute(p, &(&gain_new * &p.phi)),
            )
        })
        .collect();
    let mean_jobs: Vec<(HandoverContext, DVector<f64>)> = means
        .iter()
        .flat_map(|(c, before, after)| [(*c, before.clone()), (*c, after.clone())])
        .collect();
    let mean_evals = trainer.evaluate_all(&mean_jobs);
    let mut contexts = Vec::new();
    for (gi, (key, members)) in groups.iter().enumerate() {
        let p = &points[members[0]];
        let (_, before, after) = &means[gi];
        let score = |w: &DVector<f64>, ev: &Result<super::training::Evaluation, TrainError>| {
            let reh = ev
                .as_ref()
                .map_or(f64::NAN, |e| rehearsal_weights.total(&e.terms));
            let delta = w - &a - &p.shift - &gain_old * &p.phi;
            model.predict(&p.phi, &delta) + reh - tau_anchor(&delta)
        };
        let pt = |w: &DVector<f64>| [w[goal[0]], w[goal[1]], w[goal[2]]];
        let (pb, pa) = (pt(before), pt(after));
        let moved_m =
            ((pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2) + (pa[2] - pb[2]).powi(2)).sqrt();
        contexts.push(ContextReport {
            posture: key.0.clone(),
            receiver: [key.1, key.2],
            episodes: members.len(),
            mean_measured_reward: members.iter().map(|&i| points[i].reward).sum::<f64>()
                / members.len() as f64,
            predicted_before: score(before, &mean_evals[2 * gi]),
            predicted_after: score(after, &mean_evals[2 * gi + 1]),
            point_before: pb,
            point_after: pa,
            point_moved_m: moved_m,
            tau_moved_s: tau.map_or(0.0, |t| after[t] - before[t]),
        });
    }
    let report = ImproveReport {
        parent_version: version,
        version: new_version,
        episodes_used: episodes.len(),
        refused,
        artificial_rollouts: jobs.len(),
        model_r2: r2,
        kl: info.kl,
        eta: info.eta,
        bound_m: cfg.bound,
        bound_scale,
        largest_point_move_m: largest * bound_scale,
        contexts,
    };
    Ok((file, report))
}

/// The episodes a context group needs for an update to move its point by the whole bound.
const FULL_EVIDENCE: f64 = 10.0;

/// The size of each point's group (posture, 10 cm cell of the receiver position).
fn group_sizes(points: &[Point]) -> Vec<usize> {
    let key = |p: &Point| {
        let cell = |v: f64| (v * 10.0).round() as i64;
        (
            p.context.posture.name(),
            cell(p.context.receiver.x),
            cell(p.context.receiver.y),
        )
    };
    let mut counts = std::collections::HashMap::new();
    for p in points {
        *counts.entry(key(p)).or_insert(0usize) += 1;
    }
    points.iter().map(|p| counts[&key(p)]).collect()
}

/// Episodes grouped by posture and receiver position (10 cm cells), largest groups first
/// (at most 20).
fn group(points: &[Point]) -> Vec<((String, f64, f64), Vec<usize>)> {
    let mut groups: Vec<((String, f64, f64), Vec<usize>)> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let cell = |v: f64| (v * 10.0).round() / 10.0;
        let key = (
            p.context.posture.name().to_string(),
            cell(p.context.receiver.x),
            cell(p.context.receiver.y),
        );
        match groups.iter_mut().find(|g| g.0 == key) {
            Some(g) => g.1.push(i),
            None => groups.push((key, vec![i])),
        }
    }
    groups.sort_by_key(|g| std::cmp::Reverse(g.1.len()));
    groups.truncate(20);
    groups
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use hsr_handover_msgs::hsr_handover_msgs::ExecuteHandoverResult as R;
    use nalgebra::Vector3;

    use super::*;
    use crate::perception::posture::Posture;

    fn root() -> &'static Path {
        Path::new(env!("CARGO_MANIFEST_DIR"))
    }

    fn shipped() -> LinearPolicy {
        LinearPolicy::load(&root().join("params/models/handover_policy.yaml")).unwrap()
    }

    fn trainer() -> Trainer {
        let dmp = crate::skill::dmp::CartesianDmp::load_yaml(
            root().join("params/models/handover_dmp.yaml"),
        )
        .unwrap()
        .0
        .position()
        .clone();
        Trainer::new(super::super::training::tests::config(), dmp).unwrap()
    }

    fn context(posture: Posture) -> HandoverContext {
        HandoverContext {
            posture,
            receiver: Vector2::new(1.0, 0.078),
            fragility: 0.0,
            counter: false,
            body: Default::default(),
        }
    }

    /// `per` explored hand-overs per posture at the training receiver, to receivers who
    /// like the object at the policy's point plus `offset`.
    fn episodes(
        policy: &LinearPolicy,
        per: usize,
        offset: Vector3<f64>,
        outcome: impl Fn(f64) -> (u8, f64, Option<u8>),
    ) -> Vec<HandoverEpisode> {
        let contexts: Vec<HandoverContext> = Posture::KNOWN.iter().map(|p| context(*p)).collect();
        let mut e =
            crate::learning::episodes::synthetic(policy, &contexts, 3 * per, offset, 3, outcome);
        // grouped by posture, as the tests pick them
        e.sort_by_key(|e| e.context.posture);
        for (k, e) in e.iter_mut().enumerate() {
            e.goal_id = format!("{}-{k}", Posture::from_msg(e.context.posture).unwrap());
        }
        e
    }

    fn fitts(d: f64) -> (u8, f64, Option<u8>) {
        (R::HANDED_OVER, 0.3 + 4.0 * d, None)
    }

    /// How far the new policy's mean point is from the old one's at each posture (m).
    fn moves(old: &LinearPolicy, file: PolicyFile) -> Vec<f64> {
        let mut file = file;
        file.dmp = old.dmp_path.clone();
        let new = LinearPolicy::from_file(file, root()).unwrap();
        Posture::KNOWN
            .iter()
            .map(|p| {
                let c = context(*p);
                (new.motion(&c).unwrap().goal - old.motion(&c).unwrap().goal).norm()
            })
            .collect()
    }

    #[test]
    fn an_update_moves_the_point_toward_where_receivers_reached_faster() {
        let policy = shipped();
        let offset = Vector3::new(0.05, 0.0, 0.1);
        let records = episodes(&policy, 30, offset, fitts);
        let (file, report) = improve(
            &policy,
            &trainer(),
            &records,
            vec![],
            &ImproveConfig::default(),
        )
        .unwrap();
        assert_eq!(report.parent_version, policy.version());
        assert_ne!(report.version, policy.version());
        assert_eq!(file.parent.as_deref(), Some(policy.version().as_str()));
        assert_eq!(file.ancestors.last(), Some(&policy.version()));
        assert_eq!(report.episodes_used, 90);
        assert!(report.refused.is_empty());
        assert!(report.largest_point_move_m <= report.bound_m + 1e-9);
        let mut file = file;
        file.dmp = policy.dmp_path.clone();
        let new = LinearPolicy::from_file(file, root()).unwrap();
        for p in Posture::KNOWN {
            let c = context(p);
            let preferred = policy.motion(&c).unwrap().goal + offset;
            let before = (policy.motion(&c).unwrap().goal - preferred).norm();
            let after = (new.motion(&c).unwrap().goal - preferred).norm();
            assert!(
                after < before - 0.02,
                "{p}: {before:.3} m -> {after:.3} m from the preferred point"
            );
            let r = report
                .contexts
                .iter()
                .find(|r| r.posture == p.name())
                .unwrap();
            assert!(r.predicted_after > r.predicted_before, "{r:?}");
        }
    }

    #[test]
    fn an_adversarial_batch_moves_the_point_by_no_more_than_the_bound() {
        let policy = shipped();
        let cfg = ImproveConfig {
            bound: 0.03,
            ..ImproveConfig::default()
        };
        // nobody took anything
        let not_taken = episodes(&policy, 30, Vector3::zeros(), |_| {
            (R::NOT_TAKEN, f64::NAN, None)
        });
        // ratings inverted: the nearer the point, the worse the rating, and the reach times
        // say the opposite of where the receiver is
        let inverted = episodes(&policy, 30, Vector3::new(0.0, 0.0, 0.1), |d| {
            (
                R::HANDED_OVER,
                3.0 - 8.0 * d,
                Some(if d < 0.1 { 1 } else { 5 }),
            )
        });
        for (name, batch) in [("not taken", not_taken), ("inverted", inverted)] {
            let (file, report) = improve(&policy, &trainer(), &batch, vec![], &cfg).unwrap();
            let m = moves(&policy, file);
            println!(
                "{name}: moved {m:?}, report {:.4}",
                report.largest_point_move_m
            );
            assert!(m.iter().all(|d| *d <= 0.03 + 1e-6), "{name}: {m:?}");
            assert!(report.largest_point_move_m <= 0.03 + 1e-9);
        }
    }

    #[test]
    fn a_few_episodes_move_the_point_a_little() {
        let policy = shipped();
        let mut records = episodes(&policy, 3, Vector3::new(0.0, 0.0, 0.1), fitts);
        records.retain(|e| e.goal_id.starts_with("standing"));
        let (file, report) = improve(
            &policy,
            &trainer(),
            &records,
            vec![],
            &ImproveConfig::default(),
        )
        .unwrap();
        let limit = 0.05 * 3.0 / FULL_EVIDENCE;
        assert!(report.largest_point_move_m <= limit + 1e-9, "{report:?}");
        assert!(moves(&policy, file).iter().all(|d| *d <= limit + 1e-6));
    }

    #[test]
    fn episodes_of_another_policy_are_refused_by_name_and_nothing_is_made_of_none() {
        let policy = shipped();
        let mut records = episodes(&policy, 12, Vector3::new(0.0, 0.0, 0.1), fitts);
        records[0].policy_version = "0123456789ab".into();
        records[1].outcome = R::CANCELED;
        let (_, report) = improve(
            &policy,
            &trainer(),
            &records,
            vec![],
            &ImproveConfig::default(),
        )
        .unwrap();
        assert_eq!(report.episodes_used, records.len() - 2);
        assert!(report
            .refused
            .iter()
            .any(|r| r.what.contains(&records[0].goal_id) && r.why.contains("importance weight")));
        assert!(report.refused.iter().any(|r| r.why.contains("CANCELED")));
        for e in &mut records {
            e.policy_version = "0123456789ab".into();
        }
        match improve(
            &policy,
            &trainer(),
            &records,
            vec![],
            &ImproveConfig::default(),
        ) {
            Err(ImproveError::NoEpisodes { refused }) => assert_eq!(refused, records.len()),
            other => panic!("{:?}", other.map(|r| r.1)),
        }
    }
}
