//! The simulation model of the hand-over ("mental rehearsal", spec §1 step 2).
//!
//! A roll-out takes the DMP meta-parameters `omega` (policy output layout, e.g.
//! `[goal_x, goal_y, goal_z, tau, dw_z_8, ...]`), applies them to the demonstrated DMP
//! ([`crate::policy::upper_level::apply_motion`]) and runs it the way the robot will:
//!
//! 1. the Cartesian path: the DMP from the robot's start hand position (FK of the start
//!    pose) to the goal, rolled out over `tau (1 + settle_fraction)`; next to it the
//!    demonstrated shape (the same start, goal and `tau` with the demonstrated weights), to
//!    measure how far the shape was changed (PWTD) and the smoothness (DLJ);
//! 2. the robot: [`crate::motion::executor::plan`] — the very code the `dmp_executor` runs — maps
//!    the path through whole-body IK (reachability, joint position limits) and slows it
//!    down to the joint velocity limits and the end-effector speed limit, which gives the
//!    predicted duration and peak hand speed. A refused plan is recorded with its reason.
//!
//! The nominal peak speed of the DMP (before the executor's slow-down) is kept too: the
//! reward compares it with the limit, so that the learned `tau` — not the executor's
//! safety slow-down — sets the speed.

use nalgebra::Vector3;

use crate::{
    motion::executor::{self, ExecutorConfig, PlanError},
    motion::kinematics::{base_of, base_pose, HsrKinematics, WholeBody},
    policy::upper_level::PolicyError,
    policy::upper_level::{apply_motion, motion_from_omega},
    skill::dmp::{metrics, DmpError, PositionDmp},
};

/// The fixed parts of the model.
#[derive(Debug, Clone)]
pub struct RehearsalModel {
    pub kin: HsrKinematics,
    pub executor: ExecutorConfig,
    /// The robot's pose at the start of the hand-over.
    pub start: WholeBody,
    /// The demonstrated DMP.
    pub dmp: PositionDmp,
    /// Names of the entries of `omega` (policy output names).
    pub outputs: Vec<String>,
    /// Sampling period of the Cartesian path used for PWTD, DLJ and clearance (s).
    pub path_dt: f64,
    /// The hand is at the hand-over point within this (m; the executor's goal_tolerance).
    pub goal_tolerance: f64,
}

/// What one roll-out did (all positions in `base_footprint` at the start, metres).
#[derive(Debug)]
pub struct Rollout {
    /// The DMP's goal (the planned hand-over position).
    pub goal: Vector3<f64>,
    /// Hand position at the end of the executed plan (FK), if the plan was accepted.
    pub final_hand: Option<Vector3<f64>>,
    pub tau: f64,
    /// The Cartesian path (hand positions).
    pub path: Vec<Vector3<f64>>,
    /// Point-wise trajectory difference to the demonstrated shape (m).
    pub pwtd: f64,
    /// Dimensionless log jerk of the path and of the demonstrated shape.
    pub dlj: f64,
    pub dlj_demo: f64,
    /// Peak hand speed of the DMP at its own timing, before any slow-down (m/s).
    pub nominal_peak_speed: f64,
    /// Predicted time until the hand is within `goal_tolerance` of the hand-over point (s:
    /// when the robot starts presenting) and peak hand speed (m/s) of the executed plan.
    pub duration: Option<f64>,
    pub peak_speed: Option<f64>,
    /// How much the executor's limits slowed the plan down (duration over nominal, 1 = not).
    pub time_scale: Option<f64>,
    pub uses_base: Option<bool>,
    /// Why the executor refused the plan.
    pub refused: Option<PlanError>,
}

impl Rollout {
    /// Where the object is presented: the executed plan's end, or the DMP's goal when the
    /// plan was refused.
    pub fn presented(&self) -> Vector3<f64> {
        self.final_hand.unwrap_or(self.goal)
    }
}

/// Errors that make a roll-out meaningless (not "the robot cannot do it", which is a
/// [`Rollout::refused`]).
#[derive(Debug, thiserror::Error)]
pub enum RehearsalError {
    #[error("parameters cannot be applied to the DMP: {0}")]
    Parameters(#[source] PolicyError),
    #[error("DMP roll-out failed: {0}")]
    Dmp(#[from] DmpError),
}

impl RehearsalModel {
    /// The hand's start position in `base_footprint`.
    pub fn start_hand(&self) -> Vector3<f64> {
        let p = self.kin.hand_pose(&self.start).translation.vector;
        base_pose(&base_of(&self.start))
            .inverse_transform_point(&p.into())
            .coords
    }

    /// Rolls out `omega` through the DMP and the robot for a receiver at `receiver`
    /// (`base_footprint`; `None` = unknown: the slow speed near people everywhere).
    /// `with_robot = false` skips the executor (path terms only, e.g. for quick checks).
    pub fn rollout(
        &self,
        omega: &[f64],
        receiver: Option<Vector3<f64>>,
        with_robot: bool,
    ) -> Result<Rollout, RehearsalError> {
        let motion = motion_from_omega(&self.outputs, omega).map_err(RehearsalError::Parameters)?;
        let dmp = apply_motion(&self.dmp, &motion).map_err(RehearsalError::Parameters)?;
        let start = self.start_hand();
        let duration = dmp.tau() * (1.0 + self.executor.settle_fraction);
        let path_of = |d: &PositionDmp| -> Result<crate::skill::dmp::Trajectory, RehearsalError> {
            let mut d = d.clone();
            d.set_start(start)?;
            Ok(d.rollout_for(self.path_dt, duration)?)
        };
        let traj = path_of(&dmp)?;
        let mut demo = self.dmp.clone();
        demo.set_goal(motion.goal)
            .and_then(|_| demo.set_tau(dmp.tau()))?;
        let demo_traj = path_of(&demo)?;
        let pwtd = metrics::pwtd(&traj.pos, &demo_traj.pos)?;
        let dlj = metrics::dlj(&traj.t, &traj.vel).unwrap_or(f64::NEG_INFINITY);
        let dlj_demo = metrics::dlj(&demo_traj.t, &demo_traj.vel).unwrap_or(f64::NEG_INFINITY);
        let nominal_peak_speed = traj.vel.iter().map(|v| v.norm()).fold(0.0, f64::max);
        let mut out = Rollout {
            goal: motion.goal,
            final_hand: None,
            tau: dmp.tau(),
            path: traj.pos,
            pwtd,
            dlj,
            dlj_demo,
            nominal_peak_speed,
            duration: None,
            peak_speed: None,
            time_scale: None,
            uses_base: None,
            refused: None,
        };
        if with_robot {
            match executor::plan(
                &self.kin,
                &self.executor,
                &self.start,
                &motion.goal,
                receiver.as_ref(),
                &dmp,
            ) {
                Ok(p) => {
                    let base = base_pose(&base_of(&self.start));
                    out.final_hand = p
                        .hand
                        .last()
                        .map(|h| base.inverse_transform_point(&(*h).into()).coords);
                    out.duration = Some(p.time_to_reach(self.goal_tolerance));
                    out.peak_speed = Some(p.peak_speed());
                    out.time_scale = Some(p.time_scale);
                    out.uses_base = Some(p.uses_base);
                }
                Err(e) => out.refused = Some(e),
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The training receiver of spec §2, 0.6 m behind the standing hand-over point.
    const RECEIVER: Vector3<f64> = Vector3::new(1.0, 0.078, 0.0);
    use crate::motion::kinematics::whole_body;

    pub(crate) fn model() -> RehearsalModel {
        let dmp = crate::skill::dmp::CartesianDmp::load_yaml(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("params/models/handover_dmp.yaml"),
        )
        .unwrap()
        .0
        .position()
        .clone();
        RehearsalModel {
            kin: HsrKinematics::default_model(),
            executor: ExecutorConfig::default(),
            start: whole_body([0.0; 3], [0.05, -0.7, 0.0, -0.87, 0.0]),
            dmp,
            outputs: ["goal_x", "goal_y", "goal_z", "tau", "dw_z_10-25"]
                .map(String::from)
                .to_vec(),
            path_dt: 0.02,
            goal_tolerance: 0.02,
        }
    }

    #[test]
    fn demonstrated_shape_has_zero_pwtd_and_a_weight_offset_changes_it() {
        let m = model();
        let r = m
            .rollout(&[0.4, 0.078, 1.0, 6.0, 0.0], Some(RECEIVER), true)
            .unwrap();
        assert!(r.pwtd < 1e-12);
        assert!(r.refused.is_none(), "{:?}", r.refused);
        let hand = r.final_hand.unwrap();
        assert!(
            (hand - Vector3::new(0.4, 0.078, 1.0)).norm() < 2e-3,
            "{hand}"
        );
        let d = r.duration.unwrap();
        assert!((3.0..15.0).contains(&d), "{d}");
        let bumped = m
            .rollout(&[0.4, 0.078, 1.0, 6.0, 0.1], Some(RECEIVER), false)
            .unwrap();
        assert!(bumped.pwtd > 1e-3, "{}", bumped.pwtd);
        // tau changes the speed, not the path
        let slow = m
            .rollout(&[0.4, 0.078, 1.0, 9.0, 0.0], Some(RECEIVER), false)
            .unwrap();
        assert!(metrics::pwtd(&slow.path, &r.path).unwrap() < 1e-3);
        assert!(slow.nominal_peak_speed < r.nominal_peak_speed / 1.4);
    }

    #[test]
    fn out_of_reach_goals_are_refused_not_errors() {
        let m = model();
        let r = m
            .rollout(&[0.4, 0.078, 2.5, 6.0, 0.0], Some(RECEIVER), true)
            .unwrap();
        assert!(r.refused.is_some());
        assert!(m
            .rollout(&[0.4, 0.078, f64::NAN, 6.0, 0.0], Some(RECEIVER), true)
            .is_err());
        assert!(m.rollout(&[0.4, 0.078, 1.0], Some(RECEIVER), true).is_err());
    }
}
