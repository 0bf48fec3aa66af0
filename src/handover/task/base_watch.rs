//! The hand-over's watch over the base's surroundings: the base laser's scans placed in
//! `odom`, the trail of where the base has been, the rest of a running base motion re-checked
//! on every scan, and the stop and wait when something is in its way (see
//! [`base_clearance`](crate::motion::base_clearance) for the check itself).

use hsr_handover_msgs::hsr_handover_msgs::{ExecutionStatus, HandoverPlan};

use super::{HandoverTask, Level, Phase};
use crate::{
    motion::{
        base_clearance::{BaseClearance, Obstacles},
        kinematics::{base_of, base_pose},
    },
    perception::laser::Scan,
};

/// `msg` made from base pose `from`, as made from `to` (`odom`): its hand-over point and
/// receiver stay where they are.
pub(super) fn rebased(msg: &HandoverPlan, from: [f64; 3], to: [f64; 3]) -> HandoverPlan {
    let (a, b) = (base_pose(&from), base_pose(&to));
    let move_point = |x: f64, y: f64, z: f64| {
        let p = b.inverse_transform_point(&(a * nalgebra::Point3::new(x, y, z)));
        (p.x, p.y, p.z)
    };
    let mut m = msg.clone();
    (m.goal.x, m.goal.y, m.goal.z) = move_point(msg.goal.x, msg.goal.y, msg.goal.z);
    let r = msg.context.receiver_position;
    let p = &mut m.context.receiver_position;
    (p.x, p.y, p.z) = move_point(r.x, r.y, r.z);
    m
}

/// The base's trail: a point every this far (m), at most this many.
const TRAIL_STEP: f64 = 0.02;
const MAX_TRAIL: usize = 5000;

/// A scan with fewer of its beams measured (not NaN) than this is blind, no scan.
const MIN_MEASURED_SHARE: f64 = 0.5;

/// How often a hand-over stopped for an obstacle plans again (s).
const BLOCKED_RETRY: f64 = 0.5;

impl HandoverTask {
    /// Odometry: the base's pose, and its trail while a goal runs.
    pub(super) fn on_odometry(&mut self, now: f64, b: [f64; 3]) {
        if !b.iter().all(|v| v.is_finite()) {
            return;
        }
        self.base = Some(b);
        self.odom_at = now;
        let moved = self
            .trail
            .last()
            .is_none_or(|l| (l[0] - b[0]).hypot(l[1] - b[1]) >= TRAIL_STEP);
        if self.active.is_some() && moved && self.trail.len() < MAX_TRAIL {
            self.trail.push([b[0], b[1]]);
        }
    }

    /// A scan: placed in `odom` with the latest odometry (a blind one, most beams NaN, counts
    /// as none), then the running base motion re-checked against it.
    pub(super) fn on_scan(&mut self, now: f64, scan: &Scan) {
        if scan.measured_share() < MIN_MEASURED_SHARE {
            if !self.scan_blind_warned {
                self.scan_blind_warned = true;
                let text = format!(
                    "laser scans with {:.0} % of their beams NaN (REP 117: not measured) count as no scan",
                    (1.0 - scan.measured_share()) * 100.0
                );
                self.log(Level::Warn, text);
            }
            return;
        }
        match self.base {
            Some(base) => {
                self.obstacles = Some(Obstacles::from_scan(scan, base));
                self.scan_at = now;
                self.check_base_way();
            }
            None if !self.scan_unplaced_warned => {
                self.scan_unplaced_warned = true;
                self.log(
                    Level::Warn,
                    "laser scans ignored until odometry arrives (they cannot be placed in odom)",
                );
            }
            None => {}
        }
    }

    /// Stopped for an obstacle while approaching: after `receiver_timeout` give up (ABORTED,
    /// the retreat), else plan again from the stop every [`BLOCKED_RETRY`] with the latest
    /// plan, its points kept where they are in `odom`.
    pub(super) fn tick_blocked(&mut self) {
        let now = self.now;
        let Some(a) = self.active.as_ref() else {
            return;
        };
        let Some((since, why)) = a.blocked.clone() else {
            return;
        };
        if now - since > a.receiver_timeout {
            let reason = format!(
                "{why}: the way stayed blocked for {:.0} s",
                a.receiver_timeout
            );
            return self.fault_and_retreat(reason);
        }
        if now >= a.retry_at {
            let plan = a.last_plan.clone();
            if let Some(a) = self.active.as_mut() {
                a.retry_at = now + BLOCKED_RETRY;
            }
            if let (Some((plan, from)), Some(q)) = (plan, self.joints()) {
                self.on_plan(&rebased(&plan, from, base_of(&q)));
            }
        }
    }

    /// Whether the laser is fresh enough for the base to move (always, without a laser).
    pub(super) fn scan_fresh(&self) -> bool {
        let timeout = self.cfg.clearance.scan_timeout;
        timeout <= 0.0 || self.now - self.scan_at <= timeout
    }

    /// The base's clearance check against the latest scan and the base's trail, if the
    /// laser is in use and its scan is fresh.
    pub(super) fn base_clearance(&self) -> Option<BaseClearance<'_>> {
        (self.cfg.clearance.scan_timeout > 0.0 && self.scan_fresh())
            .then_some(self.obstacles.as_ref())
            .flatten()
            .map(|o| BaseClearance::new(o, &self.cfg.clearance).with_trail(&self.trail))
    }

    /// A new scan: the rest of a running base motion still keeps the margin, or it stops.
    fn check_base_way(&mut self) {
        let Some(m) = self.motion.as_ref().filter(|_| self.holding.is_none()) else {
            return;
        };
        if !m.plan.uses_base {
            return;
        }
        let Some(clear) = self.base_clearance() else {
            return;
        };
        // from the command now on (the first point behind now, so the base's position now
        // is on it)
        let elapsed = self.now - m.started;
        let k0 = m
            .plan
            .t
            .partition_point(|t| *t <= elapsed)
            .saturating_sub(1);
        if let Err(e) = clear.check_points(&m.plan.t[k0..], &m.plan.q[k0..]) {
            self.block(e.to_string());
        }
    }

    /// An obstacle in the base's way: stop smoothly; while approaching, wait for the way to
    /// clear (re-planning from the stop, the base shortened if it must); while retreating,
    /// retreat with the arm alone.
    pub(super) fn block(&mut self, reason: String) {
        let Some(phase) = self.phase() else {
            return;
        };
        self.hold(reason.clone());
        let now = self.now;
        let retry_at = now + self.cfg.stop_time;
        let Some(a) = self.active.as_mut() else {
            return;
        };
        match phase {
            Phase::Retracting => {
                a.base_stays = true;
                self.log(Level::Warn, format!("{reason}: the base stops"));
                self.start_retract();
            }
            Phase::Approaching | Phase::Presenting | Phase::WaitingForReceiver => {
                let first = a.blocked.is_none();
                a.phase = Phase::Approaching;
                a.presenting_since = None;
                a.blocked.get_or_insert((now, reason.clone()));
                a.retry_at = retry_at;
                let goal = a.handover_point.unwrap_or_default();
                if first {
                    self.log(
                        Level::Warn,
                        format!("{reason}: the base stops; waiting for the way to clear"),
                    );
                }
                self.status(
                    ExecutionStatus::FAILED,
                    reason,
                    Default::default(),
                    goal,
                    0.0,
                );
            }
            Phase::Releasing => {}
        }
    }
}
