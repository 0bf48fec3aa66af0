//! A planned motion sampled in time: the command at any instant (the same cubic Hermite
//! spline a joint_trajectory_controller interpolates with), the rolling-horizon window the
//! executor streams, and the point to stop at.

use super::JointPlan;
use crate::motion::kinematics::{HsrKinematics, WholeBody};

/// The commanded state of a plan `t` seconds after its start: cubic Hermite between the
/// points (positions and velocities), the first point before the start, the last one
/// (at rest) after the end.
pub fn sample(plan: &JointPlan, t: f64) -> (WholeBody, WholeBody) {
    let n = plan.t.len();
    if n == 0 {
        return (WholeBody::zeros(), WholeBody::zeros());
    }
    if t.is_nan() || t <= plan.t[0] {
        return (plan.q[0], plan.qd[0]);
    }
    if t >= plan.t[n - 1] {
        return (plan.q[n - 1], WholeBody::zeros());
    }
    // first point at or after t (exists: t < last)
    let k = plan.t.partition_point(|&tk| tk < t);
    let (t0, t1) = (plan.t[k - 1], plan.t[k]);
    let h = t1 - t0;
    let s = (t - t0) / h;
    let (s2, s3) = (s * s, s * s * s);
    let (q0, q1, v0, v1) = (plan.q[k - 1], plan.q[k], plan.qd[k - 1], plan.qd[k]);
    let q = q0 * (2.0 * s3 - 3.0 * s2 + 1.0)
        + v0 * (h * (s3 - 2.0 * s2 + s))
        + q1 * (-2.0 * s3 + 3.0 * s2)
        + v1 * (h * (s3 - s2));
    let qd = (q0 * (6.0 * s2 - 6.0 * s) + q1 * (-6.0 * s2 + 6.0 * s)) / h
        + v0 * (3.0 * s2 - 4.0 * s + 1.0)
        + v1 * (3.0 * s2 - 2.0 * s);
    (q, qd)
}

/// Indices of the points a rolling-horizon command sent `t` seconds after the plan's start
/// carries: the last point at or before `t` (so a controller that samples the message at
/// `t` interpolates on the planned path) through the last point at or before
/// `t + horizon`, and always the next one after it, so the window reaches past the horizon.
/// The plan's last point is included once the window gets there. Empty only for an empty
/// plan.
pub fn window(plan: &JointPlan, t: f64, horizon: f64) -> std::ops::Range<usize> {
    let n = plan.t.len();
    if n == 0 {
        return 0..0;
    }
    let first = plan.t.partition_point(|&tk| tk <= t).saturating_sub(1);
    let last = plan.t.partition_point(|&tk| tk <= t + horizon.max(0.0));
    first.min(n - 1)..(last + 1).min(n)
}

/// Where to stop from the commanded state `(q, qd)` within `stop_time` seconds at constant
/// deceleration: `q + qd · stop_time / 2`, clamped into the joint position limits. A
/// single trajectory point there, at rest, `stop_time` after now, makes a
/// joint_trajectory_controller's cubic spline decelerate linearly to zero.
pub fn stop_point(kin: &HsrKinematics, q: &WholeBody, qd: &WholeBody, stop_time: f64) -> WholeBody {
    let stop_time = if stop_time.is_finite() {
        stop_time.max(0.0)
    } else {
        0.0
    };
    kin.clamp_to_limits(&(q + qd * (0.5 * stop_time)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::executor::{
        fixtures::{carry, dmp, front_plan},
        plan_from, ExecutorConfig, MotionStart,
    };
    use nalgebra::Vector3;

    #[test]
    fn sample_hits_the_points_and_is_continuous() {
        let kin = HsrKinematics::default_model();
        let cfg = ExecutorConfig::default();
        let p = front_plan(&cfg, 8.0).unwrap();
        for k in [0, 1, p.t.len() / 2, p.t.len() - 1] {
            let (q, qd) = sample(&p, p.t[k]);
            assert!((q - p.q[k]).norm() < 1e-12, "point {k}");
            assert!((qd - p.qd[k]).norm() < 1e-9, "point {k}");
        }
        let (q_end, qd_end) = sample(&p, p.duration() + 1.0);
        assert_eq!(q_end, *p.q.last().unwrap());
        assert_eq!(qd_end, WholeBody::zeros());
        // densely sampled velocity stays within the joint limits (with the plan's margin)
        let lim = kin.limits();
        let mut t = 0.0;
        while t < p.duration() {
            let (_, qd) = sample(&p, t);
            for j in 0..8 {
                assert!(
                    qd[j].abs() <= lim[j].velocity * 1.0001,
                    "{} at {t}: {}",
                    lim[j].name,
                    qd[j]
                );
            }
            t += 0.0013;
        }
    }

    #[test]
    fn window_covers_the_horizon() {
        let cfg = ExecutorConfig::default();
        let p = front_plan(&cfg, 8.0).unwrap();
        let w = window(&p, 0.503, 0.5);
        assert!(p.t[w.start] <= 0.503 && p.t[w.start + 1] > 0.503);
        assert!(p.t[w.end - 1] > 1.003 && p.t[w.end - 2] <= 1.003);
        let tail = window(&p, p.duration() - 0.1, 0.5);
        assert_eq!(tail.end, p.t.len());
        assert_eq!(window(&p, -1.0, 0.5).start, 0);
    }

    #[test]
    fn replan_mid_motion_keeps_the_velocity_continuous() {
        let kin = HsrKinematics::default_model();
        let cfg = ExecutorConfig::default();
        let first = front_plan(&cfg, 8.0).unwrap();
        // switch where the hand is fastest
        let k_fast = (1..first.t.len())
            .max_by(|&a, &b| {
                let v = |k: usize| {
                    (first.hand[k] - first.hand[k - 1]).norm() / (first.t[k] - first.t[k - 1])
                };
                v(a).total_cmp(&v(b))
            })
            .unwrap();
        let t_switch = first.t[k_fast];
        let (q, qd) = sample(&first, t_switch);
        assert!(qd.norm() > 0.05, "moving at the switch: {qd}");
        let second = plan_from(
            &kin,
            &cfg,
            &MotionStart {
                q,
                qd,
                goal_from: Some(first.goal_odom),
            },
            &Vector3::new(0.40, 0.0, 0.75),
            None,
            &dmp(8.0),
        )
        .unwrap();
        assert_eq!(second.q[0], q);
        // the velocity just after the switch is close to the one before it
        let (_, qd_new) = sample(&second, cfg.dt);
        let lim = kin.limits();
        for j in 0..8 {
            let jump = (qd_new[j] - qd[j]).abs();
            assert!(
                jump <= 0.1 * lim[j].velocity,
                "{}: {} -> {}",
                lim[j].name,
                qd[j],
                qd_new[j]
            );
        }
        // and the new plan respects the limits everywhere
        assert!(second.peak_speed() <= cfg.speed.speed_far + 1e-9);
        for w in second.q.windows(2).zip(second.t.windows(2)) {
            let dq = (w.0[1] - w.0[0]) / (w.1[1] - w.1[0]);
            for j in 0..8 {
                assert!(dq[j].abs() <= lim[j].velocity + 1e-9, "{}", lim[j].name);
            }
        }
    }

    #[test]
    fn stop_point_decelerates_forward_within_limits() {
        let kin = HsrKinematics::default_model();
        let q = carry();
        let mut qd = WholeBody::zeros();
        qd[3] = 0.1;
        qd[4] = -0.4;
        let s = stop_point(&kin, &q, &qd, 0.2);
        assert!((s[3] - (q[3] + 0.01)).abs() < 1e-12);
        assert!((s[4] - (q[4] - 0.04)).abs() < 1e-12);
        let mut at_limit = q;
        at_limit[3] = 0.69;
        assert_eq!(stop_point(&kin, &at_limit, &qd, 0.2)[3], 0.69);
        assert_eq!(stop_point(&kin, &q, &qd, f64::NAN), q);
    }
}
