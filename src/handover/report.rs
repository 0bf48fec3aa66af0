//! What an operator looks at after hand-overs: `handover report BAG` reads a bag the suite
//! recorded and writes one self-contained HTML page (inline SVG, no network) with a section
//! per hand-over goal — the timeline of its phases and the receiver's posture, the hand's
//! distance to the hand-over point and its separation from the receiver, the hand's speed
//! against what speed and separation monitoring allows there, the wrist force change and
//! the release detector's statistic with the moment it fired, the gripper, and the result.
//!
//! Everything comes from the bag: the action's feedback (`/handover/execute/_action/feedback`,
//! 20 Hz: phase, posture, distance, force change, statistic) places each goal; the joint
//! states and wheel odometry give the hand (forward kinematics); the receiver context gives
//! the receiver (in `base_footprint`, taken to `odom` with the base pose of its time); the
//! gripper's commands and joint; the goal's episode (`/handover/episodes`) its result line.
//! Times are seconds since the goal's first feedback.

use std::collections::BTreeMap;

use hsr_handover_msgs::{
    hsr_handover_msgs::{
        ExecuteHandoverFeedback as F, ExecuteHandoverFeedbackMessage, ExecuteHandoverResult,
        HandoverEpisode, ReceiverContext,
    },
    nav_msgs::Odometry,
    sensor_msgs::JointState,
    trajectory_msgs::JointTrajectory,
};
use nalgebra::{Vector2, Vector3};

use super::events::GRIPPER_JOINT;
use crate::{
    io::{
        bag::{BagError, BagReader},
        plot::{Figure, Panel, Series},
    },
    motion::{
        kinematics::{base_pose, whole_body, HsrKinematics, ARM_JOINTS},
        limiters::SpeedSeparation,
    },
};

/// The topics a report reads.
pub const FEEDBACK_TOPIC: &str = "/handover/execute/_action/feedback";
const EPISODES: &str = "/handover/episodes";
const JOINT_STATES: &str = "/joint_states";
const ODOMETRY: &str = "/omni_base_controller/wheel_odom";
const CONTEXT: &str = "/handover/receiver_context";
const GRIPPER_COMMANDS: &str = "/gripper_controller/joint_trajectory";

/// Seconds of the bag shown before a goal's first feedback and after its end.
const MARGIN: f64 = 0.5;

/// One hand-over goal as the bag saw it (times: s since its first feedback).
#[derive(Debug, Clone, Default)]
pub struct Trace {
    pub goal_id: String,
    /// Bag time of its first feedback (s since the bag's start).
    pub start: f64,
    /// How long it ran (to its episode, or its last feedback).
    pub duration: f64,
    /// Phase changes `(t, phase)`, the first at 0.
    pub phases: Vec<(f64, u8)>,
    /// Posture changes `(t, ReceiverContext::POSTURE_*)`.
    pub postures: Vec<(f64, u8)>,
    pub distance_to_point: Vec<(f64, f64)>,
    /// The hand's horizontal distance to the receiver's body (m).
    pub separation: Vec<(f64, f64)>,
    pub hand_speed: Vec<(f64, f64)>,
    /// What speed and separation monitoring allows where the hand is (m/s).
    pub speed_allowed: Vec<(f64, f64)>,
    pub force_change: Vec<(f64, f64)>,
    pub statistic: Vec<(f64, f64)>,
    /// When the release detector fired: the phase became RELEASING.
    pub fired_at: Option<f64>,
    /// The gripper joint (rad) and its commands `(t, target)`.
    pub gripper: Vec<(f64, f64)>,
    pub gripper_commands: Vec<(f64, f64)>,
    pub episode: Option<HandoverEpisode>,
}

/// Why no report was made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Bag(#[from] BagError),
    #[error("{0} has no hand-over goal: no {FEEDBACK_TOPIC} messages (was it recorded with `handover demo` or `handover bag record`?)")]
    NoGoals(String),
    #[error("plot: {0}")]
    Plot(#[from] crate::io::plot::PlotError),
}

fn hex(id: &[u8; 16]) -> String {
    id.iter().map(|b| format!("{b:02x}")).collect()
}

/// Messages of `topic` as `(bag time s, message)`; a topic that is absent or does not
/// decode gives none (the report shows what there is). Messages that do not decode are
/// counted in `skipped`.
fn read<T: hsr_handover_msgs::RosMessage + serde::de::DeserializeOwned>(
    bag: &BagReader,
    topic: &str,
    skipped: &mut usize,
) -> Vec<(f64, T)> {
    let t0 = bag.start_time_ns();
    let Ok(messages) = bag.topic_messages(topic) else {
        return Vec::new();
    };
    messages
        .filter_map(
            |m| match m.and_then(|m| m.decode::<T>().map(|v| (m.log_time_ns, v))) {
                Ok((t, v)) => Some((t.saturating_sub(t0) as f64 * 1e-9, v)),
                Err(_) => {
                    *skipped += 1;
                    None
                }
            },
        )
        .collect()
}

fn yaw(q: &hsr_handover_msgs::geometry_msgs::Quaternion) -> f64 {
    (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z))
}

/// The last value at or before `t` of a time-ordered series.
fn at<T: Copy>(series: &[(f64, T)], t: f64) -> Option<T> {
    let i = series.partition_point(|(s, _)| *s <= t);
    i.checked_sub(1).map(|i| series[i].1)
}

/// Every hand-over goal of the bag, in the order they started, and how many messages did
/// not decode.
pub fn traces(
    bag: &BagReader,
    kin: &HsrKinematics,
    speed: &SpeedSeparation,
) -> Result<(Vec<Trace>, usize), ReportError> {
    let mut skipped = 0;
    let feedback: Vec<(f64, ExecuteHandoverFeedbackMessage)> =
        read(bag, FEEDBACK_TOPIC, &mut skipped);
    if feedback.is_empty() {
        return Err(ReportError::NoGoals(bag.path().display().to_string()));
    }
    let episodes: Vec<(f64, HandoverEpisode)> = read(bag, EPISODES, &mut skipped);
    let states: Vec<(f64, JointState)> = read(bag, JOINT_STATES, &mut skipped);
    let odom: Vec<(f64, [f64; 3])> = read::<Odometry>(bag, ODOMETRY, &mut skipped)
        .into_iter()
        .map(|(t, o)| {
            let p = &o.pose.pose;
            (t, [p.position.x, p.position.y, yaw(&p.orientation)])
        })
        .collect();
    let contexts: Vec<(f64, ReceiverContext)> = read(bag, CONTEXT, &mut skipped);
    let commands: Vec<(f64, JointTrajectory)> = read(bag, GRIPPER_COMMANDS, &mut skipped);

    // the goals, by their first feedback
    let mut goals: BTreeMap<String, (f64, f64)> = BTreeMap::new();
    for (t, f) in &feedback {
        let e = goals.entry(hex(&f.goal_id.uuid)).or_insert((*t, *t));
        e.1 = e.1.max(*t);
    }
    let mut order: Vec<(String, f64, f64)> =
        goals.into_iter().map(|(k, (a, b))| (k, a, b)).collect();
    order.sort_by(|a, b| a.1.total_cmp(&b.1));

    // the receiver in odom over time (their context is in base_footprint)
    let receivers: Vec<(f64, Option<Vector2<f64>>)> = contexts
        .iter()
        .map(|(t, c)| {
            let known = c.posture != ReceiverContext::POSTURE_UNKNOWN
                && c.receiver_position.x.is_finite()
                && c.receiver_position.y.is_finite();
            let r = known.then(|| {
                let base = at(&odom, *t).unwrap_or([0.0; 3]);
                let p = base_pose(&base).transform_point(&nalgebra::Point3::new(
                    c.receiver_position.x,
                    c.receiver_position.y,
                    0.0,
                ));
                p.coords.xy()
            });
            (*t, r)
        })
        .collect();
    // the hand in odom at every joint state
    let hands: Vec<(f64, Vector3<f64>, Option<f64>)> = states
        .iter()
        .filter_map(|(t, js)| {
            let pos = |name: &str| {
                js.name
                    .iter()
                    .position(|n| n == name)
                    .and_then(|i| js.position.get(i).copied())
            };
            let mut arm = [0.0; 5];
            for (a, n) in arm.iter_mut().zip(ARM_JOINTS) {
                *a = pos(n)?;
            }
            let base = at(&odom, *t)?;
            let hand = kin.hand_pose(&whole_body(base, arm)).translation.vector;
            Some((*t, hand, pos(GRIPPER_JOINT)))
        })
        .collect();

    let mut out = Vec::new();
    for (id, first, last) in order {
        let episode = episodes
            .iter()
            .rev()
            .find(|(_, e)| e.goal_id == id)
            .cloned();
        let end = episode.as_ref().map_or(last, |(t, _)| t.max(last));
        let (from, to) = (first - MARGIN, end + MARGIN);
        let rel = |t: f64| t - first;
        let mut tr = Trace {
            goal_id: id.clone(),
            start: first,
            duration: end - first,
            episode: episode.map(|(_, e)| e),
            ..Trace::default()
        };
        for (t, f) in feedback.iter().filter(|(_, f)| hex(&f.goal_id.uuid) == id) {
            let f = &f.feedback;
            let x = rel(*t);
            if tr.phases.last().is_none_or(|(_, p)| *p != f.phase) {
                tr.phases.push((x, f.phase));
                if f.phase == F::RELEASING && tr.fired_at.is_none() {
                    tr.fired_at = Some(x);
                }
            }
            if tr.postures.last().is_none_or(|(_, p)| *p != f.posture) {
                tr.postures.push((x, f.posture));
            }
            tr.distance_to_point.push((x, f.distance_to_handover_point));
            tr.force_change.push((x, f.force_change));
            tr.statistic.push((x, f.detector_statistic));
        }
        let window: Vec<&(f64, Vector3<f64>, Option<f64>)> = hands
            .iter()
            .filter(|(t, _, _)| *t >= from && *t <= to)
            .collect();
        for (k, (t, hand, gripper)) in window.iter().enumerate() {
            let x = rel(*t);
            if let Some(g) = gripper {
                tr.gripper.push((x, *g));
            }
            let receiver = at(&receivers, *t).flatten();
            let sep = receiver.map(|r| ((hand.xy() - r).norm() - speed.receiver_radius).max(0.0));
            if let Some(s) = sep {
                tr.separation.push((x, s));
            }
            // speed over 50 ms (the recorder's arrival times jitter)
            if let Some((t0, h0, _)) = k.checked_sub(5).map(|j| window[j]) {
                if t - t0 > 1e-3 {
                    tr.hand_speed.push((x, (hand - h0).norm() / (t - t0)));
                    tr.speed_allowed
                        .push((x, speed.allowed(sep.unwrap_or(f64::NAN))));
                }
            }
        }
        for (t, c) in commands.iter().filter(|(t, _)| *t >= from && *t <= to) {
            let target = c
                .joint_names
                .iter()
                .position(|n| n == GRIPPER_JOINT)
                .and_then(|i| c.points.last().and_then(|p| p.positions.get(i).copied()));
            if let Some(g) = target {
                tr.gripper_commands.push((rel(*t), g));
            }
        }
        out.push(tr);
    }
    Ok((out, skipped))
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn secs(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.2} s")
    } else {
        "–".into()
    }
}

/// The result line of a goal (from its episode).
pub fn result_line(t: &Trace) -> String {
    match &t.episode {
        Some(e) => {
            let p = &e.handover_point;
            format!(
                "{} ({}) — {}, hand-over point ({:.3}, {:.3}, {:.3}) m, approach {}, reach {}, pull to release {}, total {}",
                ExecuteHandoverResult::outcome_name(e.outcome),
                e.reason,
                ReceiverContext::posture_name(e.context.posture),
                p.x,
                p.y,
                p.z,
                secs(e.approach_time),
                secs(e.reach_time),
                secs(e.release_delay),
                secs(e.total_time)
            )
        }
        None => "no episode in the bag (the goal had not ended when the recording stopped)".into(),
    }
}

const PHASE_COLOURS: [&str; 5] = ["#bbbbbb", "#1f77b4", "#ff7f0e", "#d62728", "#2ca02c"];
const POSTURE_COLOURS: [&str; 4] = ["#dddddd", "#9467bd", "#8c564b", "#17becf"];

/// The phase and posture timeline as SVG: two bars over `0..duration`.
fn timeline(t: &Trace) -> String {
    let (w, left, right) = (960.0, 110.0, 20.0);
    let span = (t.duration + MARGIN).max(1e-3);
    let x = |s: f64| left + (s.clamp(0.0, span) / span) * (w - left - right);
    let mut svg = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="86" class="timeline"><text x="4" y="22" font-size="13" font-family="sans-serif">phase</text><text x="4" y="56" font-size="13" font-family="sans-serif">posture</text>"#
    );
    let bar = |svg: &mut String,
               y: f64,
               items: &[(f64, u8)],
               name: &dyn Fn(u8) -> &'static str,
               colour: &dyn Fn(u8) -> &'static str| {
        for (k, (s, v)) in items.iter().enumerate() {
            let e = items.get(k + 1).map_or(span, |n| n.0);
            let (x0, x1) = (x(*s), x(e));
            svg.push_str(&format!(
                r#"<rect x="{x0:.1}" y="{y}" width="{:.1}" height="24" fill="{}"><title>{} from {s:.2} s</title></rect>"#,
                (x1 - x0).max(0.5),
                colour(*v),
                name(*v)
            ));
            if x1 - x0 > 60.0 {
                svg.push_str(&format!(
                    r#"<text x="{:.1}" y="{}" font-size="12" font-family="sans-serif" fill="white">{}</text>"#,
                    x0 + 4.0,
                    y + 16.0,
                    name(*v)
                ));
            }
        }
    };
    bar(&mut svg, 6.0, &t.phases, &F::phase_name, &|p| {
        PHASE_COLOURS[usize::from(p).min(4)]
    });
    bar(
        &mut svg,
        40.0,
        &t.postures,
        &ReceiverContext::posture_name,
        &|p| POSTURE_COLOURS[usize::from(p).min(3)],
    );
    svg.push_str(&format!(
        r#"<text x="{left}" y="80" font-size="11" font-family="sans-serif">0 s</text><text x="{:.1}" y="80" font-size="11" font-family="sans-serif" text-anchor="end">{span:.1} s</text></svg>"#,
        w - right
    ));
    svg
}

/// A vertical marker line at `t` over `[lo, hi]`.
fn marker(name: String, t: f64, lo: f64, hi: f64) -> Series {
    Series::faint(name, vec![(t, lo), (t, hi)])
}

/// Commands as a step line: each value holds until the next command (the last until `end`).
fn steps(commands: &[(f64, f64)], end: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(commands.len() * 2);
    for (i, &(t, v)) in commands.iter().enumerate() {
        let until = commands.get(i + 1).map_or(end.max(t), |n| n.0);
        out.push((t, v));
        out.push((until, v));
    }
    out
}

/// The plots of one goal (`None`: nothing was measured while it ran).
fn figure(t: &Trace) -> Option<Figure> {
    let time = "time since the goal (s)";
    let fired = |lo: f64, hi: f64| {
        t.fired_at
            .map(|f| marker(format!("fired at {f:.2} s"), f, lo, hi))
    };
    let mut distance = Panel::new("distance", time, "m").with(Series::line(
        "hand to hand-over point",
        t.distance_to_point.clone(),
    ));
    if !t.separation.is_empty() {
        distance = distance.with(Series::line(
            "hand to the receiver's body",
            t.separation.clone(),
        ));
    }
    let mut speed = Panel::new("hand speed", time, "m/s")
        .with(Series::line("measured", t.hand_speed.clone()))
        .with(Series::line(
            "allowed (speed and separation)",
            t.speed_allowed.clone(),
        ));
    let mut force = Panel::new("wrist force change", time, "N")
        .with(Series::line("force change", t.force_change.clone()));
    let top = |v: &[(f64, f64)]| {
        v.iter()
            .map(|p| p.1)
            .filter(|v| v.is_finite())
            .fold(1.0, f64::max)
    };
    let mut detector = Panel::new("release detector", time, "statistic / threshold")
        .with(Series::line("statistic", t.statistic.clone()));
    if detector.has_data() {
        // the threshold only beside a statistic (alone it would draw an empty goal)
        detector = detector.with(Series::faint(
            "threshold",
            vec![(0.0, 1.0), (t.duration, 1.0)],
        ));
    }
    if let Some(m) = fired(0.0, top(&t.statistic)) {
        detector = detector.with(m);
    }
    if let Some(m) = fired(0.0, top(&t.force_change)) {
        force = force.with(m);
    }
    if let Some(m) = fired(0.0, top(&t.hand_speed).min(1.0)) {
        speed = speed.with(m);
    }
    let mut gripper =
        Panel::new("gripper", time, "rad").with(Series::line(GRIPPER_JOINT, t.gripper.clone()));
    if !t.gripper_commands.is_empty() {
        gripper = gripper.with(Series::line(
            "commanded",
            steps(&t.gripper_commands, t.duration),
        ));
    }
    // a goal that only waited has no motion to show: its panels are left out
    let panels: Vec<Panel> = [distance, speed, force, detector, gripper]
        .into_iter()
        .filter(Panel::has_data)
        .collect();
    if panels.is_empty() {
        return None;
    }
    Some(panels.into_iter().fold(Figure::new("", 2), Figure::with))
}

/// The page: a summary table and one section per goal.
pub fn html(title: &str, traces: &[Trace], skipped: usize) -> Result<String, ReportError> {
    let mut page = format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{t}</title>
<style>body{{font-family:sans-serif;margin:24px;max-width:1000px}} table{{border-collapse:collapse}} td,th{{border:1px solid #ccc;padding:4px 8px;text-align:left}} section{{margin-top:32px}} .result{{font-weight:bold}}</style>
</head><body>
<h1>{t}</h1>
<p>{n} hand-over goal(s). Times are seconds since each goal's first feedback; the hand is
computed from the joint states and wheel odometry; the allowed speed is what speed and
separation monitoring allows where the hand is.{skip}</p>
<table><tr><th>#</th><th>goal</th><th>posture</th><th>result</th><th>approach</th><th>pull to release</th><th>total</th></tr>
"#,
        t = escape(title),
        n = traces.len(),
        skip = if skipped > 0 {
            format!(" {skipped} message(s) did not decode and are left out.")
        } else {
            String::new()
        }
    );
    for (k, t) in traces.iter().enumerate() {
        let (posture, outcome, approach, release, total) = match &t.episode {
            Some(e) => (
                ReceiverContext::posture_name(e.context.posture),
                ExecuteHandoverResult::outcome_name(e.outcome),
                secs(e.approach_time),
                secs(e.release_delay),
                secs(e.total_time),
            ),
            None => ("–", "running", "–".into(), "–".into(), "–".into()),
        };
        page.push_str(&format!(
            "<tr><td><a href=\"#goal-{id}\">{}</a></td><td><code>{}</code></td><td>{posture}</td><td>{outcome}</td><td>{approach}</td><td>{release}</td><td>{total}</td></tr>\n",
            k + 1,
            &t.goal_id[..8.min(t.goal_id.len())],
            id = t.goal_id
        ));
    }
    page.push_str("</table>\n");
    for (k, t) in traces.iter().enumerate() {
        let outcome = t.episode.as_ref().map_or("running", |e| {
            ExecuteHandoverResult::outcome_name(e.outcome)
        });
        page.push_str(&format!(
            "<section class=\"handover\" id=\"goal-{id}\" data-outcome=\"{outcome}\" data-fired-at=\"{fired}\" data-duration=\"{d:.3}\">\n<h2>{n}. {posture} — {outcome}</h2>\n<p class=\"result\">{line}</p>\n<p>goal <code>{id}</code>, from {start:.2} s into the bag</p>\n",
            id = t.goal_id,
            fired = t.fired_at.map_or(String::new(), |f| format!("{f:.3}")),
            d = t.duration,
            n = k + 1,
            posture = t
                .postures
                .last()
                .map_or("unknown", |p| ReceiverContext::posture_name(p.1)),
            line = escape(&result_line(t)),
            start = t.start
        ));
        page.push_str(&timeline(t));
        page.push('\n');
        match figure(t) {
            Some(f) => page.push_str(&f.to_svg()?),
            None => {
                page.push_str("<p>Nothing moved and no force was measured while this goal ran.</p>")
            }
        }
        page.push_str("\n</section>\n");
    }
    page.push_str("</body></html>\n");
    Ok(page)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_value_at_or_before_a_time() {
        let s = [(0.0, 1), (1.0, 2), (2.0, 3)];
        assert_eq!(at(&s, -1.0), None);
        assert_eq!(at(&s, 0.0), Some(1));
        assert_eq!(at(&s, 1.5), Some(2));
        assert_eq!(at(&s, 9.0), Some(3));
    }

    #[test]
    fn a_goal_that_only_waited_gets_a_section_without_plots() {
        let waited = Trace {
            goal_id: "ab".into(),
            duration: 2.0,
            phases: vec![(0.0, F::WAITING_FOR_RECEIVER)],
            distance_to_point: vec![(0.0, f64::NAN), (1.0, f64::NAN)],
            ..Trace::default()
        };
        assert!(figure(&waited).is_none());
        let page = html("t", &[waited], 0).unwrap();
        assert!(page.contains("Nothing moved"), "{page}");
        assert_eq!(page.matches("<section class=\"handover\"").count(), 1);
    }

    #[test]
    fn a_command_holds_until_the_next_one() {
        let s = steps(&[(1.0, 0.0), (2.0, 1.2)], 5.0);
        assert_eq!(s, vec![(1.0, 0.0), (2.0, 0.0), (2.0, 1.2), (5.0, 1.2)]);
        assert!(steps(&[], 5.0).is_empty());
    }

    #[test]
    fn a_timeline_names_its_phases_and_postures() {
        let t = Trace {
            duration: 8.0,
            phases: vec![
                (0.0, F::APPROACHING),
                (3.0, F::PRESENTING),
                (4.0, F::RELEASING),
                (4.1, F::RETRACTING),
            ],
            postures: vec![(0.0, ReceiverContext::POSTURE_SITTING)],
            ..Trace::default()
        };
        let svg = timeline(&t);
        for s in [
            "approaching",
            "presenting",
            "retracting",
            "sitting",
            "releasing from 4.00 s",
        ] {
            assert!(svg.contains(s), "{s}: {svg}");
        }
    }
}
