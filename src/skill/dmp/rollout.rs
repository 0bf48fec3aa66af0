//! Roll-out of a whole trajectory at a fixed time step.
//!
//! Integration: one classical RK4 step per output sample (RKMK4 for the quaternion), the
//! phase solved exactly (`x = exp(-alpha_x t / tau)`), the forcing terms of position and
//! orientation evaluated in one pass over the shared basis, and the forcing at the end of
//! a step reused as the start of the next. The loop allocates nothing beyond the output
//! vectors (reserved up front). Roll-out is literally the online step of
//! [`super::step`] repeated, so the two agree exactly. A batch of position goals
//! ([`AffineRollout`]) is two integrated roll-outs and an affine map per goal, since the
//! discrete roll-out is affine in the goal.
//!
//! The cost of the forcing term does not grow with the number of basis functions (only
//! the non-negligible ones around the phase are evaluated). Speed: `cargo bench -p
//! hsr_handover_benches --bench dmp`; against Python movement_primitives:
//! `benches/peers/dmp_movement_primitives.py`.
//!
//! Samples are at `t_k = k dt`, `k = 0..=n`, `n = ceil(duration / dt)` (with a 1e-9
//! tolerance, so 1.5 s at 10 ms gives exactly 151 samples ending at 1.5 s).

use nalgebra::{UnitQuaternion, Vector3};

use super::cartesian::CartesianDmp;
use super::error::{check_dt, DmpError, Result};
use super::position::PositionDmp;
use super::quaternion::QuaternionDmp;
use super::step::{DmpState, QuatState, StepPlan};

/// A sampled Cartesian trajectory (what a DMP roll-out returns).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// Times (s) from 0.
    pub t: Vec<f64>,
    /// Positions (m).
    pub pos: Vec<Vector3<f64>>,
    /// Velocities (m/s).
    pub vel: Vec<Vector3<f64>>,
    /// Accelerations (m/s²).
    pub acc: Vec<Vector3<f64>>,
    /// Orientations, for DMPs with an orientation part.
    pub rot: Option<Vec<UnitQuaternion<f64>>>,
    /// Angular velocities (rad/s, fixed frame).
    pub ang_vel: Option<Vec<Vector3<f64>>>,
    /// Angular accelerations (rad/s²).
    pub ang_acc: Option<Vec<Vector3<f64>>>,
}

impl Trajectory {
    /// An empty position trajectory with room for `n` samples.
    pub fn with_capacity(n: usize) -> Self {
        Trajectory {
            t: Vec::with_capacity(n),
            pos: Vec::with_capacity(n),
            vel: Vec::with_capacity(n),
            acc: Vec::with_capacity(n),
            ..Default::default()
        }
    }
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// Duration (last time − first time), 0 if empty.
    pub fn duration(&self) -> f64 {
        match (self.t.first(), self.t.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }
    /// Speeds `|vel|`.
    pub fn speed(&self) -> Vec<f64> {
        self.vel.iter().map(|v| v.norm()).collect()
    }
}

/// A sampled orientation trajectory (roll-out of a stand-alone quaternion DMP).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct OrientationTrajectory {
    /// Times (s).
    pub t: Vec<f64>,
    /// Orientations.
    pub rot: Vec<UnitQuaternion<f64>>,
    /// Angular velocities (rad/s).
    pub ang_vel: Vec<Vector3<f64>>,
    /// Angular accelerations (rad/s²).
    pub ang_acc: Vec<Vector3<f64>>,
}

/// Number of steps to cover `duration` at `dt`.
pub(crate) fn num_steps(duration: f64, dt: f64) -> Result<usize> {
    check_dt(dt)?;
    if !(duration.is_finite() && duration >= 0.0) {
        return Err(DmpError::InvalidParameter {
            name: "duration",
            value: duration,
            reason: "must be finite and >= 0",
        });
    }
    let r = duration / dt;
    if r > 1e8 {
        return Err(DmpError::InvalidParameter {
            name: "duration / dt",
            value: r,
            reason: "more than 1e8 samples",
        });
    }
    let n = r.round();
    Ok(if (r - n).abs() <= 1e-9 * r.max(1.0) {
        n as usize
    } else {
        r.ceil() as usize
    })
}

impl PositionDmp {
    /// Roll-out over the nominal duration `tau` at time step `dt`.
    pub fn rollout(&self, dt: f64) -> Result<Trajectory> {
        self.rollout_for(dt, self.tau)
    }

    /// Roll-out over `duration` seconds (may exceed `tau`: the DMP then settles at `g`).
    pub fn rollout_for(&self, dt: f64, duration: f64) -> Result<Trajectory> {
        let n = num_steps(duration, dt)?;
        let mut one = self.integrate_goals(&[self.g], n, dt);
        Ok(one.pop().unwrap_or_default())
    }
}

/// The roll-out of a position DMP as a function of its goal, for many goals at once.
///
/// The forcing term depends on the phase only, and the transformation system, its goal
/// filter and the RK4 step are linear in the goal. So every sample of the discrete
/// roll-out (position, velocity, acceleration) is an affine function of the goal,
/// component by component: `y_k(g) = y_k(r) + s_k ⊙ (g − r)`, with `r` the DMP's own goal
/// and the slope `s_k = y_k(r + 1) − y_k(r)`. Two integrated roll-outs give `y_k(r)` and
/// `s_k`; each goal then costs one multiply-add per value and sample, whatever the number
/// of basis functions. The result equals [`PositionDmp::rollout_for`] with that goal to
/// rounding (~1e-15 m for goals metres apart).
#[derive(Debug, Clone)]
pub struct AffineRollout {
    goal: Vector3<f64>,
    base: Trajectory,
    /// Per sample: `∂pos/∂g`, `∂vel/∂g`, `∂acc/∂g` (component by component).
    slope_pos: Vec<Vector3<f64>>,
    slope_vel: Vec<Vector3<f64>>,
    slope_acc: Vec<Vector3<f64>>,
}

/// `y_k + s_k ⊙ d` for every sample `k`.
fn affine<'a>(
    y: &'a [Vector3<f64>],
    s: &'a [Vector3<f64>],
    d: Vector3<f64>,
) -> impl Iterator<Item = Vector3<f64>> + 'a {
    y.iter().zip(s).map(move |(y, s)| y + s.component_mul(&d))
}

impl AffineRollout {
    /// Sample times (s), the same for every goal.
    pub fn t(&self) -> &[f64] {
        &self.base.t
    }
    /// Samples per roll-out.
    pub fn len(&self) -> usize {
        self.base.len()
    }
    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.base.is_empty()
    }
    /// The whole roll-out to `goal`.
    pub fn trajectory(&self, goal: &Vector3<f64>) -> Trajectory {
        let d = goal - self.goal;
        Trajectory {
            t: self.base.t.clone(),
            pos: affine(&self.base.pos, &self.slope_pos, d).collect(),
            vel: affine(&self.base.vel, &self.slope_vel, d).collect(),
            acc: affine(&self.base.acc, &self.slope_acc, d).collect(),
            ..Default::default()
        }
    }
    /// Appends the roll-out's positions for `goal` to `out` (no other allocation).
    pub fn positions_into(&self, goal: &Vector3<f64>, out: &mut Vec<Vector3<f64>>) {
        out.extend(affine(&self.base.pos, &self.slope_pos, goal - self.goal));
    }
}

impl PositionDmp {
    /// The roll-out over `duration` at `dt` as an affine function of the goal
    /// ([`AffineRollout`]): two integrated roll-outs.
    pub fn affine_rollout(&self, dt: f64, duration: f64) -> Result<AffineRollout> {
        let n = num_steps(duration, dt)?;
        let r = self.g;
        let mut two = self.integrate_goals(&[r, r.add_scalar(1.0)], n, dt);
        let (unit, base) = (two.pop().unwrap_or_default(), two.pop().unwrap_or_default());
        let diff = |a: &[Vector3<f64>], b: &[Vector3<f64>]| -> Vec<Vector3<f64>> {
            a.iter().zip(b).map(|(a, b)| b - a).collect()
        };
        Ok(AffineRollout {
            goal: r,
            slope_pos: diff(&base.pos, &unit.pos),
            slope_vel: diff(&base.vel, &unit.vel),
            slope_acc: diff(&base.acc, &unit.acc),
            base,
        })
    }

    /// Roll-outs to several goals (batch), equal to [`Self::rollout_for`] with each goal
    /// to rounding: [`Self::affine_rollout`] evaluated at each goal.
    pub fn rollout_goals(
        &self,
        goals: &[Vector3<f64>],
        dt: f64,
        duration: f64,
    ) -> Result<Vec<Trajectory>> {
        if let Some(i) = goals.iter().position(|g| !g.iter().all(|c| c.is_finite())) {
            return Err(DmpError::NonFinite {
                what: "goals",
                index: i,
            });
        }
        let map = self.affine_rollout(dt, duration)?;
        Ok(goals.iter().map(|g| map.trajectory(g)).collect())
    }

    /// `n` RK4 steps to each goal from the start, the phase and the forcing at every
    /// stage computed once and shared by the goals.
    fn integrate_goals(&self, goals: &[Vector3<f64>], n: usize, dt: f64) -> Vec<Trajectory> {
        let p = &self.params;
        let mut schedule = Vec::with_capacity(n);
        let (mut x, mut f0) = (1.0, self.forcing(1.0));
        for _ in 0..n {
            let plan = StepPlan::new(&self.cs, x, self.tau, p.alpha_e, p.alpha_g, 0.0, dt);
            let f = [f0, self.forcing(plan.x[1]), self.forcing(plan.x[2])];
            schedule.push((plan, f));
            (x, f0) = (plan.x[2], f[2]);
        }
        let it = 1.0 / self.tau;
        goals
            .iter()
            .map(|goal| {
                let mut tr = Trajectory::with_capacity(n + 1);
                let (mut y, mut z, mut g) = (self.y0, Vector3::zeros(), *goal);
                for k in 0..=n {
                    let (xk, fk) = schedule.get(k).map_or((x, f0), |(pl, f)| (pl.x[0], f[0]));
                    tr.t.push(k as f64 * dt);
                    tr.pos.push(y);
                    tr.vel.push(z * it);
                    tr.acc.push(self.dz(&y, &z, &g, xk, &fk) * it);
                    if let Some((plan, f)) = schedule.get(k) {
                        let gs = plan.goal_stages(&g, goal);
                        self.integrate(&mut y, &mut z, &gs, &plan.x, f, dt);
                        g = gs[2];
                    }
                }
                tr
            })
            .collect()
    }
}

impl QuaternionDmp {
    /// Roll-out over the nominal duration `tau`.
    pub fn rollout(&self, dt: f64) -> Result<OrientationTrajectory> {
        self.rollout_for(dt, self.tau)
    }

    /// Roll-out over `duration` seconds.
    pub fn rollout_for(&self, dt: f64, duration: f64) -> Result<OrientationTrajectory> {
        let n = num_steps(duration, dt)?;
        let mut tr = OrientationTrajectory {
            t: Vec::with_capacity(n + 1),
            rot: Vec::with_capacity(n + 1),
            ang_vel: Vec::with_capacity(n + 1),
            ang_acc: Vec::with_capacity(n + 1),
        };
        let mut s: QuatState = self.initial_state();
        let mut f = self.basis.forcing(s.x, &self.weights);
        let it = 1.0 / self.tau;
        let p = &self.params;
        for k in 0..=n {
            let r = &s.rot;
            let e0 = super::quaternion::rot_diff(&r.qg, &self.q0);
            tr.t.push(k as f64 * dt);
            tr.rot.push(r.q);
            tr.ang_vel.push(r.eta * it);
            tr.ang_acc
                .push(self.deta(&r.q, &r.eta, &r.qg, &e0, s.x, &f) * it);
            if k < n {
                let plan = StepPlan::new(&self.cs, s.x, self.tau, p.alpha_e, p.alpha_g, 0.0, dt);
                f = self.rot_step_with(&mut s.rot, &plan, dt, f);
                s.x = plan.x[2];
                s.t += dt;
            }
        }
        Ok(tr)
    }
}

impl CartesianDmp {
    /// Roll-outs to several position goals (batch), equal to [`Self::rollout_for`] with
    /// each goal (to rounding): the position part through [`AffineRollout`], the
    /// orientation part (which does not depend on the position goal) rolled out once.
    pub fn rollout_goals(
        &self,
        goals: &[Vector3<f64>],
        dt: f64,
        duration: f64,
    ) -> Result<Vec<Trajectory>> {
        let mut trs = self.pos.rollout_goals(goals, dt, duration)?;
        if let Some(rd) = &self.rot {
            let o = rd.rollout_for(dt, duration)?;
            for tr in trs.iter_mut() {
                tr.rot = Some(o.rot.clone());
                tr.ang_vel = Some(o.ang_vel.clone());
                tr.ang_acc = Some(o.ang_acc.clone());
            }
        }
        Ok(trs)
    }

    /// Roll-out over the nominal duration `tau` at time step `dt`.
    pub fn rollout(&self, dt: f64) -> Result<Trajectory> {
        self.rollout_for(dt, self.tau())
    }

    /// Roll-out over `duration` seconds (may exceed `tau`).
    pub fn rollout_for(&self, dt: f64, duration: f64) -> Result<Trajectory> {
        let n = num_steps(duration, dt)?;
        let has_rot = self.rot.is_some();
        fn cap<T>(b: bool, n: usize) -> Option<Vec<T>> {
            b.then(|| Vec::with_capacity(n))
        }
        let mut tr = Trajectory {
            rot: cap(has_rot, n + 1),
            ang_vel: cap(has_rot, n + 1),
            ang_acc: cap(has_rot, n + 1),
            ..Trajectory::with_capacity(n + 1)
        };
        let mut s: DmpState = self.initial_state();
        let (mut fp, mut fr) = self.forcing_pair(s.x);
        let it = 1.0 / self.tau();
        for k in 0..=n {
            tr.t.push(k as f64 * dt);
            tr.pos.push(s.y);
            tr.vel.push(s.z * it);
            tr.acc.push(self.pos.dz(&s.y, &s.z, &s.g, s.x, &fp) * it);
            if let (Some(rd), Some(r)) = (&self.rot, &s.rot) {
                let e0 = super::quaternion::rot_diff(&r.qg, &rd.q0);
                let aa = rd.deta(&r.q, &r.eta, &r.qg, &e0, s.x, &fr) * it;
                if let (Some(a), Some(b), Some(c)) =
                    (tr.rot.as_mut(), tr.ang_vel.as_mut(), tr.ang_acc.as_mut())
                {
                    a.push(r.q);
                    b.push(r.eta * it);
                    c.push(aa);
                }
            }
            if k < n {
                (fp, fr) = self.step_with(&mut s, dt, 0.0, fp, fr);
            }
        }
        Ok(tr)
    }
}
