//! One hand-over as the robot did it, kept for learning from it: the
//! `hsr_handover_msgs/HandoverEpisode` the task emits when a goal ends.
//!
//! While a goal runs the task notes here what an episode needs beyond the result: the plan
//! it executed (its context, the policy's version, `omega` and the exploration draw), when it
//! presented, when and in which direction the receiver pulled and how hard, when the retreat
//! began, and an operator's rating. [`EpisodeLog`] keeps the last episodes that ended, so a
//! rating that comes later (`handover rate --last 4`) is published as a follow-up record of
//! the same goal.

use std::collections::VecDeque;

use nalgebra::Vector3;

use hsr_handover_msgs::{
    builtin_interfaces::Time,
    geometry_msgs::{Point, Vector3 as V3},
    hsr_handover_msgs::{ExecuteHandoverResult, HandoverEpisode, HandoverPlan, ReceiverContext},
    std_msgs::Header,
};

/// What an episode takes from the plan that was executed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlanFacts {
    pub context: ReceiverContext,
    pub policy_version: String,
    pub omega_labels: Vec<String>,
    pub omega: Vec<f64>,
    pub exploration: Vec<f64>,
}

impl PlanFacts {
    pub fn of(plan: &HandoverPlan) -> PlanFacts {
        PlanFacts {
            context: plan.context.clone(),
            policy_version: plan.policy_version.clone(),
            omega_labels: plan.omega_labels.clone(),
            omega: plan.omega.clone(),
            exploration: plan.exploration.clone(),
        }
    }
}

/// What the task notes about a running goal for its episode (times on the task's clock, s).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Notes {
    /// The last plan that was executed.
    pub plan: Option<PlanFacts>,
    /// The last time the object was presented.
    pub presented: Option<f64>,
    /// The detector's estimate of the pull's onset, and the pull's direction (unit, `odom`).
    pub pull_onset: Option<f64>,
    pub pull_direction: Option<Vector3<f64>>,
    /// The largest force change the detector saw from presenting on (N).
    pub peak_force: f64,
    pub retract_started: Option<f64>,
    pub rating: Option<u8>,
}

/// Checks a rating: [`HandoverEpisode::RATING_WORST`]..=[`HandoverEpisode::RATING_BEST`].
pub fn check_rating(rating: u8) -> Result<(), String> {
    if (HandoverEpisode::RATING_WORST..=HandoverEpisode::RATING_BEST).contains(&rating) {
        Ok(())
    } else {
        Err(format!(
            "a rating is {} (worst) to {} (best), got {rating}",
            HandoverEpisode::RATING_WORST,
            HandoverEpisode::RATING_BEST
        ))
    }
}

fn stamp(t: f64) -> Time {
    Time::from_secs_f64(t.max(0.0))
}

/// The episode of goal `id`, which ended at `now` with `result`.
pub fn episode(
    id: &str,
    notes: &Notes,
    result: &ExecuteHandoverResult,
    now: f64,
) -> HandoverEpisode {
    let plan = notes.plan.clone().unwrap_or_default();
    let nan = f64::NAN;
    let presented = notes.presented;
    let reach_time = match (presented, notes.pull_onset) {
        // a receiver who takes hold before it is presented reached at once
        (Some(p), Some(o)) => (o - p).max(0.0),
        _ => nan,
    };
    let handover_point = if presented.is_some() {
        result.handover_point
    } else {
        Point {
            x: nan,
            y: nan,
            z: nan,
        }
    };
    let d = notes.pull_direction.unwrap_or_else(Vector3::zeros);
    HandoverEpisode {
        header: Header::new(result.header.frame_id.clone(), stamp(now)),
        goal_id: id.to_string(),
        policy_version: plan.policy_version,
        context: plan.context,
        omega_labels: plan.omega_labels,
        omega: plan.omega,
        exploration: plan.exploration,
        handover_point,
        outcome: result.outcome,
        reason: result.reason.clone(),
        approach_time: result.approach_time,
        reach_time,
        release_delay: result.release_delay,
        retract_time: notes.retract_started.map_or(nan, |r| (now - r).max(0.0)),
        total_time: result.total_time,
        pull_direction: V3 {
            x: d.x,
            y: d.y,
            z: d.z,
        },
        peak_pull_force: notes.peak_force,
        rated: notes.rating.is_some(),
        rating: notes.rating.unwrap_or(0),
    }
}

/// The last episodes that ended, for ratings that come after the goal.
#[derive(Debug, Clone, Default)]
pub struct EpisodeLog {
    ended: VecDeque<HandoverEpisode>,
}

/// How many ended episodes a later rating can still reach.
pub const RATEABLE: usize = 32;

impl EpisodeLog {
    pub fn ended(&mut self, e: HandoverEpisode) {
        if self.ended.len() == RATEABLE {
            self.ended.pop_front();
        }
        self.ended.push_back(e);
    }

    /// Rates goal `goal_id` (empty: the last that ended): its episode again, rated, stamped
    /// `now`; or why not.
    pub fn rate(&mut self, goal_id: &str, rating: u8, now: f64) -> Result<HandoverEpisode, String> {
        check_rating(rating)?;
        let at = if goal_id.is_empty() {
            self.ended.len().checked_sub(1)
        } else {
            self.ended.iter().rposition(|e| e.goal_id == goal_id)
        };
        let Some(at) = at else {
            return Err(if goal_id.is_empty() {
                "no hand-over has ended yet to rate".to_string()
            } else {
                format!(
                    "no hand-over {goal_id:?} among the last {RATEABLE} that ended (ids: {})",
                    self.ended
                        .iter()
                        .map(|e| e.goal_id.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            });
        };
        let e = &mut self.ended[at];
        e.rated = true;
        e.rating = rating;
        e.header.stamp = stamp(now);
        Ok(e.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn result() -> ExecuteHandoverResult {
        ExecuteHandoverResult {
            outcome: ExecuteHandoverResult::HANDED_OVER,
            reason: "the receiver took the object".into(),
            header: Header::new("odom", Time::default()),
            handover_point: Point {
                x: 0.5,
                y: 0.1,
                z: 0.7,
            },
            approach_time: 3.0,
            release_delay: 0.1,
            total_time: 8.0,
            ..Default::default()
        }
    }

    #[test]
    fn an_episode_has_the_plan_the_times_and_the_pull() {
        let notes = Notes {
            plan: Some(PlanFacts {
                policy_version: "abc".into(),
                omega: vec![0.5, 3.0],
                ..Default::default()
            }),
            presented: Some(4.0),
            pull_onset: Some(4.6),
            pull_direction: Some(Vector3::new(1.0, 0.0, 0.0)),
            peak_force: 5.5,
            retract_started: Some(5.0),
            rating: None,
        };
        let e = episode("g1", &notes, &result(), 7.5);
        assert_eq!(e.goal_id, "g1");
        assert_eq!((e.policy_version.as_str(), e.omega.len()), ("abc", 2));
        assert!((e.reach_time - 0.6).abs() < 1e-12);
        assert!((e.retract_time - 2.5).abs() < 1e-12);
        assert_eq!((e.pull_direction.x, e.peak_pull_force), (1.0, 5.5));
        assert!(!e.rated);
        // never presented: no point, no reach
        let e = episode("g2", &Notes::default(), &result(), 1.0);
        assert!(e.handover_point.x.is_nan() && e.reach_time.is_nan() && e.retract_time.is_nan());
    }

    #[test]
    fn a_late_rating_rates_the_goal_again_and_bad_ones_are_refused() {
        let mut log = EpisodeLog::default();
        assert!(log
            .rate("", 3, 1.0)
            .unwrap_err()
            .contains("no hand-over has ended"));
        log.ended(episode("a", &Notes::default(), &result(), 1.0));
        log.ended(episode("b", &Notes::default(), &result(), 2.0));
        let e = log.rate("", 4, 3.0).unwrap();
        assert_eq!((e.goal_id.as_str(), e.rated, e.rating), ("b", true, 4));
        let e = log.rate("a", 2, 4.0).unwrap();
        assert_eq!((e.goal_id.as_str(), e.rating), ("a", 2));
        assert_eq!(e.header.stamp.sec, 4);
        assert!(log.rate("zz", 2, 5.0).unwrap_err().contains("ids: a, b"));
        assert!(log
            .rate("a", 9, 5.0)
            .unwrap_err()
            .contains("1 (worst) to 5 (best)"));
        for i in 0..40 {
            log.ended(episode(
                &format!("g{i}"),
                &Notes::default(),
                &result(),
                10.0,
            ));
        }
        assert!(log.rate("a", 3, 50.0).is_err(), "only the last 32");
    }
}
