//! Synthetic ROS4HRI (REP 155) streams for receivers of every size: what a body detector
//! such as `hri_fullbody` publishes for scripted people — the tracked ids, each body's
//! `BodyPosture` and its `body_<id>`, `head_<id>`, `l_wrist_<id>`, `r_wrist_<id>` frames on
//! `/tf` — with seeded label errors and frame noise, the truth to score the estimator
//! against, and as bags ([`BodyScenario::write_bag`], `handover bag synth`).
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

use serde::{Deserialize, Serialize};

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
    /// From this time (s) the right hand is held out this far (m) toward the robot (the
    /// `odom` origin, where it starts); before it, and without, both hands hang by the
    /// sides.
    pub reach: Option<(f64, f64)>,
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

    /// Where the right hand is held out to at `t`, if it is (`odom`, m).
    pub fn held_out(&self, t: f64) -> Option<[f64; 3]> {
        let (from, far) = self.reach?;
        let p = self.posture(t)?;
        (t >= from).then(|| {
            let [x, y] = self.position;
            let d = x.hypot(y).max(1e-9);
            let z = match p {
                Posture::Sitting => self.seat + 0.3 * self.stature,
                Posture::Lying => self.bed + 0.3,
                _ => 0.6 * self.stature,
            };
            [x - far * x / d, y - far * y / d, z]
        })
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
        // (the wrists' noise from their own generator: the rest is as before they were added)
        let mut wrist_rng = Rng::new(self.seed ^ 0x5752_4953);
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
                // hands by the sides (wrists at 0.485 S standing, Drillis and Contini), the
                // right one held out where the script says
                let hang = if posture == Posture::Lying {
                    body_z
                } else {
                    body_z - 0.05 * p.stature
                };
                let right = p.held_out(t).unwrap_or([x, y - 0.2, hang]);
                let mut noisy = |v: f64| v + self.frame_noise * wrist_rng.normal();
                for (name, w) in [("l", [x, y + 0.2, hang]), ("r", right)] {
                    transforms.push(frame(
                        format!("{name}_wrist_{}", p.id),
                        [noisy(w[0]), noisy(w[1]), noisy(w[2])],
                    ));
                }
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
        reach: None,
    }
}

/// The ROS4HRI scenarios: a child, a tall adult, a wheelchair user, a receiver reaching out
/// early, two bodies, a body lost and found; at 15 Hz, 3 % wrong labels, 2 cm frame noise.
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
            "ros4hri_reaching_out",
            "an adult of 1.70 m stands and holds out their right hand 0.4 m toward the robot from 6 s",
            vec![Person {
                reach: Some((6.0, 0.4)),
                ..person("h1", 1.7, 0.45, 1.2, vec![span(0.0, 30.0, "standing")])
            }],
            276,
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

/// What a scenario's bag should make the suite do (`scenario.yaml` next to the bag).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BodyExpectation {
    pub name: String,
    pub description: String,
    /// The receiver's REP 155 id.
    pub receiver: String,
    /// The receiver's postures in order, each once (transitions left out; an absence is
    /// `unknown`).
    pub postures: Vec<Posture>,
    /// The stature it should be given (m), if it is ever seen standing.
    pub stature: Option<f64>,
    /// Where the receiver holds out a hand (`odom`, m), if they do.
    pub hand: Option<[f64; 3]>,
    pub duration: f64,
}

/// The bags' clock starts here (s): a simulated time of 0 reads as "no clock yet".
pub const BAG_START: f64 = 100.0;

impl BodyScenario {
    pub fn expectation(&self) -> BodyExpectation {
        let r = self.people.iter().find(|p| p.id == self.receiver);
        let mut postures: Vec<Posture> = vec![];
        for sp in self.receiver_spans() {
            let p = match sp.label.as_str() {
                "absent" => Ok(Posture::Unknown),
                l => l.parse::<Posture>(),
            };
            if let Ok(p) = p {
                if postures.last() != Some(&p) {
                    postures.push(p);
                }
            }
        }
        BodyExpectation {
            name: self.name.into(),
            description: self.description.into(),
            receiver: self.receiver.clone(),
            postures,
            stature: expected_stature(self),
            hand: r.and_then(|p| p.reach.and_then(|(from, _)| p.held_out(from))),
            duration: self.duration(),
        }
    }

    /// The scenario as a rosbag2 (MCAP) bag, as a REP 155 detector and the robot at rest
    /// at the `odom` origin would have it recorded: `/humans/bodies/tracked`, each body's
    /// `/humans/bodies/<id>/posture`, its frames on `/tf`, and `odom` → `base_footprint` on
    /// `/tf_static`; stamped from [`BAG_START`]. `scenario.yaml` beside it says what the
    /// suite should make of it.
    pub fn write_bag(&self, dir: &std::path::Path) -> Result<(), crate::io::bag::BagError> {
        use crate::io::bag::{BagError, BagWriter, QosProfileDesc};
        let mut w = BagWriter::create(dir)?;
        let qos = |reliable, transient_local, depth| QosProfileDesc {
            reliable,
            transient_local,
            depth,
        };
        let tracked = w.add_topic::<IdsList>("/humans/bodies/tracked", &qos(false, false, 5))?;
        let tf = w.add_topic::<TFMessage>("/tf", &qos(true, false, 100))?;
        let tf_static = w.add_topic::<TFMessage>("/tf_static", &qos(true, true, 1))?;
        let mut postures = std::collections::HashMap::new();
        for p in &self.people {
            let t = w.add_topic::<BodyPosture>(
                &format!("/humans/bodies/{}/posture", p.id),
                &qos(false, false, 5),
            )?;
            postures.insert(p.id.clone(), t);
        }
        let ns = |t: f64| ((BAG_START + t) * 1e9).round() as u64;
        let restamp = |h: &mut Header, t: f64| h.stamp = Time::from_secs_f64(BAG_START + t);
        let mut rest = Transform::default();
        rest.rotation.w = 1.0;
        let base = TFMessage {
            transforms: vec![TransformStamped {
                header: Header::new("odom", Time::from_secs_f64(BAG_START)),
                child_frame_id: "base_footprint".into(),
                transform: rest,
            }],
        };
        w.write(tf_static, ns(0.0), &base)?;
        for mut f in self.frames() {
            restamp(&mut f.tracked.header, f.t);
            w.write(tracked, ns(f.t), &f.tracked)?;
            for (id, mut m) in f.postures {
                restamp(&mut m.header, f.t);
                w.write(postures[&id], ns(f.t), &m)?;
            }
            for tr in &mut f.tf.transforms {
                restamp(&mut tr.header, f.t);
            }
            w.write(tf, ns(f.t), &f.tf)?;
        }
        w.finish()?;
        let path = dir.join("scenario.yaml");
        let yaml = serde_yaml::to_string(&self.expectation()).map_err(|e| BagError::Io {
            path: path.clone(),
            source: std::io::Error::other(e.to_string()),
        })?;
        let text = format!(
            "# ROS4HRI scenario {}: what the suite should make of this bag (src/perception/body_scenarios.rs)\n{yaml}",
            self.name
        );
        std::fs::write(&path, text).map_err(|source| BagError::Io { path, source })
    }
}

/// The scenario of this name.
pub fn by_name(name: &str) -> Option<BodyScenario> {
    all().into_iter().find(|s| s.name == name)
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
            // frames with a reach reported, and how far from the hand held out
            let (mut reach_reported, mut reach_gap, mut reach_frames) = (0, 0.0_f64, 0);
            let mut gap_sum = 0.0;
            let receiver = s.people.iter().find(|p| p.id == s.receiver).unwrap();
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
                let held = receiver.held_out(f.t);
                reach_frames += usize::from(held.is_some());
                if let Some((w, true)) = u.estimate.hand {
                    reach_reported += 1;
                    let h = held.expect("a reach reported only when there is one");
                    let d = ((w[0] - h[0]).powi(2) + (w[1] - h[1]).powi(2) + (w[2] - h[2]).powi(2))
                        .sqrt();
                    reach_gap = reach_gap.max(d);
                    gap_sum += d;
                }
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
            // a hand held out is reported after the dwell (0.3 s) and at the hand; none else
            if reach_frames > 0 {
                println!(
                    "  reach reported on {reach_reported} of {reach_frames} frames held out, {:.1} cm from the hand on average, at most {:.1} cm (2 cm frame noise per axis)",
                    100.0 * gap_sum / reach_reported.max(1) as f64,
                    reach_gap * 100.0
                );
                assert!(
                    reach_reported as f64 >= reach_frames as f64 - 0.35 * s.rate_hz,
                    "{}",
                    s.name
                );
                assert!(gap_sum / (reach_reported as f64) <= 0.05, "{}", s.name);
            } else {
                assert_eq!(reach_reported, 0, "{}", s.name);
            }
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
