//! Synthetic ROS4HRI (REP 155) streams for receivers of every size: what a body detector
//! such as `hri_fullbody` publishes for scripted people — the tracked ids, each body's
//! `BodyPosture` and its `body_<id>` / `head_<id>` frames on `/tf` — with seeded label
//! errors and frame noise, and the truth to score the estimator against.
//!
//! Heights come from anthropometry as fractions of stature S (Drillis and Contini, 1966, the
//! figures Winter's *Biomechanics and Motor Control of Human Movement* tabulates): standing
//! eye height 0.936 S (so the head frame, at the eyes, is 0.064 S below the vertex: 0.11 m
//! for 1.7 m), seated eye height above the seat 0.45 S, and the body frame at about the
//! hips, 0.53 S standing (only its horizontal position is used). A lying body's frames are a
//! bed height plus 0.1 m.
//!
//! A detector does not label a transition cleanly: in the first half it keeps the old
//! posture's label, in the second it gives the new one; and `label_error` of its frames carry
//! a random wrong label (or OTHER).

use hsr_handover_msgs::{
    builtin_interfaces::Time,
    geometry_msgs::{Transform, TransformStamped},
    hri_msgs::{BodyPosture, IdsList},
    std_msgs::Header,
    tf2_msgs::TFMessage,
};

use crate::{perception::posture::Posture, perception::scenario::Span, rng::Rng};

/// One scripted person.
#[derive(Debug, Clone, PartialEq)]
pub struct Person {
    pub id: String,
    pub stature: f64,
    /// Seat height (m): a low chair 0.38, a chair 0.45, a wheelchair 0.5.
    pub seat: f64,
    /// Bed height (m) when lying.
    pub bed: f64,
    /// Position in `odom` (m).
    pub position: [f64; 2],
    /// Posture timeline (`standing`, `sitting`, `lying`, `transition`, `absent`).
    pub spans: Vec<Span>,
}

/// A ROS4HRI scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyScenario {
    pub name: &'static str,
    pub description: &'static str,
    pub people: Vec<Person>,
    /// The receiver (whose posture is scored).
    pub receiver: String,
    pub rate_hz: f64,
    /// Share of frames with a wrong label.
    pub label_error: f64,
    /// Frame position noise (m, 1 sigma).
    pub frame_noise: f64,
    pub seed: u64,
}

/// What the detector publishes at one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyFrame {
    pub t: f64,
    pub tracked: IdsList,
    pub postures: Vec<(String, BodyPosture)>,
    pub tf: TFMessage,
}

fn span(start: f64, end: f64, label: &str) -> Span {
    Span {
        start,
        end,
        label: label.into(),
    }
}

fn label_at(spans: &[Span], t: f64) -> Option<(usize, &Span)> {
    spans
        .iter()
        .enumerate()
        .find(|(_, s)| t >= s.start && t < s.end)
}

fn code(p: Posture) -> u8 {
    match p {
        Posture::Standing => BodyPosture::STANDING,
        Posture::Sitting => BodyPosture::SITTING,
        Posture::Lying => BodyPosture::LAYING,
        Posture::Unknown => BodyPosture::OTHER,
    }
}

impl Person {
    /// The posture of the span at or around `t`: in a transition, the one before it for the
    /// first half and the one after for the second.
    fn posture(&self, t: f64) -> Option<Posture> {
        let (i, s) = label_at(&self.spans, t)?;
        if s.label == "absent" {
            return None;
        }
        if s.label != "transition" {
            return s.label.parse().ok();
        }
        let k = if t < (s.start + s.end) / 2.0 {
            i.checked_sub(1)?
        } else {
            i + 1
        };
        self.spans.get(k)?.label.parse().ok()
    }

    /// Heights of the body and head frames (m) in a posture.
    fn heights(&self, p: Posture) -> (f64, f64) {
        let s = self.stature;
        match p {
            Posture::Standing | Posture::Unknown => (0.53 * s, 0.936 * s),
            Posture::Sitting => (self.seat + 0.12 * s, self.seat + 0.45 * s),
            Posture::Lying => (self.bed + 0.1, self.bed + 0.1),
        }
    }
}

impl BodyScenario {
    pub fn duration(&self) -> f64 {
        self.people
            .iter()
            .flat_map(|p| p.spans.last().map(|s| s.end))
            .fold(0.0, f64::max)
    }

    /// The receiver's truth, for [`crate::perception::scoring::Truth::from_spans`].
    pub fn receiver_spans(&self) -> &[Span] {
        self.people
            .iter()
            .find(|p| p.id == self.receiver)
            .map(|p| p.spans.as_slice())
            .unwrap_or(&[])
    }

    /// Every frame, stamped from `t = 0` (s).
    pub fn frames(&self) -> Vec<BodyFrame> {
        let mut rng = Rng::new(self.seed);
        let n = (self.duration() * self.rate_hz).floor() as usize;
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            let t = k as f64 / self.rate_hz;
            let stamp = Time::from_secs_f64(t);
            let mut ids = vec![];
            let mut postures = vec![];
            let mut transforms = vec![];
            for p in &self.people {
                let Some(posture) = p.posture(t) else {
                    continue;
                };
                ids.push(p.id.clone());
                let mut label = code(posture);
                if rng.uniform() < self.label_error {
                    label = (rng.uniform() * 5.0).floor().min(4.0) as u8;
                }
                postures.push((
                    p.id.clone(),
                    BodyPosture {
                        header: Header::new("", stamp),
                        posture: label,
                    },
                ));
                let (body_z, head_z) = p.heights(posture);
                let mut noisy = |v: f64| v + self.frame_noise * rng.normal();
                let frame = |child: String, xyz: [f64; 3]| {
                    let mut tr = Transform::default();
                    (tr.translation.x, tr.translation.y, tr.translation.z) =
                        (xyz[0], xyz[1], xyz[2]);
                    tr.rotation.w = 1.0;
                    TransformStamped {
                        header: Header::new("odom", stamp),
                        child_frame_id: child,
                        transform: tr,
                    }
                };
                let (x, y) = (p.position[0], p.position[1]);
                transforms.push(frame(
                    format!("body_{}", p.id),
                    [noisy(x), noisy(y), noisy(body_z)],
                ));
                transforms.push(frame(
                    format!("head_{}", p.id),
                    [noisy(x), noisy(y), noisy(head_z)],
                ));
            }
            out.push(BodyFrame {
                t,
                tracked: IdsList {
                    header: Header::new("", stamp),
                    ids,
                },
                postures,
                tf: TFMessage { transforms },
            });
        }
        out
    }
}

fn person(id: &str, stature: f64, seat: f64, x: f64, spans: Vec<Span>) -> Person {
    Person {
        id: id.into(),
        stature,
        seat,
        bed: 0.5,
        position: [x, 0.05],
        spans,
    }
}

/// The ROS4HRI scenarios: a child, a tall adult, a wheelchair user, two bodies, a body lost
/// and found; at 15 Hz, 3 % wrong labels, 2 cm frame noise.
pub fn all() -> Vec<BodyScenario> {
    let base = |name, description, people: Vec<Person>, seed| BodyScenario {
        name,
        description,
        receiver: people[0].id.clone(),
        people,
        rate_hz: 15.0,
        label_error: 0.03,
        frame_noise: 0.02,
        seed,
    };
    vec![
        base(
            "ros4hri_child",
            "a child of 1.20 m stands, sits on a low chair, stands again",
            vec![person(
                "c1",
                1.2,
                0.38,
                1.1,
                vec![
                    span(0.0, 15.0, "standing"),
                    span(15.0, 16.5, "transition"),
                    span(16.5, 30.0, "sitting"),
                    span(30.0, 31.5, "transition"),
                    span(31.5, 45.0, "standing"),
                ],
            )],
            271,
        ),
        base(
            "ros4hri_tall_adult",
            "an adult of 1.95 m stands, then lies down on a bed",
            vec![person(
                "t1",
                1.95,
                0.45,
                1.4,
                vec![
                    span(0.0, 20.0, "standing"),
                    span(20.0, 22.5, "transition"),
                    span(22.5, 40.0, "lying"),
                ],
            )],
            272,
        ),
        base(
            "ros4hri_wheelchair",
            "a wheelchair user (seat 0.50 m, stature 1.65 m) seated throughout",
            vec![person(
                "w1",
                1.65,
                0.5,
                1.2,
                vec![span(0.0, 40.0, "sitting")],
            )],
            273,
        ),
        base(
            "ros4hri_two_bodies",
            "a standing receiver at 1.2 m and a seated bystander at 2.3 m",
            vec![
                person("r1", 1.75, 0.45, 1.2, vec![span(0.0, 30.0, "standing")]),
                person("b2", 1.6, 0.45, 2.3, vec![span(0.0, 30.0, "sitting")]),
            ],
            274,
        ),
        base(
            "ros4hri_lost_and_found",
            "a seated receiver leaves the detector's view for 5 s and comes back, same id",
            vec![person(
                "l1",
                1.7,
                0.45,
                1.3,
                vec![
                    span(0.0, 15.0, "sitting"),
                    span(15.0, 20.0, "absent"),
                    span(20.0, 35.0, "sitting"),
                ],
            )],
            275,
        ),
    ]
}

/// The stature each scenario's receiver should be given: known for those seen standing.
pub fn expected_stature(s: &BodyScenario) -> Option<f64> {
    let r = s.people.iter().find(|p| p.id == s.receiver)?;
    r.spans
        .iter()
        .any(|sp| sp.label == "standing")
        .then_some(r.stature)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::{
        estimation::{ContextEstimator, EstimatorParams},
        ros4hri::Bodies,
        scoring::{score, Truth},
    };

    /// Frames per `BodyPosture` value in a stream (how many labels the errors changed).
    fn label_counts(frames: &[BodyFrame]) -> std::collections::BTreeMap<u8, usize> {
        let mut m = std::collections::BTreeMap::new();
        for f in frames {
            for (_, p) in &f.postures {
                *m.entry(p.posture).or_default() += 1;
            }
        }
        m
    }

    /// Each ROS4HRI scenario through `Bodies` and the estimator on `input: ros4hri` (no
    /// boxes), as the node feeds them: posture right on >= 99 % of all scored frames (each
    /// scenario >= 98.5 %: the frames before a body's first report, 0.13 s at 15 Hz, are
    /// scored too), no change that did not happen, every true change reported, stature
    /// within 5 cm for a receiver seen standing (unknown for one who never stood), the
    /// receiver the nearest body, a lost receiver unknown at once and found again.
    /// Measured 2026-12-22: 99.68, 99.64, 99.67, 99.56, 98.86 % (lost and found: two
    /// acquisitions); 99.49 % pooled; statures within 1.2 mm. The synthesis and the
    /// estimator use the same anthropometric eye-height fraction, so the stature figure
    /// checks robustness to label errors and frame noise, not the anthropometry.
    #[test]
    fn ros4hri_scenarios_meet_the_criteria() {
        let (mut scored, mut correct) = (0, 0);
        for s in all() {
            let mut est = ContextEstimator::new(EstimatorParams {
                use_2d: false,
                use_3d: false,
                use_ros4hri: true,
                robot_frame: "odom".into(),
                ..EstimatorParams::default()
            })
            .unwrap();
            let p = EstimatorParams::default().ros4hri;
            let mut bodies = Bodies::default();
            let mut samples = vec![];
            let mut ids = std::collections::BTreeSet::new();
            let mut last = None;
            let frames = s.frames();
            for f in &frames {
                bodies.set_tracked(&f.tracked);
                for (id, m) in &f.postures {
                    bodies.set_posture(id, m);
                }
                bodies.add_tf(&f.tf, false);
                let u = est
                    .update_bodies(f.t, &bodies.bodies(f.t, "odom", &p))
                    .unwrap();
                samples.push((f.t, u.estimate.posture));
                if let Some(id) = &u.estimate.receiver_id {
                    ids.insert(id.clone());
                }
                last = Some(u.estimate);
            }
            let truth = Truth::from_spans(s.receiver_spans()).unwrap();
            let sc = score(&truth, &samples);
            let last = last.unwrap();
            println!(
                "{}: {:.2} % of {} frames, stature {:?} (true {:?}), receivers {ids:?}, labels {:?}",
                s.name,
                100.0 * sc.accuracy(),
                sc.scored,
                last.stature,
                expected_stature(&s),
                label_counts(&frames)
            );
            assert!(sc.accuracy() >= 0.985, "{}: {:.4}", s.name, sc.accuracy());
            (scored, correct) = (scored + sc.scored, correct + sc.correct);
            let spurious: usize = sc.spurious_initial
                + sc.changes
                    .iter()
                    .map(|c| c.reported_changes.saturating_sub(1))
                    .sum::<usize>();
            assert_eq!(spurious, 0, "{}: {sc:?}", s.name);
            assert!(
                sc.changes.iter().all(|c| c.latency.is_some()),
                "{}: {sc:?}",
                s.name
            );
            match expected_stature(&s) {
                Some(h) => {
                    let got = last.stature.unwrap_or(f64::NAN);
                    assert!((got - h).abs() <= 0.05, "{}: stature {got} for {h}", s.name);
                }
                None => assert_eq!(last.stature, None, "{}", s.name),
            }
            assert_eq!(
                ids.into_iter().collect::<Vec<_>>(),
                vec![s.receiver.clone()],
                "{}",
                s.name
            );
        }
        let pooled = correct as f64 / scored as f64;
        println!("pooled: {:.2} % of {scored} frames", 100.0 * pooled);
        assert!(pooled >= 0.99, "pooled {pooled:.4}");
    }
}
