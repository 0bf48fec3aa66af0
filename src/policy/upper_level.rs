//! The upper-level hand-over policy: context `c` → DMP meta-parameters `omega`.
//!
//! `omega = a + A phi(c)` (the mean of the linear-Gaussian policy `N(a + A phi(c), Sigma)`
//! that C-REPS trains; at run time the mean is used). The policy file names the feature map
//! and what each entry of `omega` means, so one file format serves a hand-set policy and a
//! trained one:
//!
//! ```yaml
//! frame: base_footprint
//! features: posture_affine      # phi(c) = [standing, sitting, lying, receiver_x, receiver_y, fragility, counter]
//! outputs: [goal_x, goal_y, goal_z, tau]
//! a: [0, 0, 0, 0]
//! A: [[...7 numbers...], ...]   # one row per output
//! dmp: handover_dmp.yaml        # the demonstrated motion (relative to this file)
//! ```
//! Output names: `goal_x|y|z` (m, in `frame`), `tau` (s), `dw_<x|y|z>_<i>` (offset
//! added to the DMP's shape weight `i` of that dimension) and `dw_<x|y|z>_<i>-<j>` (the
//! same offset added to weights `i..=j`: a broad change of the shape, e.g. a lift).

use std::path::{Path, PathBuf};

use nalgebra::{DMatrix, DVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::{
    perception::anthropometry::{anchor_head, ANCHOR_STATURE},
    perception::posture::Posture,
    policy::context::{
        Body, ContextError, HandoverContext, CONTEXT_DIM, CONTEXT_LABELS, HEAD_HEIGHT,
        NUM_POSTURES, STATURE, THESIS_DIM,
    },
    policy::domain::{Domain, MIN_GOAL_X},
    skill::dmp::PositionDmp,
};

/// Feature maps `phi(c)`. The thesis' maps use the first [`THESIS_DIM`] entries of `c`
/// (posture, position, fragility, counter); `posture_body` adds the receiver's body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FeatureMap {
    /// `[standing, sitting, lying]`.
    PostureOnehot,
    /// `[standing, sitting, lying, receiver_x, receiver_y, fragility, counter]`, the thesis'
    /// context itself (the one-hot part already acts as a per-posture constant).
    PostureAffine,
    /// `[1, c...]` over the thesis' context.
    Affine,
    /// `[1, c..., upper triangle of c c^T]` over the thesis' continuous entries, plus one-hot.
    Quadratic,
    /// The thesis' context followed by `onehot * receiver_x, onehot * receiver_y, onehot *
    /// fragility, onehot * counter` (19): shared and per-posture slopes, so that e.g. the
    /// counter can change the lying motion without changing the standing one. Meant with a
    /// structure (`depends_on` in the training config) that picks the ones each output uses.
    PostureInteraction,
    /// `posture_affine` followed by `onehot * (stature - 1.7)` and `onehot * (head_height -
    /// the anchor adult's)` (13): the body, completed where not perceived
    /// (`anthropometry::Body::resolve`), as per-posture deviations from the thesis' 1.7 m
    /// adult, so an unknown body is planned for as that adult.
    PostureBody,
}

/// Body entries of [`FeatureMap::PostureBody`], after the thesis' context.
const BODY_LABELS: &[&str] = CONTEXT_LABELS.split_at(STATURE).1;

impl FeatureMap {
    pub fn dim(self) -> usize {
        const T: usize = THESIS_DIM;
        match self {
            FeatureMap::PostureOnehot => NUM_POSTURES,
            FeatureMap::PostureAffine => T,
            FeatureMap::Affine => T + 1,
            // products of the continuous entries, i <= j
            FeatureMap::Quadratic => {
                let n = T - NUM_POSTURES;
                T + 1 + n * (n + 1) / 2
            }
            FeatureMap::PostureInteraction => T + NUM_POSTURES * (T - NUM_POSTURES),
            FeatureMap::PostureBody => T + NUM_POSTURES * BODY_LABELS.len(),
        }
    }

    /// Name of feature `f`: its context label (`standing`, …, `counter`), or
    /// `<posture>*<label>` for a per-posture copy; `None` for the maps with a constant or
    /// product features (affine, quadratic) and out of range.
    pub fn feature_label(self, f: usize) -> Option<String> {
        if f >= self.dim() {
            return None;
        }
        let per_posture = |f: usize, labels: &[&str]| {
            let k = (f - THESIS_DIM) / NUM_POSTURES;
            let h = (f - THESIS_DIM) % NUM_POSTURES;
            Some(format!("{}*{}", CONTEXT_LABELS[h], labels[k]))
        };
        match self {
            FeatureMap::PostureOnehot | FeatureMap::PostureAffine => {
                Some(CONTEXT_LABELS[f].to_string())
            }
            FeatureMap::PostureInteraction | FeatureMap::PostureBody if f < THESIS_DIM => {
                Some(CONTEXT_LABELS[f].to_string())
            }
            FeatureMap::PostureInteraction => {
                per_posture(f, &CONTEXT_LABELS[NUM_POSTURES..THESIS_DIM])
            }
            FeatureMap::PostureBody => per_posture(f, BODY_LABELS),
            FeatureMap::Affine | FeatureMap::Quadratic => None,
        }
    }

    /// `phi(c)` for a context vector.
    pub fn phi(self, c: &[f64; CONTEXT_DIM]) -> DVector<f64> {
        let t = &c[..THESIS_DIM];
        match self {
            FeatureMap::PostureOnehot => DVector::from_column_slice(&c[..NUM_POSTURES]),
            FeatureMap::PostureAffine => DVector::from_column_slice(t),
            FeatureMap::Affine => {
                let mut v = DVector::zeros(THESIS_DIM + 1);
                v[0] = 1.0;
                v.rows_mut(1, THESIS_DIM).copy_from_slice(t);
                v
            }
            FeatureMap::Quadratic => {
                let mut v = Vec::with_capacity(self.dim());
                v.push(1.0);
                v.extend_from_slice(t);
                let cont = &t[NUM_POSTURES..];
                for i in 0..cont.len() {
                    for j in i..cont.len() {
                        v.push(cont[i] * cont[j]);
                    }
                }
                DVector::from_vec(v)
            }
            FeatureMap::PostureInteraction => {
                let mut v = Vec::with_capacity(self.dim());
                v.extend_from_slice(t);
                for k in NUM_POSTURES..THESIS_DIM {
                    v.extend(t[..NUM_POSTURES].iter().map(|h| h * t[k]));
                }
                DVector::from_vec(v)
            }
            FeatureMap::PostureBody => {
                let mut v = Vec::with_capacity(self.dim());
                v.extend_from_slice(t);
                let posture = (0..NUM_POSTURES)
                    .find(|i| c[*i] == 1.0)
                    .map(|i| Posture::KNOWN[i])
                    .unwrap_or(Posture::Unknown);
                let known = |i: usize| Some(c[i]).filter(|v| v.is_finite());
                let body = Body {
                    stature: known(STATURE),
                    head_height: known(HEAD_HEIGHT),
                }
                .resolve(posture);
                let ds = body.stature - ANCHOR_STATURE;
                let dh = body.head_height - anchor_head(posture, ANCHOR_STATURE);
                for d in [ds, dh] {
                    v.extend(t[..NUM_POSTURES].iter().map(|h| h * d));
                }
                DVector::from_vec(v)
            }
        }
    }
}

/// What a policy file can say wrong, or a context it cannot serve.
#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    #[error("cannot read policy {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("policy {path} is not valid: {source}")]
    Parse {
        path: String,
        source: serde_yaml::Error,
    },
    #[error("policy is inconsistent: {0}")]
    Invalid(String),
    #[error("context cannot be planned for: {0}")]
    Context(#[from] ContextError),
    #[error("policy output {name} = {value} is out of range: {reason}")]
    Output {
        name: String,
        value: f64,
        reason: String,
    },
    /// A context outside the training domain for which the policy's answer would be no
    /// hand-over point at all (behind the robot).
    #[error("the receiver at ({x:.2}, {y:.2}) m is outside what the policy was trained on ({domain}): {reason}")]
    OutsideDomain {
        x: f64,
        y: f64,
        domain: String,
        reason: String,
    },
}

/// On-disk form of a linear policy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyFile {
    /// Frame of the goal outputs.
    pub frame: String,
    pub features: FeatureMap,
    pub outputs: Vec<String>,
    pub a: Vec<f64>,
    #[serde(rename = "A")]
    pub a_matrix: Vec<Vec<f64>>,
    /// Exploration covariance (row-major, outputs x outputs), if trained.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma: Option<Vec<Vec<f64>>>,
    /// The DMP file this policy parameterises, relative to the policy file.
    pub dmp: PathBuf,
    /// Its version: a content hash of its parameters (see [`LinearPolicy::version`]), written
    /// by `handover train` and `handover improve`; a file without one gets it computed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub version: Option<String>,
    /// The version of the policy it was improved from (`handover improve`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parent: Option<String>,
    /// Every version it descends from, oldest first (its parent last): episodes of these
    /// teach its reward model too.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub ancestors: Vec<String>,
    /// The contexts it was trained on (see [`domain`](super::domain)); a file without one is
    /// used as it is everywhere.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub domain: Option<Domain>,
    /// Free-form provenance (how it was made, roll-outs, seed...).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<serde_yaml::Value>,
}

/// The smallest time constant a plan may have (s); below it the DMP is refused.
pub const MIN_TAU: f64 = 0.05;

/// `omega` moved onto the parameter domain of the motion: a `tau` at or below [`MIN_TAU`]
/// becomes `2 MIN_TAU` (every other output has no bound). For exploration draws in training,
/// which a Gaussian can put anywhere; a plan's own `omega` is checked, never projected.
pub fn project_to_domain(names: &[String], omega: &[f64]) -> Vec<f64> {
    names
        .iter()
        .zip(omega)
        .map(|(n, &v)| match parse_output(n) {
            Some(Output::Tau) if v <= MIN_TAU => 2.0 * MIN_TAU,
            _ => v,
        })
        .collect()
}

/// One output of `omega`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Output {
    Goal(usize),
    Tau,
    WeightOffset {
        dim: usize,
        first: usize,
        last: usize,
    },
}

fn parse_output(name: &str) -> Option<Output> {
    let dim = |s: &str| match s {
        "x" => Some(0),
        "y" => Some(1),
        "z" => Some(2),
        _ => None,
    };
    if let Some(d) = name.strip_prefix("goal_") {
        return dim(d).map(Output::Goal);
    }
    if name == "tau" {
        return Some(Output::Tau);
    }
    let rest = name.strip_prefix("dw_")?;
    let (d, i) = rest.split_once('_')?;
    let (first, last) = match i.split_once('-') {
        Some((a, b)) => (a.parse().ok()?, b.parse().ok()?),
        None => {
            let k = i.parse().ok()?;
            (k, k)
        }
    };
    if first > last {
        return None;
    }
    Some(Output::WeightOffset {
        dim: dim(d)?,
        first,
        last,
    })
}

/// The DMP meta-parameters for one context.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionParams {
    /// Hand-over position (m, in the policy frame).
    pub goal: Vector3<f64>,
    /// DMP time constant (s).
    pub tau: Option<f64>,
    /// Offsets to the DMP shape weights `(dim, basis, offset)`.
    pub weight_offsets: Vec<(usize, usize, f64)>,
}

/// A loaded, validated linear policy.
#[derive(Debug, Clone)]
pub struct LinearPolicy {
    pub file: PolicyFile,
    /// Absolute path of the DMP file.
    pub dmp_path: PathBuf,
    outputs: Vec<Output>,
    a: DVector<f64>,
    a_matrix: DMatrix<f64>,
}

impl LinearPolicy {
    pub fn load(path: &Path) -> Result<LinearPolicy, PolicyError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| PolicyError::Read {
            path: p.clone(),
            source,
        })?;
        let file: PolicyFile =
            serde_yaml::from_str(&text).map_err(|source| PolicyError::Parse { path: p, source })?;
        let base = path.parent().unwrap_or(Path::new("."));
        LinearPolicy::from_file(file, base)
    }

    /// Validates a policy; `base_dir` resolves the relative DMP path.
    pub fn from_file(file: PolicyFile, base_dir: &Path) -> Result<LinearPolicy, PolicyError> {
        let n = file.outputs.len();
        let m = file.features.dim();
        let outputs = file
            .outputs
            .iter()
            .map(|o| {
                parse_output(o).ok_or_else(|| {
                    PolicyError::Invalid(format!(
                        "unknown output {o:?} (goal_x|y|z, tau, dw_<x|y|z>_<i>)"
                    ))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        for d in 0..3 {
            if !outputs.contains(&Output::Goal(d)) {
                return Err(PolicyError::Invalid(format!(
                    "outputs lack goal_{}",
                    ["x", "y", "z"][d]
                )));
            }
        }
        if file.a.len() != n {
            return Err(PolicyError::Invalid(format!(
                "a has {} entries for {n} outputs",
                file.a.len()
            )));
        }
        if file.a_matrix.len() != n || file.a_matrix.iter().any(|r| r.len() != m) {
            return Err(PolicyError::Invalid(format!(
                "A must be {n} x {m} ({:?} features)",
                file.features
            )));
        }
        if let Some(d) = &file.domain {
            d.validate().map_err(PolicyError::Invalid)?;
        }
        if let Some(sigma) = &file.sigma {
            if sigma.len() != n || sigma.iter().any(|r| r.len() != n) {
                return Err(PolicyError::Invalid(format!("sigma must be {n} x {n}")));
            }
            if sigma.iter().flatten().any(|v| !v.is_finite()) {
                return Err(PolicyError::Invalid(
                    "sigma contains NaN or infinity".into(),
                ));
            }
        }
        let flat: Vec<f64> = file.a_matrix.iter().flatten().copied().collect();
        if file.a.iter().chain(flat.iter()).any(|v| !v.is_finite()) {
            return Err(PolicyError::Invalid(
                "a or A contains NaN or infinity".into(),
            ));
        }
        let a = DVector::from_column_slice(&file.a);
        let a_matrix = DMatrix::from_row_slice(n, m, &flat);
        let dmp_path = if file.dmp.is_absolute() {
            file.dmp.clone()
        } else {
            base_dir.join(&file.dmp)
        };
        Ok(LinearPolicy {
            file,
            dmp_path,
            outputs,
            a,
            a_matrix,
        })
    }

    /// The DMP for a context: the demonstrated motion `dmp` with the policy's goal, tau and
    /// weight offsets applied (its start stays the nominal one; the executor moves it to
    /// the measured hand).
    pub fn dmp_for(
        &self,
        dmp: &PositionDmp,
        ctx: &HandoverContext,
    ) -> Result<PositionDmp, PolicyError> {
        apply_motion(dmp, &self.motion(ctx)?)
    }

    /// `a + A phi(c)` for a context vector.
    pub fn omega(&self, c: &[f64; CONTEXT_DIM]) -> DVector<f64> {
        &self.a + &self.a_matrix * self.file.features.phi(c)
    }

    /// The mean motion parameters for a context. Unknown postures and bad outputs are errors.
    /// Outside the training domain the policy is evaluated at the nearest trained context
    /// and the hand-over point moves with the receiver ([`domain`](super::domain)); a point
    /// that would lie behind the robot is refused.
    pub fn motion(&self, ctx: &HandoverContext) -> Result<MotionParams, PolicyError> {
        let omega = self.mean_omega(ctx)?;
        self.motion_of(ctx, omega.as_slice())
    }

    /// The policy's mean `omega` for a context (see [`LinearPolicy::motion`]), in the order
    /// of [`PolicyFile::outputs`].
    pub fn mean_omega(&self, ctx: &HandoverContext) -> Result<DVector<f64>, PolicyError> {
        ctx.validate()?;
        let Some(domain) = &self.file.domain else {
            return Ok(self.omega(&ctx.vector()?));
        };
        let inside = domain.inside(ctx);
        let mut omega = self.omega(&inside.context.vector()?);
        for (o, v) in self.outputs.iter().zip(omega.iter_mut()) {
            match o {
                Output::Goal(0) => *v += inside.shift.x,
                Output::Goal(1) => *v += inside.shift.y,
                _ => {}
            }
        }
        Ok(omega)
    }

    /// The motion parameters of `omega` (outputs order) for `ctx`: a hand-over point behind
    /// the robot is refused, naming the receiver.
    pub fn motion_of(
        &self,
        ctx: &HandoverContext,
        omega: &[f64],
    ) -> Result<MotionParams, PolicyError> {
        let m = motion_from(&self.outputs, &self.file.outputs, omega)?;
        if m.goal.x < MIN_GOAL_X {
            let domain = self
                .file
                .domain
                .as_ref()
                .map_or_else(|| "no domain recorded".to_string(), |d| d.describe());
            return Err(PolicyError::OutsideDomain {
                x: ctx.receiver.x,
                y: ctx.receiver.y,
                domain,
                reason: format!(
                    "the hand-over point would be at x = {:.2} m, not in front of the robot (at least {MIN_GOAL_X} m): no hand-over is planned",
                    m.goal.x
                ),
            });
        }
        Ok(m)
    }

    /// `A` (outputs x features).
    pub fn gain(&self) -> &DMatrix<f64> {
        &self.a_matrix
    }

    /// The version: the file's, or the content hash of its parameters.
    pub fn version(&self) -> String {
        self.file
            .version
            .clone()
            .unwrap_or_else(|| content_version(&self.file))
    }

    /// The exploration covariance `Sigma`, if the file has one.
    pub fn sigma(&self) -> Option<DMatrix<f64>> {
        let s = self.file.sigma.as_ref()?;
        let n = s.len();
        Some(DMatrix::from_row_slice(
            n,
            n,
            &s.iter().flatten().copied().collect::<Vec<_>>(),
        ))
    }

    /// The output index of each goal coordinate (x, y, z).
    pub fn goal_outputs(&self) -> [usize; 3] {
        let at = |d| {
            self.outputs
                .iter()
                .position(|o| *o == Output::Goal(d))
                .expect("from_file checked the goal outputs")
        };
        [at(0), at(1), at(2)]
    }

    /// Whether output `i` is `tau`.
    pub fn is_tau(&self, i: usize) -> bool {
        self.outputs.get(i) == Some(&Output::Tau)
    }

    /// Whether `ctx` lies outside the training domain (it is then served as
    /// [`LinearPolicy::motion`] says).
    pub fn extrapolates(&self, ctx: &HandoverContext) -> bool {
        self.file
            .domain
            .as_ref()
            .is_some_and(|d| d.inside(ctx).shift != nalgebra::Vector2::zeros())
    }

    /// The plan for a context (what `handover plan` prints and the policy node publishes).
    pub fn plan(&self, dmp: &PositionDmp, ctx: &HandoverContext) -> Result<Plan, PolicyError> {
        self.plan_explored(dmp, ctx, &[])
    }

    /// [`LinearPolicy::plan`] with `exploration` added to the mean `omega` (outputs order;
    /// empty: the mean), as `Exploration::draw` (`exploration.rs`)
    /// makes it.
    pub fn plan_explored(
        &self,
        dmp: &PositionDmp,
        ctx: &HandoverContext,
        exploration: &[f64],
    ) -> Result<Plan, PolicyError> {
        let mut omega = self.mean_omega(ctx)?;
        if !exploration.is_empty() {
            if exploration.len() != omega.len() || exploration.iter().any(|v| !v.is_finite()) {
                return Err(PolicyError::Invalid(format!(
                    "an exploration draw needs {} finite entries, got {}",
                    omega.len(),
                    exploration.len()
                )));
            }
            omega += DVector::from_column_slice(exploration);
        }
        let motion = self.motion_of(ctx, omega.as_slice())?;
        let dmp = apply_motion(dmp, &motion)?;
        let evaluated_at = self
            .file
            .domain
            .as_ref()
            .map(|d| d.inside(ctx).context.receiver)
            .filter(|r| *r != ctx.receiver);
        Ok(Plan {
            context: *ctx,
            motion,
            dmp,
            evaluated_at,
            omega: omega.as_slice().to_vec(),
            exploration: exploration.to_vec(),
        })
    }
}

/// A planned hand-over: the context, the policy's motion parameters and the DMP they give.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub context: HandoverContext,
    pub motion: MotionParams,
    pub dmp: PositionDmp,
    /// Outside the training domain: the trained receiver position the policy was evaluated
    /// at (the hand-over point then moved with the receiver).
    pub evaluated_at: Option<nalgebra::Vector2<f64>>,
    /// The meta-parameters (the policy's outputs order) and the exploration draw in them
    /// (empty: the mean).
    pub omega: Vec<f64>,
    pub exploration: Vec<f64>,
}

impl Plan {
    /// The plan message (the DMP, the context it was made for, the policy's version and
    /// `omega` with the draw in it), stamped and framed by `header`.
    pub fn to_msg(
        &self,
        policy: &LinearPolicy,
        context: hsr_handover_msgs::hsr_handover_msgs::ReceiverContext,
        header: hsr_handover_msgs::std_msgs::Header,
    ) -> hsr_handover_msgs::hsr_handover_msgs::HandoverPlan {
        let mut msg = self.dmp.to_plan_msg(context, header);
        msg.policy_version = policy.version();
        msg.omega_labels = policy.file.outputs.clone();
        msg.omega = self.omega.clone();
        msg.exploration = self.exploration.clone();
        msg
    }

    /// JSON summary: context, goal, tau, and the shape weights (offsets and the per-dimension
    /// norm of the weights).
    pub fn to_json(&self, frame: &str) -> serde_json::Value {
        let w = self.dmp.weights();
        let norms: Vec<f64> = (0..3).map(|d| w.row(d).norm()).collect();
        // Offsets as runs of consecutive basis functions with the same value (one per
        // `dw_<d>_<i>-<j>` output).
        let mut runs: Vec<(usize, usize, usize, f64)> = Vec::new();
        for &(d, i, v) in &self.motion.weight_offsets {
            match runs.last_mut() {
                Some(r) if r.0 == d && r.2 + 1 == i && r.3 == v => r.2 = i,
                _ => runs.push((d, i, i, v)),
            }
        }
        let offsets: Vec<serde_json::Value> = runs
            .iter()
            .map(|(d, first, last, v)| {
                let dim = ["x", "y", "z"][*d];
                serde_json::json!({"dim": dim, "basis": [first, last], "offset": v})
            })
            .collect();
        serde_json::json!({
            "frame": frame,
            "context": {
                "posture": self.context.posture.name(),
                "receiver": [self.context.receiver.x, self.context.receiver.y],
                "fragility": self.context.fragility,
                "counter": self.context.counter,
            },
            "training_domain": match self.evaluated_at {
                None => serde_json::json!({"inside": true}),
                Some(r) => serde_json::json!({
                    "inside": false,
                    "evaluated_at_receiver": [r.x, r.y],
                    "note": "outside the receivers the policy was trained on: speed, shape and height are the nearest trained receiver's, the hand-over point moves with the receiver",
                }),
            },
            "goal": [self.motion.goal.x, self.motion.goal.y, self.motion.goal.z],
            "tau": self.dmp.tau(),
            "weights": {
                "num_basis": w.ncols(),
                "norm_xyz": norms,
                "offsets": offsets,
            }
        })
    }
}

/// A policy's version: FNV-1a (64 bit) over its feature map, output names and the bits of
/// `a`, `A` and `Sigma`, as 12 hex digits. The same numbers give the same version on any
/// machine; any change of them, another.
pub fn content_version(file: &PolicyFile) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(format!("{:?}", file.features).as_bytes());
    for o in &file.outputs {
        eat(o.as_bytes());
        eat(&[0]);
    }
    let sigma = file.sigma.iter().flatten().flatten();
    for v in file
        .a
        .iter()
        .chain(file.a_matrix.iter().flatten())
        .chain(sigma)
    {
        eat(&v.to_bits().to_le_bytes());
    }
    format!("{:012x}", h >> 16)
}

/// Motion parameters from an `omega` vector laid out as `names` (policy output names).
pub fn motion_from_omega(names: &[String], omega: &[f64]) -> Result<MotionParams, PolicyError> {
    let outputs = names
        .iter()
        .map(|o| {
            parse_output(o).ok_or_else(|| PolicyError::Invalid(format!("unknown output {o:?}")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    if omega.len() != names.len() {
        return Err(PolicyError::Invalid(format!(
            "omega has {} entries for {} outputs",
            omega.len(),
            names.len()
        )));
    }
    motion_from(&outputs, names, omega)
}

fn motion_from(
    outputs: &[Output],
    names: &[String],
    omega: &[f64],
) -> Result<MotionParams, PolicyError> {
    let mut goal = Vector3::zeros();
    let mut tau = None;
    let mut weight_offsets = Vec::new();
    for (o, (v, name)) in outputs.iter().zip(omega.iter().zip(names)) {
        if !v.is_finite() {
            return Err(PolicyError::Output {
                name: name.clone(),
                value: *v,
                reason: "not finite".into(),
            });
        }
        match *o {
            Output::Goal(d) => goal[d] = *v,
            Output::Tau => {
                if *v <= MIN_TAU {
                    return Err(PolicyError::Output {
                        name: name.clone(),
                        value: *v,
                        reason: format!("tau must be > {MIN_TAU} s"),
                    });
                }
                tau = Some(*v)
            }
            Output::WeightOffset { dim, first, last } => {
                weight_offsets.extend((first..=last).map(|basis| (dim, basis, *v)))
            }
        }
    }
    Ok(MotionParams {
        goal,
        tau,
        weight_offsets,
    })
}

/// The demonstrated DMP with goal, tau and weight offsets applied.
pub fn apply_motion(dmp: &PositionDmp, m: &MotionParams) -> Result<PositionDmp, PolicyError> {
    let mut out = dmp.clone();
    let bad = |name: &str, e: crate::skill::dmp::DmpError| PolicyError::Output {
        name: name.into(),
        value: f64::NAN,
        reason: e.to_string(),
    };
    out.set_goal(m.goal).map_err(|e| bad("goal", e))?;
    if let Some(tau) = m.tau {
        out.set_tau(tau).map_err(|e| bad("tau", e))?;
    }
    for (d, i, v) in &m.weight_offsets {
        if *i >= out.params().num_basis {
            return Err(PolicyError::Invalid(format!(
                "weight offset for basis {i} but the DMP has {}",
                out.params().num_basis
            )));
        }
        out.add_to_weights(*d, *i..=*i, *v)
            .map_err(|e| bad("weights", e))?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::posture::Posture;
    use nalgebra::Vector2;

    fn default_policy() -> LinearPolicy {
        LinearPolicy::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("params/models/handover_policy.yaml"),
        )
        .unwrap()
    }

    /// The shipped policy is trained (`handover train`, params/training/train.yaml): within 1 cm of
    /// spec §2's targets at the training receiver.
    #[test]
    fn shipped_policy_gives_the_spec_targets_at_the_training_receiver() {
        let p = default_policy();
        let r = Vector2::new(1.0, 0.078);
        for (posture, target) in [
            (Posture::Standing, [0.4, 0.078, 1.0]),
            (Posture::Sitting, [0.5, 0.078, 0.7]),
            (Posture::Lying, [0.7, 0.078, 0.7]),
        ] {
            let m = p
                .motion(&HandoverContext {
                    posture,
                    receiver: r,
                    fragility: 0.0,
                    counter: false,
                    body: Default::default(),
                })
                .unwrap();
            assert!(
                (m.goal - Vector3::from(target)).norm() < 0.01,
                "{posture}: {:?}",
                m.goal
            );
            assert!(m.tau.unwrap() > 0.5);
        }
        let unknown = HandoverContext {
            posture: Posture::Unknown,
            receiver: r,
            fragility: 0.0,
            counter: false,
            body: Default::default(),
        };
        assert!(matches!(
            p.motion(&unknown),
            Err(PolicyError::Context(ContextError::UnknownPosture))
        ));
    }

    #[test]
    fn fragile_objects_are_handed_over_slower() {
        let p = default_policy();
        let ctx = HandoverContext {
            posture: Posture::Standing,
            receiver: Vector2::new(1.0, 0.078),
            fragility: 0.0,
            counter: false,
            body: Default::default(),
        };
        let t0 = p.motion(&ctx).unwrap().tau.unwrap();
        let t1 = p
            .motion(&HandoverContext {
                fragility: 1.0,
                ..ctx
            })
            .unwrap()
            .tau
            .unwrap();
        assert!(t1 > 1.4 * t0);
    }

    #[test]
    fn inconsistent_files_are_rejected() {
        let file = PolicyFile {
            frame: "base_footprint".into(),
            features: FeatureMap::PostureOnehot,
            outputs: vec!["goal_x".into(), "goal_y".into()],
            a: vec![0.0, 0.0],
            a_matrix: vec![vec![0.0; 3], vec![0.0; 3]],
            sigma: None,
            dmp: "x.yaml".into(),
            version: None,
            parent: None,
            ancestors: Vec::new(),
            domain: None,
            provenance: None,
        };
        assert!(matches!(
            LinearPolicy::from_file(file.clone(), Path::new(".")),
            Err(PolicyError::Invalid(_))
        ));
        let mut f2 = file;
        f2.outputs.push("goal_z".into());
        f2.a.push(0.0);
        f2.a_matrix.push(vec![f64::NAN, 0.0, 0.0]);
        assert!(matches!(
            LinearPolicy::from_file(f2, Path::new(".")),
            Err(PolicyError::Invalid(_))
        ));
    }

    #[test]
    fn weight_offset_ranges_cover_every_basis_in_them() {
        let names = vec![
            "goal_x".into(),
            "goal_y".into(),
            "goal_z".into(),
            "dw_z_3-5".into(),
        ];
        let m = motion_from_omega(&names, &[0.1, 0.2, 0.3, 0.5]).unwrap();
        assert_eq!(
            m.weight_offsets,
            vec![(2, 3, 0.5), (2, 4, 0.5), (2, 5, 0.5)]
        );
        let bad = vec![
            "goal_x".into(),
            "goal_y".into(),
            "goal_z".into(),
            "dw_z_5-3".into(),
        ];
        assert!(motion_from_omega(&bad, &[0.0; 4]).is_err());
    }

    #[test]
    fn quadratic_features_have_the_declared_dimension() {
        // a standing receiver of unknown body
        let c = [1.0, 0.0, 0.0, 1.0, 0.1, 0.5, 0.0, f64::NAN, f64::NAN];
        for f in [
            FeatureMap::PostureOnehot,
            FeatureMap::PostureAffine,
            FeatureMap::Affine,
            FeatureMap::Quadratic,
            FeatureMap::PostureInteraction,
            FeatureMap::PostureBody,
        ] {
            let phi = f.phi(&c);
            assert_eq!(phi.len(), f.dim());
            assert!(phi.iter().all(|v| v.is_finite()), "{f:?}");
        }
        let f = FeatureMap::PostureInteraction;
        let phi = f.phi(&c);
        // c itself, then standing's own copy of every continuous entry, the others zero
        assert_eq!(phi.as_slice()[..7], c[..7]);
        assert_eq!(phi.as_slice()[7..10], [1.0, 0.0, 0.0]);
        assert_eq!(phi[7 + 3 * 2], 0.5);
        assert_eq!(
            f.feature_label(7 + 3 * 3 + 2).as_deref(),
            Some("lying*counter")
        );
        assert_eq!(f.feature_label(4).as_deref(), Some("receiver_y"));
        assert_eq!(f.feature_label(19), None);
    }

    #[test]
    fn body_features_are_deviations_from_the_adult_and_zero_when_unknown() {
        let f = FeatureMap::PostureBody;
        let unknown = [0.0, 1.0, 0.0, 1.0, 0.1, 0.0, 1.0, f64::NAN, f64::NAN];
        let phi = f.phi(&unknown);
        assert_eq!(phi.as_slice()[..THESIS_DIM], unknown[..THESIS_DIM]);
        assert!(phi.as_slice()[THESIS_DIM..].iter().all(|v| *v == 0.0));
        // a standing child of 1.2 m: only standing's entries move, the head from the stature
        let child = [1.0, 0.0, 0.0, 1.0, 0.1, 0.0, 0.0, 1.2, f64::NAN];
        let phi = f.phi(&child);
        let body = &phi.as_slice()[THESIS_DIM..];
        assert!((body[0] + 0.5).abs() < 1e-12, "{body:?}");
        let dh = 0.936 * 1.2 - 0.936 * 1.7;
        assert!((body[3] - dh).abs() < 1e-3, "{body:?}");
        assert_eq!([body[1], body[2], body[4], body[5]], [0.0; 4]);
        assert_eq!(
            f.feature_label(THESIS_DIM + 3 + 2).as_deref(),
            Some("lying*head_height")
        );
    }

    #[test]
    fn only_an_out_of_domain_tau_is_projected() {
        let names: Vec<String> = ["goal_z", "tau", "dw_z_10-25"].map(String::from).to_vec();
        assert_eq!(
            project_to_domain(&names, &[-0.3, -0.02, -0.01]),
            [-0.3, 2.0 * MIN_TAU, -0.01]
        );
        assert_eq!(
            project_to_domain(&names, &[0.7, 4.0, 0.02]),
            [0.7, 4.0, 0.02]
        );
        // the projected draw is a valid motion; the draw itself is not
        assert!(motion_from_omega(&names, &[0.7, -0.02, 0.0]).is_err());
        let p = project_to_domain(&names, &[0.7, -0.02, 0.0]);
        assert!(motion_from_omega(&names, &p).is_ok());
    }
}
