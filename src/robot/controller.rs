//! Joint trajectories with ros2_control `joint_trajectory_controller` semantics.
//!
//! - A trajectory lists some (or all) of the controller's joints; the others hold.
//! - Its start time is the header stamp, or "now" when the stamp is zero. A new trajectory
//!   replaces the active one from its start time; before that the old one continues.
//! - Before the first point the controller interpolates from the state it had at the
//!   start time; points already in the past are skipped.
//! - Interpolation: linear (positions only), cubic Hermite (positions + velocities) or
//!   quintic (positions + velocities + accelerations), like JTC's spline.
//! - An empty trajectory cancels: the joints hold their current position.
//! - Rejected (with a reason, changing nothing): unknown or duplicate joint names, array
//!   lengths that do not match, NaN/inf values, non-increasing `time_from_start`, positions
//!   outside the joint limits.

use crate::motion::limits::{clamp_into, JointLimit};

/// One waypoint, `t` seconds after the trajectory's start.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Waypoint {
    pub t: f64,
    pub positions: Vec<f64>,
    pub velocities: Vec<f64>,
    pub accelerations: Vec<f64>,
}

/// Why a trajectory was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    #[error("unknown joint {0:?} (this controller has {1:?})")]
    UnknownJoint(String, Vec<String>),
    #[error("joint {0:?} is listed twice")]
    DuplicateJoint(String),
    #[error("point {index}: {field} has {got} entries for {expected} joints")]
    Length {
        index: usize,
        field: &'static str,
        got: usize,
        expected: usize,
    },
    #[error("point {index}: {field} contains NaN or infinity")]
    NotFinite { index: usize, field: &'static str },
    #[error("point {index}: time_from_start {t} s is not after the previous point's {prev} s")]
    TimeNotIncreasing { index: usize, t: f64, prev: f64 },
    #[error("point {index}: {joint} position {value} is outside its limits [{lower}, {upper}]")]
    OutOfLimits {
        index: usize,
        joint: String,
        value: f64,
        lower: f64,
        upper: f64,
    },
    #[error("trajectory has joints but no points")]
    NoPoints,
}

#[derive(Debug, Clone)]
struct Active {
    /// Absolute start time (s).
    start: f64,
    /// For each trajectory column, the controller joint index.
    map: Vec<usize>,
    /// The first segment starts from here (state at the start time), `t = 0`.
    from: Waypoint,
    points: Vec<Waypoint>,
}

/// A validated trajectory ready to be queued.
#[derive(Debug, Clone)]
pub struct Trajectory {
    start: Option<f64>,
    map: Vec<usize>,
    points: Vec<Waypoint>,
}

/// A follower for one controller (e.g. the arm's 5 joints).
#[derive(Debug, Clone)]
pub struct TrajectoryFollower {
    limits: Vec<JointLimit>,
    /// Reference (desired) positions and velocities.
    pos: Vec<f64>,
    vel: Vec<f64>,
    active: Option<Active>,
    pending: Option<Active>,
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl TrajectoryFollower {
    /// A follower holding `initial` (clamped into the limits).
    pub fn new(limits: Vec<JointLimit>, initial: &[f64]) -> TrajectoryFollower {
        let pos = clamp_into(&limits, initial);
        let n = limits.len();
        TrajectoryFollower {
            limits,
            pos,
            vel: vec![0.0; n],
            active: None,
            pending: None,
        }
    }

    pub fn joint_names(&self) -> Vec<String> {
        self.limits.iter().map(|l| l.name.clone()).collect()
    }

    pub fn limits(&self) -> &[JointLimit] {
        &self.limits
    }

    /// Checks a trajectory message's content. `start` = absolute start time, `None` = now.
    pub fn validate(
        &self,
        joint_names: &[String],
        points: Vec<Waypoint>,
        start: Option<f64>,
    ) -> Result<Trajectory, TrajectoryError> {
        let mut map = Vec::with_capacity(joint_names.len());
        for name in joint_names {
            let i = self
                .limits
                .iter()
                .position(|l| &l.name == name)
                .ok_or_else(|| TrajectoryError::UnknownJoint(name.clone(), self.joint_names()))?;
            if map.contains(&i) {
                return Err(TrajectoryError::DuplicateJoint(name.clone()));
            }
            map.push(i);
        }
        if !joint_names.is_empty() && points.is_empty() {
            return Err(TrajectoryError::NoPoints);
        }
        let n = joint_names.len();
        let mut prev = 0.0_f64;
        for (index, p) in points.iter().enumerate() {
            if p.positions.len() != n {
                return Err(TrajectoryError::Length {
                    index,
                    field: "positions",
                    got: p.positions.len(),
                    expected: n,
                });
            }
            for (field, v) in [
                ("velocities", &p.velocities),
                ("accelerations", &p.accelerations),
            ] {
                if !v.is_empty() && v.len() != n {
                    return Err(TrajectoryError::Length {
                        index,
                        field,
                        got: v.len(),
                        expected: n,
                    });
                }
            }
            for (field, v) in [
                ("positions", &p.positions),
                ("velocities", &p.velocities),
                ("accelerations", &p.accelerations),
            ] {
                if !finite(v) {
                    return Err(TrajectoryError::NotFinite { index, field });
                }
            }
            if !p.t.is_finite() {
                return Err(TrajectoryError::NotFinite {
                    index,
                    field: "time_from_start",
                });
            }
            if p.t < 0.0 || (index > 0 && p.t <= prev) {
                return Err(TrajectoryError::TimeNotIncreasing {
                    index,
                    t: p.t,
                    prev,
                });
            }
            prev = p.t;
            for (k, &j) in map.iter().enumerate() {
                let l = &self.limits[j];
                let v = p.positions[k];
                if v < l.lower - 1e-9 || v > l.upper + 1e-9 {
                    return Err(TrajectoryError::OutOfLimits {
                        index,
                        joint: l.name.clone(),
                        value: v,
                        lower: l.lower,
                        upper: l.upper,
                    });
                }
            }
        }
        if let Some(s) = start {
            if !s.is_finite() {
                return Err(TrajectoryError::NotFinite {
                    index: 0,
                    field: "header.stamp",
                });
            }
        }
        Ok(Trajectory { start, map, points })
    }

    /// Queues a validated trajectory at time `now`. An empty one cancels (hold).
    ///
    /// The reference is first brought to `now` (a queued trajectory whose start time has
    /// passed takes over at its start, as if it had been sampled then); the new trajectory
    /// then replaces any queued one.
    pub fn accept(&mut self, traj: Trajectory, now: f64) {
        self.sample(now);
        self.pending = None;
        if traj.points.is_empty() {
            self.active = None;
            self.vel.iter_mut().for_each(|v| *v = 0.0);
            return;
        }
        let start = traj.start.unwrap_or(now).max(0.0);
        let active = Active {
            start,
            map: traj.map,
            from: Waypoint::default(),
            points: traj.points,
        };
        if start <= now {
            // The new trajectory starts from the reference *now*, not from the last sample.
            self.activate(active, now);
        } else {
            self.pending = Some(active);
        }
    }

    fn activate(&mut self, mut a: Active, now: f64) {
        // The segment before the first point starts from the current reference at `now`.
        let t0 = (now - a.start).max(0.0);
        a.from = Waypoint {
            t: t0,
            positions: a.map.iter().map(|&j| self.pos[j]).collect(),
            velocities: a.map.iter().map(|&j| self.vel[j]).collect(),
            accelerations: vec![0.0; a.map.len()],
        };
        // Joints not in the trajectory hold still.
        for j in 0..self.vel.len() {
            if !a.map.contains(&j) {
                self.vel[j] = 0.0;
            }
        }
        // Drop points already in the past (but keep the last one as the goal).
        while a.points.len() > 1 && a.points[0].t <= t0 {
            a.points.remove(0);
        }
        if a.points[0].t <= t0 {
            a.from.t = a.points[0].t - 1e-3;
        }
        self.active = Some(a);
    }

    /// Moves the running and queued trajectories' start times by `by` seconds, so that
    /// after a clock jump (simulated time restarting or stepping) the joints go on as they
    /// were instead of heading for where the trajectory is at the new time, as JTC would.
    /// The caller, which samples at a known rate, tells a jump from a pause.
    pub fn shift(&mut self, by: f64) {
        for a in [self.active.as_mut(), self.pending.as_mut()]
            .into_iter()
            .flatten()
        {
            a.start += by;
        }
    }

    /// True while a trajectory is being followed (or waits for its start time).
    pub fn is_moving(&self) -> bool {
        self.active.is_some() || self.pending.is_some()
    }

    /// Advances the reference to absolute time `now`; returns (positions, velocities).
    pub fn sample(&mut self, now: f64) -> (&[f64], &[f64]) {
        if self.pending.as_ref().is_some_and(|p| p.start <= now) {
            if let Some(p) = self.pending.take() {
                // It starts from the reference at its start time (the old trajectory
                // followed until then).
                let start = p.start;
                self.advance(start);
                self.activate(p, start);
            }
        }
        self.advance(now);
        (&self.pos, &self.vel)
    }

    /// Moves the reference along the active trajectory to absolute time `now`.
    fn advance(&mut self, now: f64) {
        if let Some(a) = &self.active {
            let t = now - a.start;
            let last = a.points.last().map(|p| p.t).unwrap_or(0.0);
            // the first point at or after t (times increase: validated)
            let (p0, p1) = match a.points.partition_point(|p| p.t < t) {
                k if k == a.points.len() => {
                    let end = a.points.last().unwrap_or(&a.from);
                    (end, end)
                }
                0 => (&a.from, &a.points[0]),
                k => (&a.points[k - 1], &a.points[k]),
            };
            for (k, &j) in a.map.iter().enumerate() {
                let (q, v) = interpolate(p0, p1, k, t);
                self.pos[j] = q.clamp(self.limits[j].lower, self.limits[j].upper);
                self.vel[j] = v;
            }
            if t >= last {
                self.vel.iter_mut().for_each(|v| *v = 0.0);
                self.active = None;
            }
        }
    }

    /// The current reference positions.
    pub fn reference(&self) -> &[f64] {
        &self.pos
    }
}

/// Spline between two waypoints for column `k` at time `t`.
fn interpolate(p0: &Waypoint, p1: &Waypoint, k: usize, t: f64) -> (f64, f64) {
    let q0 = p0.positions[k];
    let q1 = p1.positions[k];
    let dt = p1.t - p0.t;
    if dt <= 0.0 {
        return (q1, 0.0);
    }
    let s = ((t - p0.t) / dt).clamp(0.0, 1.0);
    let has_vel = !p0.velocities.is_empty() && !p1.velocities.is_empty();
    if !has_vel {
        return (q0 + s * (q1 - q0), (q1 - q0) / dt);
    }
    let v0 = p0.velocities[k];
    let v1 = p1.velocities[k];
    let has_acc = !p0.accelerations.is_empty() && !p1.accelerations.is_empty();
    if has_acc {
        // Quintic with boundary position, velocity, acceleration.
        let a0 = p0.accelerations[k];
        let a1 = p1.accelerations[k];
        let c0 = q0;
        let c1 = v0 * dt;
        let c2 = 0.5 * a0 * dt * dt;
        let h = q1 - q0 - v0 * dt - 0.5 * a0 * dt * dt;
        let hv = (v1 - v0 - a0 * dt) * dt;
        let ha = (a1 - a0) * dt * dt;
        let c3 = 10.0 * h - 4.0 * hv + 0.5 * ha;
        let c4 = -15.0 * h + 7.0 * hv - ha;
        let c5 = 6.0 * h - 3.0 * hv + 0.5 * ha;
        let q = c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))));
        let dq = (c1 + s * (2.0 * c2 + s * (3.0 * c3 + s * (4.0 * c4 + s * 5.0 * c5)))) / dt;
        return (q, dq);
    }
    // Cubic Hermite.
    let (s2, s3) = (s * s, s * s * s);
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    let q = h00 * q0 + h10 * dt * v0 + h01 * q1 + h11 * dt * v1;
    let dh00 = 6.0 * s2 - 6.0 * s;
    let dh10 = 3.0 * s2 - 4.0 * s + 1.0;
    let dh01 = -6.0 * s2 + 6.0 * s;
    let dh11 = 3.0 * s2 - 2.0 * s;
    let dq = (dh00 * q0 + dh10 * dt * v0 + dh01 * q1 + dh11 * dt * v1) / dt;
    (q, dq)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> Vec<JointLimit> {
        vec![
            JointLimit::new("a", -1.0, 1.0, 1.0),
            JointLimit::new("b", 0.0, 0.5, 0.2),
        ]
    }
    fn wp(t: f64, p: &[f64]) -> Waypoint {
        Waypoint {
            t,
            positions: p.to_vec(),
            ..Default::default()
        }
    }
    fn names(n: &[&str]) -> Vec<String> {
        n.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn follows_points_and_holds_at_the_end() {
        let mut f = TrajectoryFollower::new(limits(), &[0.0, 0.0]);
        let t = f
            .validate(
                &names(&["a", "b"]),
                vec![wp(1.0, &[0.5, 0.2]), wp(2.0, &[1.0, 0.4])],
                None,
            )
            .unwrap();
        f.accept(t, 10.0);
        assert!((f.sample(10.5).0[0] - 0.25).abs() < 1e-12);
        assert!((f.sample(11.5).0[1] - 0.3).abs() < 1e-12);
        let (p, v) = f.sample(13.0);
        assert_eq!(p, &[1.0, 0.4]);
        assert_eq!(v, &[0.0, 0.0]);
        assert!(!f.is_moving());
    }

    #[test]
    fn cubic_hits_waypoints_with_their_velocities() {
        let mut f = TrajectoryFollower::new(limits(), &[0.0, 0.0]);
        let p = Waypoint {
            t: 1.0,
            positions: vec![0.5],
            velocities: vec![0.3],
            accelerations: vec![],
        };
        let q = Waypoint {
            t: 2.0,
            positions: vec![0.8],
            velocities: vec![0.0],
            accelerations: vec![],
        };
        let t = f.validate(&names(&["a"]), vec![p, q], None).unwrap();
        f.accept(t, 0.0);
        let (pos, vel) = f.sample(1.0);
        assert!((pos[0] - 0.5).abs() < 1e-12 && (vel[0] - 0.3).abs() < 1e-12);
        assert!((f.sample(2.0).0[0] - 0.8).abs() < 1e-12);
    }

    #[test]
    fn new_trajectory_replaces_the_old_one_from_the_current_state() {
        let mut f = TrajectoryFollower::new(limits(), &[0.0, 0.0]);
        let t = f
            .validate(&names(&["a"]), vec![wp(2.0, &[1.0])], None)
            .unwrap();
        f.accept(t, 0.0);
        let mid = f.sample(1.0).0[0];
        assert!((mid - 0.5).abs() < 1e-12);
        let t2 = f
            .validate(&names(&["a"]), vec![wp(1.0, &[-1.0])], None)
            .unwrap();
        f.accept(t2, 1.0);
        assert!(
            (f.sample(1.0).0[0] - mid).abs() < 1e-9,
            "continuous at the switch"
        );
        assert!((f.sample(2.0).0[0] + 1.0).abs() < 1e-12);
    }

    #[test]
    fn replacement_starts_from_the_reference_at_the_switch_time() {
        // sampled at 10.0, replaced at 10.5: the new segment starts from the reference at
        // 10.5 (0.25), not from the last sample (0.0), so the motion stays continuous
        let mut f = TrajectoryFollower::new(limits(), &[0.0, 0.0]);
        let t = f
            .validate(&names(&["a"]), vec![wp(2.0, &[1.0])], None)
            .unwrap();
        f.accept(t, 10.0);
        f.sample(10.0);
        let t2 = f
            .validate(&names(&["a"]), vec![wp(1.0, &[0.25])], None)
            .unwrap();
        f.accept(t2, 10.5);
        let just_after = f.sample(10.5001).0[0];
        assert!((just_after - 0.25).abs() < 1e-3, "{just_after}");
        // the same for a trajectory that waited for its start time
        let mut g = TrajectoryFollower::new(limits(), &[0.0, 0.0]);
        let t = g
            .validate(&names(&["a"]), vec![wp(2.0, &[1.0])], None)
            .unwrap();
        g.accept(t, 10.0);
        let t2 = g
            .validate(&names(&["a"]), vec![wp(1.0, &[0.25])], Some(10.5))
            .unwrap();
        g.accept(t2, 10.1);
        g.sample(10.4);
        let just_after = g.sample(10.5001).0[0];
        assert!((just_after - 0.25).abs() < 1e-3, "{just_after}");
    }

    #[test]
    fn a_resend_after_a_queued_start_continues_the_queued_trajectory() {
        // A streaming executor queues a replacement starting at 10.5, then re-sends it; the
        // re-send arrives at 10.52, before anything sampled the follower after 10.5. The
        // reference must be the one the queued trajectory gives, not the old one's at 10.52
        // relabelled as 10.5 (which jumps the velocity).
        let old = || vec![wp(2.0, &[1.0])];
        let new = || vec![wp(0.6, &[0.3]), wp(1.0, &[0.2])];
        let mut f = TrajectoryFollower::new(limits(), &[0.0, 0.0]);
        let mut g = f.clone();
        for x in [&mut f, &mut g] {
            let t = x.validate(&names(&["a"]), old(), Some(10.0)).unwrap();
            x.accept(t, 10.0);
            x.sample(10.4);
            let t = x.validate(&names(&["a"]), new(), Some(10.5)).unwrap();
            x.accept(t, 10.45);
        }
        // f is sampled between the start and the re-send, g is not
        f.sample(10.51);
        for x in [&mut f, &mut g] {
            let t = x.validate(&names(&["a"]), new(), Some(10.5)).unwrap();
            x.accept(t, 10.52);
        }
        for t in [10.53, 10.6, 10.9] {
            let (a, b) = (f.sample(t).0[0], g.sample(t).0[0]);
            assert!((a - b).abs() < 1e-12, "at {t}: {a} vs {b}");
        }
        assert!(!g.is_moving() || g.pending.is_none());
    }

    #[test]
    fn future_start_waits_and_empty_trajectory_cancels() {
        let mut f = TrajectoryFollower::new(limits(), &[0.0, 0.0]);
        let t = f
            .validate(&names(&["a"]), vec![wp(1.0, &[1.0])], Some(5.0))
            .unwrap();
        f.accept(t, 0.0);
        assert_eq!(f.sample(4.0).0[0], 0.0);
        assert!((f.sample(5.5).0[0] - 0.5).abs() < 1e-12);
        let cancel = f.validate(&[], vec![], None).unwrap();
        f.accept(cancel, 5.5);
        assert!(!f.is_moving());
        assert!((f.sample(7.0).0[0] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn bad_trajectories_are_rejected_with_a_reason() {
        let f = TrajectoryFollower::new(limits(), &[0.0, 0.0]);
        assert!(matches!(
            f.validate(&names(&["c"]), vec![wp(1.0, &[0.0])], None),
            Err(TrajectoryError::UnknownJoint(..))
        ));
        assert!(matches!(
            f.validate(&names(&["a", "a"]), vec![wp(1.0, &[0.0, 0.0])], None),
            Err(TrajectoryError::DuplicateJoint(_))
        ));
        assert!(matches!(
            f.validate(&names(&["a"]), vec![wp(1.0, &[f64::NAN])], None),
            Err(TrajectoryError::NotFinite { .. })
        ));
        assert!(matches!(
            f.validate(&names(&["a"]), vec![wp(1.0, &[0.0]), wp(1.0, &[0.1])], None),
            Err(TrajectoryError::TimeNotIncreasing { .. })
        ));
        assert!(matches!(
            f.validate(&names(&["b"]), vec![wp(1.0, &[0.9])], None),
            Err(TrajectoryError::OutOfLimits { .. })
        ));
        assert!(matches!(
            f.validate(&names(&["a", "b"]), vec![wp(1.0, &[0.0])], None),
            Err(TrajectoryError::Length { .. })
        ));
        assert!(matches!(
            f.validate(&names(&["a"]), vec![], None),
            Err(TrajectoryError::NoPoints)
        ));
    }
}
