//! A plan arriving for the running goal: checked (the goal it is for, its age, the DMP it
//! carries, the receiver it was made for), its hand-over point lifted over a table it lies
//! in, planned from where the robot is or from the running command (the replacement keeps
//! the joints continuous), kept clear of the laser's returns and the known furniture, and
//! sent; or refused, with the reason, and the goal waits or ends as the phase says.

use super::*;

impl HandoverTask {
    pub(super) fn on_plan(&mut self, msg: &HandoverPlan) {
        if self.active.is_none() && self.cfg.auto_start {
            self.start_auto();
        }
        let Some(a) = self.active.as_ref() else {
            self.log(Level::Info, "plan ignored: no hand-over goal is active");
            return;
        };
        if msg.task_id != a.id {
            let text = format!(
                "plan ignored: made for task {:?}, {:?} is running",
                msg.task_id, a.id
            );
            self.log(Level::Info, text);
            return;
        }
        // (a new plan while presenting: the receiver moved; approach them again)
        if !matches!(
            a.phase,
            Phase::WaitingForReceiver | Phase::Approaching | Phase::Presenting
        ) {
            return;
        }
        let base_now = self.joints().map(|q| base_of(&q));
        if let (Some(a), Some(b)) = (self.active.as_mut(), base_now) {
            a.last_plan = Some((Box::new(msg.clone()), b));
        }
        let stamp = msg.header.stamp;
        let target_nominal = Vector3::new(msg.goal.x, msg.goal.y, msg.goal.z);
        let refuse = |s: &mut HandoverTask, reason: String| {
            s.status(
                ExecutionStatus::FAILED,
                format!("plan refused: {reason}"),
                stamp,
                target_nominal,
                0.0,
            );
            // moving, or stopped on the way for an obstacle: away from where it started
            let moving =
                s.motion.is_some() || s.active.as_ref().is_some_and(|a| a.blocked.is_some());
            if moving {
                // the running motion continues only if it is still valid: stop and go back
                s.retreat(Outcome::REFUSED, format!("plan refused: {reason}"));
            } else {
                s.end(Outcome::REFUSED, format!("plan refused: {reason}"));
            }
        };
        let Some(kin) = self.kin.clone() else {
            return refuse(self, "no robot model yet".into());
        };
        let posture = Posture::from_msg(msg.context.posture).unwrap_or(Posture::Unknown);
        if posture == Posture::Unknown {
            return refuse(self, "the plan's receiver posture is unknown".into());
        }
        let Some(measured) = self.joints() else {
            return refuse(self, NO_JOINT_STATE.into());
        };
        if self.now - self.joints_at > self.cfg.joint_state_timeout {
            let age = (self.now - self.joints_at) * 1e3;
            return refuse(self, format!("joint states are stale ({age:.0} ms old)"));
        }
        match msg.header.frame_id.as_str() {
            "base_footprint" | "base_link" | "" => {}
            other => return refuse(self, format!("plan frame {other:?} is not base_footprint")),
        }
        let dmp = match PositionDmp::from_plan_msg(msg) {
            Ok(d) => d,
            Err(e) => return refuse(self, e.to_string()),
        };
        self.status(ExecutionStatus::PLANNING, "", stamp, target_nominal, 0.0);
        let start_at = self.now + self.cfg.start_delay;
        let running_goal = self.motion.as_ref().map(|m| m.plan.goal_odom);
        let tracking = |q: &WholeBody| {
            (3..8)
                .map(|i| (q[i] - measured[i]).abs())
                .fold(0.0, f64::max)
                <= self.cfg.max_tracking_error
        };
        let start = match self.commanded_at(start_at).filter(|(q, _)| tracking(q)) {
            Some((q, qd)) => MotionStart {
                q,
                qd,
                goal_from: running_goal,
            },
            None => MotionStart::at_rest(measured),
        };
        let r = msg.context.receiver_position;
        let receiver = Vector3::new(r.x, r.y, r.z);
        // (a fragility outside [0, 1] plans from the start only, as before)
        let fragility = msg.context.fragility;
        // the arm keeps clear of the robot, the known furniture and the receiver's body; a
        // hand-over point in a table top is lifted over it
        let base_now = base_pose(&base_of(&start.q));
        let receiver_odom = base_now.transform_point(&receiver.into());
        let body = collision::receiver_body(
            posture,
            [receiver_odom.x, receiver_odom.y],
            [start.q[0], start.q[1]],
        );
        let mut target = target_nominal;
        if let Some((lifted, over)) = collision::lift_over(
            &self.cfg.scene,
            &base_now.transform_point(&target.into()).coords,
            &self.cfg.arm,
        ) {
            target = base_now.inverse_transform_point(&lifted.into()).coords;
            self.log(
                Level::Info,
                format!(
                    "the hand-over point is lifted {:.2} m to clear {over} by {:.2} m",
                    target.z - target_nominal.z,
                    self.cfg.arm.margin
                ),
            );
        }
        let clear = self.base_clearance();
        let arm = collision::ArmClearance {
            kin: &kin,
            cfg: &self.cfg.arm,
            scene: &self.cfg.scene,
            receiver: body.as_ref(),
            handover_point: None,
        };
        let plan = match base_clearance::plan_keeping_clear(
            &kin,
            &self.cfg.executor,
            &start,
            &target,
            Some(&receiver),
            &dmp,
            fragility,
            clear.as_ref(),
            Some(&arm),
        ) {
            Ok((p, how)) => {
                match &how {
                    base_clearance::Shortening::None => {}
                    base_clearance::Shortening::Cost(_) => self.log(
                        Level::Info,
                        format!("the base's part of the motion is shortened to keep {:.2} m from the laser's returns ({how}); the arm takes the rest", self.cfg.clearance.margin),
                    ),
                    base_clearance::Shortening::LiftedOver(_) => self.log(
                        Level::Info,
                        format!("{how}: the hand was below its top, in front of it (arm.margin {:.2} m)", self.cfg.arm.margin),
                    ),
                }
                p
            }
            Err(e) if e.is_blocked() && self.motion.is_some() => {
                // a replan mid-motion into an obstacle: stop short of it and wait
                return self.block(e.to_string());
            }
            Err(e) if e.keeps_waiting() && self.motion.is_none() => {
                // Not yet moving (or stopped for an obstacle): a receiver out of reach may
                // walk closer, an obstacle may go. Say why and keep waiting (until
                // receiver_timeout).
                let reason = if e.is_blocked() {
                    e.to_string()
                } else {
                    format!("the {posture} receiver is out of reach: {e}")
                };
                self.status(
                    ExecutionStatus::FAILED,
                    reason.clone(),
                    stamp,
                    target_nominal,
                    0.0,
                );
                let a = self.active.as_mut().expect("checked");
                if a.out_of_reach.as_deref() != Some(reason.as_str()) {
                    a.out_of_reach = Some(reason.clone());
                    let wait = if reason.starts_with("blocked") {
                        "waiting for the way to clear"
                    } else {
                        "waiting for them to come closer"
                    };
                    self.log(Level::Warn, format!("{reason}; {wait}"));
                }
                return;
            }
            Err(e) => return refuse(self, e.to_string()),
        };
        if plan.uses_base
            && (self.base.is_none() || self.now - self.odom_at > self.cfg.joint_state_timeout)
        {
            return refuse(
                self,
                "the hand-over point needs the base to move, but there is no fresh odometry on /omni_base_controller/wheel_odom".into(),
            );
        }
        if plan.uses_base && !self.scan_fresh() {
            return refuse(
                self,
                format!(
                    "the hand-over point needs the base to move, but there is no laser scan on /scan from the last {:.0} ms (base.scan_timeout)",
                    self.cfg.clearance.scan_timeout * 1e3
                ),
            );
        }
        self.log(
            Level::Info,
            format!(
                "moving to ({:.3}, {:.3}, {:.3}) odom for a {posture} receiver: {:.2} s, {} points, base {}, slowed {:.2}x ({}), {}",
                plan.goal_odom.x, plan.goal_odom.y, plan.goal_odom.z, plan.duration(), plan.t.len(),
                if plan.uses_base { "moves" } else { "still" }, plan.time_scale, plan.limiting,
                if start.qd == WholeBody::zeros() { "from rest" } else { "replanned mid-motion" }
            ),
        );
        if let Some(tr) = &plan.transition {
            self.log(
                Level::Info,
                format!(
                    "the arm reconfigures through {} first ({:.2} s, the DMP starting {:.2} s in; the object tilts up to {:.0}°): from where it is, {}",
                    tr.via,
                    tr.ends,
                    tr.dmp_delay,
                    tr.max_tilt.to_degrees(),
                    tr.why
                ),
            );
        }
        let base = crate::motion::kinematics::base_pose(&[start.q[0], start.q[1], start.q[2]]);
        let zone = SeparationZone {
            handover_point: plan.goal_odom,
            receiver: Some(base.transform_point(&receiver.into()).coords),
        };
        let goal_odom = plan.goal_odom;
        self.out.push(Command::Planned(plan.clone()));
        self.run_motion(plan, start_at, stamp);
        if let Some(a) = self.active.as_mut() {
            a.phase = Phase::Approaching;
            a.posture = posture;
            a.presenting_since = None;
            a.blocked = None;
            a.first_plan.get_or_insert(self.now);
            a.handover_point = Some(goal_odom);
            a.zone = Some(zone);
            a.notes.plan = Some(episode::PlanFacts::of(msg));
        }
        self.send(start_at);
        self.status(ExecutionStatus::MOVING, "", stamp, goal_odom, 0.0);
        self.feedback();
    }
}
