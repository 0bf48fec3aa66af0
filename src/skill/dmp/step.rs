//! Online stepping: a DMP state advanced one control period at a time.
//!
//! The executor keeps a [`DmpState`] and calls `step` once per control period `dt`
//! (e.g. 10 ms at 100 Hz). It may overwrite `y` (and `q`) with the measured hand pose
//! before a step, or keep the DMP state as the reference;
//! [`CartesianDmp::step_tracking`] does either ([`TrackingMode`]) and computes the
//! tracking error `e`, with which the phase slows down by `1 / (1 + alpha_e e)` (phase
//! stopping, see [`super::canonical`]). Goal switching: call `set_goal` on the DMP at any time; the
//! state's own goal `g` follows the new target through the goal filter
//! `tau dg/dt = alpha_g (g_target - g)` (solved exactly within each step; for the
//! orientation, the same along the geodesic), so position, velocity and acceleration stay
//! continuous. With `alpha_g = None` the goal jumps.
//!
//! A step is one 4th-order Runge–Kutta step (RKMK4 for the orientation) of length `dt`
//! with the phase solved exactly; roll-out uses the very same step, so stepping without
//! perturbation reproduces the roll-out.

use nalgebra::{UnitQuaternion, Vector3};

use super::canonical::CanonicalSystem;
use super::cartesian::CartesianDmp;
use super::error::{check_dt, DmpError, Result};
use super::position::{check_vec, PositionDmp};
use super::quaternion::{check_quat, exp_rv, rot_diff, QuaternionDmp};

/// How [`CartesianDmp::step_tracking`] uses the measured pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackingMode {
    /// Continue from the measured pose (the executor resets `y` to the hand position).
    ResetToMeasured,
    /// Keep the DMP state as the reference and only slow the phase.
    KeepReference,
}

/// Orientation part of a DMP state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotState {
    /// Orientation.
    pub q: UnitQuaternion<f64>,
    /// Scaled angular velocity `eta = tau omega` (rad).
    pub eta: Vector3<f64>,
    /// Current (filtered) goal orientation.
    pub qg: UnitQuaternion<f64>,
}

/// State of a (Cartesian) DMP during online execution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DmpState {
    /// Time since the start (s).
    pub t: f64,
    /// Phase, from 1 towards 0.
    pub x: f64,
    /// Position (m).
    pub y: Vector3<f64>,
    /// Scaled velocity `z = tau dy/dt` (m).
    pub z: Vector3<f64>,
    /// Current (filtered) goal (m).
    pub g: Vector3<f64>,
    /// Orientation part (present for DMPs with orientation).
    pub rot: Option<RotState>,
}

/// State of a stand-alone quaternion DMP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuatState {
    /// Time since the start (s).
    pub t: f64,
    /// Phase.
    pub x: f64,
    /// Orientation state.
    pub rot: RotState,
}

/// Stage phases and goal-filter factors of one step.
#[derive(Debug, Clone, Copy)]
pub(crate) struct StepPlan {
    pub x: [f64; 3],
    /// `exp(-alpha_g s / tau)` at `s = 0, h/2, h`; `None` = goal jumps.
    pub gd: Option<[f64; 3]>,
}

impl StepPlan {
    pub(crate) fn new(
        cs: &CanonicalSystem,
        x0: f64,
        tau: f64,
        alpha_e: f64,
        alpha_g: Option<f64>,
        error: f64,
        h: f64,
    ) -> Self {
        let rate = cs.rate(tau, alpha_e, error);
        let x = [
            x0,
            CanonicalSystem::advance(x0, rate, 0.5 * h),
            CanonicalSystem::advance(x0, rate, h),
        ];
        let gd = alpha_g.map(|a| {
            let r = a / tau;
            [1.0, (-r * 0.5 * h).exp(), (-r * h).exp()]
        });
        Self { x, gd }
    }

    pub(crate) fn goal_stages(&self, g: &Vector3<f64>, target: &Vector3<f64>) -> [Vector3<f64>; 3] {
        match self.gd {
            None => [*target; 3],
            Some(d) => {
                let dg = g - target;
                [target + dg * d[0], target + dg * d[1], target + dg * d[2]]
            }
        }
    }

    pub(crate) fn rot_goal_stages(
        &self,
        g: &UnitQuaternion<f64>,
        target: &UnitQuaternion<f64>,
    ) -> [UnitQuaternion<f64>; 3] {
        match self.gd {
            None => [*target; 3],
            Some(d) => {
                let r = rot_diff(target, g);
                if r.norm() == 0.0 {
                    return [*g; 3];
                }
                [
                    *g,
                    exp_rv(&(r * (1.0 - d[1]))) * g,
                    exp_rv(&(r * (1.0 - d[2]))) * g,
                ]
            }
        }
    }
}

fn check_error(e: f64) -> Result<()> {
    if e.is_finite() && e >= 0.0 {
        Ok(())
    } else if e.is_finite() {
        Err(DmpError::InvalidParameter {
            name: "tracking_error",
            value: e,
            reason: "must be >= 0 (a distance)",
        })
    } else {
        Err(DmpError::NonFinite {
            what: "tracking error",
            index: 0,
        })
    }
}

fn check_state(s: &DmpState) -> Result<()> {
    if !(s.t.is_finite() && s.x.is_finite() && s.x >= 0.0) {
        return Err(DmpError::NonFinite {
            what: "state time/phase",
            index: 0,
        });
    }
    check_vec("state y", &s.y)?;
    check_vec("state z", &s.z)?;
    check_vec("state g", &s.g)?;
    if let Some(r) = &s.rot {
        check_rot_state(r)?;
    }
    Ok(())
}

fn check_rot_state(r: &RotState) -> Result<()> {
    check_quat("state q", &r.q)?;
    check_quat("state qg", &r.qg)?;
    check_vec("state eta", &r.eta)
}

impl PositionDmp {
    /// State at the start: `y = y0`, at rest, phase 1, goal = current goal.
    pub fn initial_state(&self) -> DmpState {
        DmpState {
            t: 0.0,
            x: 1.0,
            y: self.y0,
            z: Vector3::zeros(),
            g: self.g,
            rot: None,
        }
    }

    /// The start state of a motion that begins while the point already moves: velocity
    /// `velocity` (m/s, real time) and, if given, the filtered goal where the previous
    /// motion was heading (it then moves to this DMP's goal at the goal-filter rate).
    pub fn moving_start_state(
        &self,
        velocity: Vector3<f64>,
        goal_from: Option<Vector3<f64>>,
    ) -> DmpState {
        DmpState {
            z: velocity * self.tau,
            g: goal_from.unwrap_or(self.g),
            ..self.initial_state()
        }
    }

    /// Velocity `dy/dt` of a state.
    pub fn velocity(&self, s: &DmpState) -> Vector3<f64> {
        s.z / self.tau
    }

    /// Acceleration `d²y/dt²` of a state.
    pub fn acceleration(&self, s: &DmpState) -> Vector3<f64> {
        let f = self.forcing(s.x);
        self.dz(&s.y, &s.z, &s.g, s.x, &f) / self.tau
    }

    /// Advances the position part of `s` by `dt` with phase stopping from
    /// `tracking_error` (m, >= 0; 0 = no stopping). The orientation part is not touched.
    pub fn step(&self, s: &mut DmpState, dt: f64, tracking_error: f64) -> Result<()> {
        check_dt(dt)?;
        check_error(tracking_error)?;
        check_state(s)?;
        let f0 = self.forcing(s.x);
        self.step_with(s, dt, tracking_error, f0);
        Ok(())
    }

    /// The states after each of `steps` steps of length `dt` from `s`, without phase
    /// stopping: what calling [`Self::step`] `steps` times visits, with each step's forcing
    /// at its end phase reused as the next one's start (3 basis evaluations per step, not 4).
    pub fn states_from(&self, s: &DmpState, dt: f64, steps: usize) -> Result<Vec<DmpState>> {
        check_dt(dt)?;
        check_state(s)?;
        let mut out = Vec::with_capacity(steps);
        let mut s = *s;
        let mut f = self.forcing(s.x);
        for _ in 0..steps {
            f = self.step_with(&mut s, dt, 0.0, f);
            out.push(s);
        }
        Ok(out)
    }

    /// Step with the forcing at the current phase already known; returns the forcing at
    /// the new phase.
    #[inline]
    pub(crate) fn step_with(
        &self,
        s: &mut DmpState,
        dt: f64,
        err: f64,
        f0: Vector3<f64>,
    ) -> Vector3<f64> {
        let p = &self.params;
        let plan = StepPlan::new(&self.cs, s.x, self.tau, p.alpha_e, p.alpha_g, err, dt);
        let f = [f0, self.forcing(plan.x[1]), self.forcing(plan.x[2])];
        let gs = plan.goal_stages(&s.g, &self.g);
        self.integrate(&mut s.y, &mut s.z, &gs, &plan.x, &f, dt);
        s.g = gs[2];
        s.x = plan.x[2];
        s.t += dt;
        f[2]
    }
}

impl QuaternionDmp {
    /// State at the start: `q = q0`, at rest, phase 1.
    pub fn initial_state(&self) -> QuatState {
        QuatState {
            t: 0.0,
            x: 1.0,
            rot: RotState {
                q: self.q0,
                eta: Vector3::zeros(),
                qg: self.qg,
            },
        }
    }

    /// Angular velocity (rad/s, fixed frame) of a state.
    pub fn angular_velocity(&self, r: &RotState) -> Vector3<f64> {
        r.eta / self.tau
    }

    /// Angular acceleration (rad/s²) of a state at phase `x`.
    pub fn angular_acceleration(&self, r: &RotState, x: f64) -> Vector3<f64> {
        let f = self.basis.forcing(x, &self.weights);
        let e0 = rot_diff(&r.qg, &self.q0);
        self.deta(&r.q, &r.eta, &r.qg, &e0, x, &f) / self.tau
    }

    /// Advances the state by `dt` with phase stopping from `tracking_error` (>= 0).
    pub fn step(&self, s: &mut QuatState, dt: f64, tracking_error: f64) -> Result<()> {
        check_dt(dt)?;
        check_error(tracking_error)?;
        if !(s.t.is_finite() && s.x.is_finite() && s.x >= 0.0) {
            return Err(DmpError::NonFinite {
                what: "state time/phase",
                index: 0,
            });
        }
        check_rot_state(&s.rot)?;
        let p = &self.params;
        let plan = StepPlan::new(
            &self.cs,
            s.x,
            self.tau,
            p.alpha_e,
            p.alpha_g,
            tracking_error,
            dt,
        );
        let f0 = self.basis.forcing(s.x, &self.weights);
        self.rot_step_with(&mut s.rot, &plan, dt, f0);
        s.x = plan.x[2];
        s.t += dt;
        Ok(())
    }

    #[inline]
    pub(crate) fn rot_step_with(
        &self,
        r: &mut RotState,
        plan: &StepPlan,
        dt: f64,
        f0: Vector3<f64>,
    ) -> Vector3<f64> {
        let f = [
            f0,
            self.basis.forcing(plan.x[1], &self.weights),
            self.basis.forcing(plan.x[2], &self.weights),
        ];
        self.rot_step_forced(r, plan, dt, &f);
        f[2]
    }

    #[inline]
    pub(crate) fn rot_step_forced(
        &self,
        r: &mut RotState,
        plan: &StepPlan,
        dt: f64,
        f: &[Vector3<f64>; 3],
    ) {
        let gs = plan.rot_goal_stages(&r.qg, &self.qg);
        self.integrate(&mut r.q, &mut r.eta, &gs, &plan.x, f, dt);
        r.qg = gs[2];
    }
}

impl CartesianDmp {
    /// State at the start (with an orientation part if the DMP has one).
    pub fn initial_state(&self) -> DmpState {
        let mut s = self.pos.initial_state();
        s.rot = self.rot.as_ref().map(|r| r.initial_state().rot);
        s
    }

    /// Velocity of a state.
    pub fn velocity(&self, s: &DmpState) -> Vector3<f64> {
        self.pos.velocity(s)
    }

    /// Acceleration of a state.
    pub fn acceleration(&self, s: &DmpState) -> Vector3<f64> {
        self.pos.acceleration(s)
    }

    /// Advances position and orientation by one control period `dt` with phase stopping
    /// from `tracking_error` (m, >= 0).
    pub fn step(&self, s: &mut DmpState, dt: f64, tracking_error: f64) -> Result<()> {
        check_dt(dt)?;
        check_error(tracking_error)?;
        check_state(s)?;
        if self.rot.is_some() && s.rot.is_none() {
            return Err(DmpError::DimensionMismatch {
                what: "orientation part of the DMP state".into(),
                expected: 1,
                got: 0,
            });
        }
        let (fp, fr) = self.forcing_pair(s.x);
        self.step_with(s, dt, tracking_error, fp, fr);
        Ok(())
    }

    /// Executor step with a measured hand pose (position for the tracking error; the
    /// orientation, if given, is only used by [`TrackingMode::ResetToMeasured`]).
    ///
    /// * [`TrackingMode::ResetToMeasured`]: the state's `y` (and `q`) are overwritten with
    ///   the measurement, so the DMP continues from where the robot really is; the tracking
    ///   error is the distance between the measurement and the DMP's previous command, i.e.
    ///   how much the robot fell behind during the last period.
    /// * [`TrackingMode::KeepReference`]: the DMP keeps its own state as the reference; the
    ///   tracking error is the distance between that reference and the measurement
    ///   (Ijspeert et al. 2013 phase stopping: the reference waits for a blocked robot).
    pub fn step_tracking(
        &self,
        s: &mut DmpState,
        dt: f64,
        measured_pos: &Vector3<f64>,
        measured_rot: Option<&UnitQuaternion<f64>>,
        mode: TrackingMode,
    ) -> Result<()> {
        check_vec("measured position", measured_pos)?;
        if let Some(q) = measured_rot {
            check_quat("measured orientation", q)?;
        }
        check_state(s)?;
        let e = (measured_pos - s.y).norm();
        if mode == TrackingMode::ResetToMeasured {
            s.y = *measured_pos;
            if let (Some(q), Some(r)) = (measured_rot, s.rot.as_mut()) {
                r.q = *q;
            }
        }
        self.step(s, dt, e)
    }

    #[inline]
    pub(crate) fn forcing_pair(&self, x: f64) -> (Vector3<f64>, Vector3<f64>) {
        match &self.rot {
            Some(r) => self
                .pos
                .basis
                .forcing_pair(x, &self.pos.weights, &r.weights),
            None => (self.pos.forcing(x), Vector3::zeros()),
        }
    }

    #[inline]
    pub(crate) fn step_with(
        &self,
        s: &mut DmpState,
        dt: f64,
        err: f64,
        fp0: Vector3<f64>,
        fr0: Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let p = &self.pos.params;
        let plan = StepPlan::new(
            &self.pos.cs,
            s.x,
            self.pos.tau,
            p.alpha_e,
            p.alpha_g,
            err,
            dt,
        );
        let (fp1, fr1) = self.forcing_pair(plan.x[1]);
        let (fp2, fr2) = self.forcing_pair(plan.x[2]);
        let fp = [fp0, fp1, fp2];
        let gs = plan.goal_stages(&s.g, &self.pos.g);
        self.pos
            .integrate(&mut s.y, &mut s.z, &gs, &plan.x, &fp, dt);
        s.g = gs[2];
        if let (Some(rd), Some(rs)) = (&self.rot, s.rot.as_mut()) {
            rd.rot_step_forced(rs, &plan, dt, &[fr0, fr1, fr2]);
        }
        s.x = plan.x[2];
        s.t += dt;
        (fp2, fr2)
    }
}
