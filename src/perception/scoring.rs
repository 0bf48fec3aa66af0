//! Scoring a posture estimate against ground truth given as time spans.
//!
//! Ground truth is a list of spans `[start, end) → label` (`standing`, `sitting`, `lying`,
//! `absent` = nobody there, posture unknown; `transition` = not scored). A *true change* is a
//! change of label between consecutive scored spans; its transition ends where the later span
//! starts. The estimate is a sequence of `(time, posture)` samples. Reported:
//! - accuracy: the share of samples inside scored spans whose posture equals the label;
//! - per true change: how many posture changes were reported from the start of its
//!   transition up to the next transition, and when the new posture was first reported
//!   relative to the end of the transition (latency);
//! - spurious changes in the first span (after the first posture was acquired).

use std::path::Path;

use serde::Deserialize;

use crate::{perception::posture::Posture, perception::scenario::Span};

/// Scored spans (`None` = transition, not scored).
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    pub spans: Vec<(f64, f64, Option<Posture>)>,
}

#[derive(Deserialize)]
struct GroundTruthJson {
    #[serde(default)]
    t0: f64,
    segments: Vec<(f64, f64, String)>,
}

fn label(l: &str) -> Result<Option<Posture>, String> {
    match l {
        "transition" => Ok(None),
        "absent" => Ok(Some(Posture::Unknown)),
        other => other.parse::<Posture>().map(Some),
    }
}

impl Truth {
    /// From spans as in `scenario.yaml`.
    pub fn from_spans(spans: &[Span]) -> Result<Truth, String> {
        let spans = spans
            .iter()
            .map(|s| Ok((s.start, s.end, label(&s.label)?)))
            .collect::<Result<Vec<_>, String>>()?;
        Truth::checked(spans)
    }

    /// From a `ground_truth.json` (`{"t0": s, "segments": [[start, end, label], ...]}`,
    /// times relative to `t0`). Returns the truth and `t0`.
    pub fn from_json_file(path: &Path) -> Result<(Truth, f64), String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let g: GroundTruthJson =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        let spans = g
            .segments
            .iter()
            .map(|(a, b, l)| Ok((*a, *b, label(l)?)))
            .collect::<Result<Vec<_>, String>>()?;
        Ok((Truth::checked(spans)?, g.t0))
    }

    fn checked(spans: Vec<(f64, f64, Option<Posture>)>) -> Result<Truth, String> {
        for w in spans.windows(2) {
            if !(w[0].0.is_finite() && w[0].1 > w[0].0 - 1e-12 && (w[1].0 - w[0].1).abs() < 1e-9) {
                return Err(format!(
                    "spans must be contiguous and increasing: {:?} then {:?}",
                    w[0], w[1]
                ));
            }
        }
        if spans.is_empty() {
            return Err("no spans".into());
        }
        Ok(Truth { spans })
    }

    /// The label at `t`: `None` outside the spans, `Some(None)` in a transition.
    pub fn at(&self, t: f64) -> Option<Option<Posture>> {
        self.spans
            .iter()
            .find(|(a, b, _)| t >= *a && t < *b)
            .map(|(_, _, l)| *l)
    }

    /// True changes: `(transition start, transition end, from, to)`.
    pub fn changes(&self) -> Vec<(f64, f64, Posture, Posture)> {
        let mut out = vec![];
        let mut last: Option<(f64, Posture)> = None; // (end of last scored span, its posture)
        for (a, b, l) in &self.spans {
            if let Some(p) = l {
                if let Some((end, q)) = last {
                    if q != *p {
                        out.push((end, *a, q, *p));
                    }
                }
                last = Some((*b, *p));
            }
        }
        out
    }

    /// The scored postures in order, repeats merged.
    pub fn sequence(&self) -> Vec<Posture> {
        let mut out: Vec<Posture> = vec![];
        for (_, _, l) in &self.spans {
            if let Some(p) = l {
                if out.last() != Some(p) {
                    out.push(*p);
                }
            }
        }
        out
    }
}

/// Result for one true change.
#[derive(Debug, Clone, PartialEq)]
pub struct ChangeResult {
    pub from: Posture,
    pub to: Posture,
    /// End of the true transition (s).
    pub end: f64,
    /// Posture changes reported from the transition's start to the next transition's start.
    pub reported_changes: usize,
    /// First report of `to` in that window, relative to `end` (s; negative = before the end).
    pub latency: Option<f64>,
}

/// A score.
#[derive(Debug, Clone, PartialEq)]
pub struct Score {
    pub scored: usize,
    pub correct: usize,
    pub changes: Vec<ChangeResult>,
    /// Changes in the first span after the first posture was reported.
    pub spurious_initial: usize,
}

impl Score {
    pub fn accuracy(&self) -> f64 {
        if self.scored == 0 {
            0.0
        } else {
            self.correct as f64 / self.scored as f64
        }
    }

    /// Checks the criteria: accuracy, at most one reported change per true change and none
    /// spurious, each new posture reported within `max_latency` s of the transition's end
    /// (`max_latency_unknown` for a change to unknown, which waits for the stale timeout).
    pub fn check(
        &self,
        min_accuracy: f64,
        max_latency: f64,
        max_latency_unknown: f64,
    ) -> Result<(), String> {
        let mut problems = vec![];
        if self.accuracy().is_nan() || self.accuracy() < min_accuracy {
            problems.push(format!(
                "accuracy {:.2} % < {:.2} %",
                100.0 * self.accuracy(),
                100.0 * min_accuracy
            ));
        }
        if self.spurious_initial > 0 {
            problems.push(format!(
                "{} spurious changes before the first true change",
                self.spurious_initial
            ));
        }
        for c in &self.changes {
            let bound = if c.to == Posture::Unknown {
                max_latency_unknown
            } else {
                max_latency
            };
            if c.reported_changes > 1 {
                problems.push(format!(
                    "{} -> {} at {:.2} s: {} changes reported",
                    c.from, c.to, c.end, c.reported_changes
                ));
            }
            match c.latency {
                Some(l) if l <= bound => {}
                Some(l) => problems.push(format!(
                    "{} -> {} at {:.2} s reported {l:.2} s late (> {bound} s)",
                    c.from, c.to, c.end
                )),
                None => problems.push(format!(
                    "{} -> {} at {:.2} s never reported",
                    c.from, c.to, c.end
                )),
            }
        }
        if problems.is_empty() {
            Ok(())
        } else {
            Err(problems.join("; "))
        }
    }
}

impl std::fmt::Display for Score {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "accuracy {:.2} % ({} / {} scored frames), {} spurious initial changes",
            100.0 * self.accuracy(),
            self.correct,
            self.scored,
            self.spurious_initial
        )?;
        for c in &self.changes {
            writeln!(
                f,
                "  {:>8} -> {:<8} (transition ends {:6.2} s): {} change(s) reported, latency {}",
                c.from.name(),
                c.to.name(),
                c.end,
                c.reported_changes,
                c.latency
                    .map(|l| format!("{l:+.3} s"))
                    .unwrap_or_else(|| "never".into())
            )?;
        }
        Ok(())
    }
}

/// Scores samples `(t, posture)` (sorted by time) against the truth.
pub fn score(truth: &Truth, samples: &[(f64, Posture)]) -> Score {
    let mut scored = 0;
    let mut correct = 0;
    for (t, p) in samples {
        if let Some(Some(q)) = truth.at(*t) {
            scored += 1;
            correct += (*p == q) as usize;
        }
    }
    // Reported changes (the first posture after the start is an acquisition, not a change).
    let mut reported: Vec<(f64, Posture)> = vec![];
    let mut last = samples.first().map(|s| s.1);
    for (t, p) in samples.iter().skip(1) {
        if Some(*p) != last {
            reported.push((*t, *p));
            last = Some(*p);
        }
    }
    let true_changes = truth.changes();
    let first_start = true_changes.first().map(|c| c.0).unwrap_or(f64::INFINITY);
    // Before the first transition: the first change to a known posture is the acquisition.
    let mut spurious_initial = 0;
    let mut acquired = samples.first().is_some_and(|s| s.1 != Posture::Unknown);
    for (t, p) in &reported {
        if *t >= first_start {
            break;
        }
        if !acquired && *p != Posture::Unknown {
            acquired = true;
        } else {
            spurious_initial += 1;
        }
    }
    let mut changes = vec![];
    for (k, (start, end, from, to)) in true_changes.iter().enumerate() {
        let until = true_changes
            .get(k + 1)
            .map(|c| c.0)
            .unwrap_or(f64::INFINITY);
        let in_window: Vec<&(f64, Posture)> = reported
            .iter()
            .filter(|(t, _)| *t >= *start && *t < until)
            .collect();
        let first = in_window
            .iter()
            .find(|(_, p)| p == to)
            .map(|(t, _)| *t - *end);
        // A posture already right before the window (reported early) counts with latency ≤ 0.
        let already = samples
            .iter()
            .rev()
            .find(|(t, _)| *t < *start)
            .is_some_and(|(_, p)| p == to);
        changes.push(ChangeResult {
            from: *from,
            to: *to,
            end: *end,
            reported_changes: in_window.len(),
            latency: if already { Some(start - end) } else { first },
        });
    }
    Score {
        scored,
        correct,
        changes,
        spurious_initial,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        io::bag::BagReader,
        perception::estimation::{CameraParams, ContextEstimator, EstimatorParams},
    };
    use hsr_handover_msgs::vision_msgs::{Detection2DArray, Detection3DArray};

    fn truth() -> Truth {
        Truth::checked(vec![
            (0.0, 2.0, Some(Posture::Standing)),
            (2.0, 3.0, None),
            (3.0, 5.0, Some(Posture::Sitting)),
        ])
        .unwrap()
    }

    #[test]
    fn scoring_counts_frames_changes_and_latency() {
        let t = truth();
        assert_eq!(
            t.changes(),
            vec![(2.0, 3.0, Posture::Standing, Posture::Sitting)]
        );
        let mut s: Vec<(f64, Posture)> = (0..50)
            .map(|k| (k as f64 * 0.1, Posture::Standing))
            .collect();
        for x in s.iter_mut().skip(33) {
            x.1 = Posture::Sitting;
        }
        s[0].1 = Posture::Unknown;
        let sc = score(&t, &s);
        assert_eq!(sc.scored, 40);
        assert_eq!(sc.correct, 36); // wrong: the unknown first frame and 3.0, 3.1, 3.2
        assert_eq!(sc.spurious_initial, 0);
        assert_eq!(sc.changes[0].reported_changes, 1);
        assert!((sc.changes[0].latency.unwrap() - 0.3).abs() < 1e-9);
        assert!(sc.check(0.9, 0.5, 1.5).is_ok());
        assert!(sc.check(0.95, 0.5, 1.5).is_err());
        assert!(sc.check(0.9, 0.2, 1.5).is_err());
        // A flicker in the transition: two changes for one true change.
        s[25].1 = Posture::Sitting;
        let sc = score(&t, &s);
        assert_eq!(sc.changes[0].reported_changes, 3);
        assert!(sc.check(0.9, 0.5, 1.5).is_err());
        // A glitch in the first span is spurious.
        s[25].1 = Posture::Standing;
        s[10].1 = Posture::Lying;
        assert_eq!(score(&t, &s).spurious_initial, 2);
        assert!(Truth::checked(vec![(0.0, 1.0, None), (2.0, 3.0, None)]).is_err());
    }

    /// Runs the estimator on `../shared/bags/posture_detections_sample` (written by Python
    /// rosbags), feeding each message at its recorded time (only frames `keep` accepts), and
    /// scores it against the bag's `ground_truth.json`.
    fn run_sample(params: EstimatorParams, keep: impl Fn(usize) -> bool) -> (Score, usize) {
        run_sample_scaled(params, keep, 1.0).0
    }

    /// [`run_sample`] with the image detections scaled by `scale` (a camera of another
    /// resolution), also returning the estimator's set-up warnings.
    fn run_sample_scaled(
        params: EstimatorParams,
        keep: impl Fn(usize) -> bool,
        scale: f64,
    ) -> ((Score, usize), Vec<String>) {
        let dir =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/bags/posture_detections_sample");
        let (truth, t0) = Truth::from_json_file(&dir.join("ground_truth.json"))
            .unwrap_or_else(|e| panic!("the sample's ground truth is needed: {e}"));
        let bag = BagReader::open(&dir).expect("the sample bag opens");
        let (use_2d, use_3d) = (params.use_2d, params.use_3d);
        let mut est = ContextEstimator::new(params).unwrap();
        let mut samples: Vec<(f64, Posture)> = vec![];
        let mut frame = 0;
        let mut last_t = f64::NAN;
        for m in bag.messages() {
            let m = m.expect("a valid message");
            let t = m.log_time_ns as f64 * 1e-9 - t0;
            if last_t.is_nan() {
                last_t = t;
            } else if (t - last_t).abs() > 1e-6 {
                frame += 1;
                last_t = t;
            }
            if !keep(frame) {
                continue;
            }
            let u = match m.topic.as_str() {
                "/person_detections" if use_2d => {
                    let mut d = m.decode::<Detection2DArray>().unwrap();
                    for b in d.detections.iter_mut().map(|x| &mut x.bbox) {
                        b.center.position.x *= scale;
                        b.center.position.y *= scale;
                        b.size_x *= scale;
                        b.size_y *= scale;
                    }
                    est.update_2d(t, &d)
                }
                "/person_detections_3d" if use_3d => {
                    est.update_3d(t, &m.decode::<Detection3DArray>().unwrap())
                }
                "/person_detections" | "/person_detections_3d" => continue,
                other => panic!("unexpected topic {other}"),
            }
            .expect("the sample's messages are accepted");
            // One sample per frame time: the estimate after all of that time's messages.
            match samples.last_mut() {
                Some(last) if (last.0 - t).abs() < 1e-6 => last.1 = u.estimate.posture,
                _ => samples.push((t, u.estimate.posture)),
            }
        }
        let warnings = est.take_warnings();
        ((score(&truth, &samples), frame + 1), warnings)
    }

    /// The criteria on the sample: >= 97 % of scored frames, at most one change per
    /// true change, each within 0.5 s of the end of its transition.
    #[test]
    fn estimator_on_the_sample_bag_meets_the_criteria() {
        let (sc, frames) = run_sample(EstimatorParams::default(), |_| true);
        assert_eq!(frames, 600);
        println!("sample bag, 2-D + 3-D: {sc}");
        assert_eq!(sc.changes.len(), 4);
        sc.check(0.97, 0.5, 0.5)
            .unwrap_or_else(|e| panic!("{e}\n{sc}"));
    }

    /// A camera of another resolution than configured (the sample's image boxes scaled to a
    /// 1280x960 image, the defaults saying 640x480), image detections only: the estimator
    /// says so once, with the fix, adapts its image bounds and still meets the criteria.
    #[test]
    fn a_bigger_camera_than_configured_is_noticed_and_does_not_cost_accuracy() {
        let p = EstimatorParams {
            use_3d: false,
            ..EstimatorParams::default()
        };
        let ((sc, _), warnings) = run_sample_scaled(p, |_| true, 2.0);
        println!("sample bag, 2-D only, 1280x960 boxes, 640x480 configured: {sc}");
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(
            warnings[0].contains("1280x960") && warnings[0].contains("camera.image_width"),
            "{warnings:?}"
        );
        sc.check(0.97, 0.5, 0.5)
            .unwrap_or_else(|e| panic!("{e}\n{sc}"));
        // the right size configured: no warning
        let p = EstimatorParams {
            use_3d: false,
            camera: CameraParams {
                image_width: 1280.0,
                image_height: 960.0,
                ..CameraParams::default()
            },
            ..EstimatorParams::default()
        };
        let (_, warnings) = run_sample_scaled(p, |_| true, 2.0);
        assert!(warnings.is_empty(), "{warnings:?}");
    }

    /// The same with one source only, and at half the frame rate (the filter works in time,
    /// not frames): nothing in the method depends on this bag's camera or rate.
    #[test]
    fn estimator_on_the_sample_bag_with_one_source_or_half_the_rate() {
        let cases: [(&str, bool, bool, usize); 3] = [
            ("2-D only", true, false, 1),
            ("3-D only", false, true, 1),
            ("both, 7.5 Hz", true, true, 2),
        ];
        for (name, use_2d, use_3d, every) in cases {
            let p = EstimatorParams {
                use_2d,
                use_3d,
                ..EstimatorParams::default()
            };
            let (sc, _) = run_sample(p, |f| f % every == 0);
            println!("sample bag, {name}: {sc}");
            sc.check(0.97, 0.5, 0.5)
                .unwrap_or_else(|e| panic!("{name}: {e}\n{sc}"));
        }
    }
}
