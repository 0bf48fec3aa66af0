//! Going back: a stop and the retreat to the carry pose with the base back where the goal
//! started (after a loss, a cancel, nobody pulling, a fault), and the retract after a
//! release, each through the same limiters and kept clear of what the base has seen.

use super::*;

impl HandoverTask {
    /// Stops the robot and sends it back with `outcome` as the result.
    pub(super) fn retreat(&mut self, outcome: u8, reason: String) {
        let level = if outcome == Outcome::CANCELED {
            Level::Info
        } else {
            Level::Warn
        };
        self.log(
            level,
            format!("{reason}: stopping and retreating with the object"),
        );
        self.hold(reason.clone());
        let Some(a) = self.active.as_mut() else {
            return;
        };
        a.ending = Some((outcome, reason));
        self.start_retract();
    }

    pub(super) fn fault_and_retreat(&mut self, reason: String) {
        self.retreat(Outcome::ABORTED, reason);
    }

    /// The retreat: joint-space to the carry pose, the base to where the goal started.
    pub(super) fn start_retract(&mut self) {
        let (Some(kin), Some(a)) = (self.kin.clone(), self.active.as_ref()) else {
            return;
        };
        let mut start_at = self.now + self.cfg.start_delay;
        if let Some((stopped, stop)) = self.stop.as_ref() {
            // From where the stop ends, at rest: a move that began while still stopping
            // would have to keep the stop's velocity (continuity) and could not slow the
            // hand down to the speed limit in time.
            start_at = start_at.max(stopped + stop.duration());
        }
        let from = match self.commanded_at(start_at) {
            Some((q, qd)) => MotionStart {
                q,
                qd,
                goal_from: None,
            },
            None => match self.joints() {
                Some(q) => MotionStart::at_rest(q),
                None => return self.end(Outcome::ABORTED, "no joint state to retreat from".into()),
            },
        };
        let mut target = whole_body(
            [a.start_q[0], a.start_q[1], a.start_q[2]],
            self.cfg.carry_pose,
        );
        let zone = a.zone;
        let mut stays = a.base_stays.then(|| "its way back was blocked".to_string());
        if stays.is_none() && !self.scan_fresh() {
            stays = Some("no fresh laser scan".into());
        }
        if stays.is_none() {
            let clear = self.base_clearance();
            let (t, why) = base_clearance::joint_move_target(clear.as_ref(), &from.q, &target);
            target = t;
            stays = why.map(|e| e.to_string());
        }
        if let Some(why) = stays {
            for j in 0..3 {
                target[j] = from.q[j];
            }
            self.log(
                Level::Warn,
                format!("the retreat leaves the base where it is ({why}): the arm alone goes back to the carry pose"),
            );
        }
        let planned = executor::plan_joint_move(&kin, &self.cfg.executor, &from, &target, zone)
            .and_then(|p| self.retreat_kept_clear(&kin, &from, &target, zone, p));
        match planned {
            Ok(plan) => {
                if plan.uses_base && self.base.is_none() {
                    let reason = "the retreat would move the base without odometry".to_string();
                    return self.end(Outcome::ABORTED, reason);
                }
                self.log(
                    Level::Info,
                    format!("retreating to the carry pose: {:.2} s", plan.duration()),
                );
                self.run_motion(plan, start_at, Default::default());
                if let Some(a) = self.active.as_mut() {
                    a.phase = Phase::Retracting;
                    a.notes.retract_started.get_or_insert(start_at);
                }
                self.send(start_at);
                self.feedback();
            }
            Err(e) => {
                let reason = format!("the retreat to the carry pose was refused: {e}");
                self.end(Outcome::ABORTED, reason);
            }
        }
    }

    /// The retreat's joint move kept clear of the robot itself and the known furniture: as
    /// planned if it is; else with the arm at the height it is at (the hand over a table
    /// stays over it while the base backs away), if that is; else the refusal.
    pub(super) fn retreat_kept_clear(
        &mut self,
        kin: &HsrKinematics,
        from: &MotionStart,
        target: &WholeBody,
        zone: Option<SeparationZone>,
        plan: JointPlan,
    ) -> Result<JointPlan, executor::PlanError> {
        let arm = collision::ArmClearance {
            kin,
            cfg: &self.cfg.arm,
            scene: &self.cfg.scene,
            receiver: None,
            handover_point: None,
        };
        let e = match arm.check_points(&plan.t, &plan.q) {
            Ok(()) => return Ok(plan),
            Err(e) => e,
        };
        let mut high = *target;
        // arm_lift_joint, the first arm joint
        let lift = crate::motion::kinematics::ARM_OFFSET;
        high[lift] = high[lift].max(from.q[lift]);
        if high[lift] > target[lift] {
            if let Ok(p) = executor::plan_joint_move(kin, &self.cfg.executor, from, &high, zone) {
                if arm.check_points(&p.t, &p.q).is_ok() {
                    self.log(
                        Level::Info,
                        format!("the retreat keeps the arm at {:.2} m of lift ({e}); it ends higher than the carry pose", high[lift]),
                    );
                    return Ok(p);
                }
            }
        }
        Err(e)
    }
}
