//! A family of synthetic detection streams that vary what a deployment varies, for testing
//! the posture estimator on data it was not tuned on.
//!
//! Each member (one seed) is a receiver's timeline of a few minutes — postures held for
//! 8–40 s, transitions of 1–2.5 s between them, sometimes a spell out of view — seen by a
//! camera drawn from a range of resolutions (320 x 240 to 1280 x 960), fields of view and
//! mounting heights, at 10, 15 or 30 Hz, with box noise of 2–10 %, up to 20 % dropped frames,
//! up to 15 % occluded boxes, and clutter and bystanders in some. The estimator is run with
//! its defaults (the camera's resolution not configured: it notices and adapts), and scored
//! against the timeline: the share of scored frames with the right posture, and the posture
//! changes it reported that did not happen (a wrong posture and back are two), per 10
//! minutes of stream.
//!
//! Seeds `0 mod 3` are the tuning set, the others held out: parameters are chosen on the
//! first and reported on the second (figures: `docs/reliability.md`).

use serde::Serialize;

use crate::{
    perception::estimation::{ContextEstimator, EstimatorParams, ParamError},
    perception::posture::Posture,
    perception::scenario::{by_name, Scenario, Span, SynthCamera},
    perception::scoring::{score, Truth},
    rng::Rng,
};

/// Whether member `seed` is held out (not used to choose the estimator's parameters).
pub fn is_held_out(seed: u64) -> bool {
    !seed.is_multiple_of(3)
}

/// The member of the family with this seed.
pub fn member(seed: u64) -> Scenario {
    let mut rng = Rng::new(0xFA_0111 ^ seed.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let mut pick = |n: usize| ((rng.uniform() * n as f64) as usize).min(n - 1);
    let cameras = [
        (320.0, 240.0),
        (640.0, 480.0),
        (1280.0, 720.0),
        (1280.0, 960.0),
    ];
    let (width, height) = cameras[pick(cameras.len())];
    let rates = [10.0, 15.0, 30.0];
    let rate_hz = rates[pick(rates.len())];
    let mut rng = Rng::new(seed ^ 0x5EED_F00D);
    let mut between = |a: f64, b: f64| a + (b - a) * rng.uniform();
    // horizontal field of view 58–90 degrees, the optical centre 0.9–1.3 m high
    let fov = between(58.0, 90.0).to_radians();
    let camera = SynthCamera {
        width,
        height,
        focal: width / 2.0 / (fov / 2.0).tan(),
        mount_height: between(0.9, 1.3),
        tilt_to_receiver: true,
    };
    let noise = between(0.02, 0.10);
    let dropout = between(0.0, 0.2);
    let occlusion = between(0.0, 0.15);
    let clutter = between(0.0, 1.0) < 0.5;
    let bystanders = if between(0.0, 1.0) < 0.4 {
        by_name("detections_with_clutter")
            .map(|s| s.bystanders)
            .unwrap_or_default()
    } else {
        vec![]
    };
    // far enough that a lying body (1.9 m long, centred on the receiver) stays in front of
    // the camera: its near end at least 0.25 m away
    let receiver = [between(1.2, 2.0), between(-0.3, 0.3)];
    // the timeline: about three minutes
    let postures = [Posture::Standing, Posture::Sitting, Posture::Lying];
    let mut spans = vec![];
    let mut t = 0.0;
    let mut current = postures[(between(0.0, 3.0) as usize).min(2)];
    while t < 180.0 {
        let hold = between(8.0, 40.0);
        spans.push(span(t, t + hold, current.name()));
        t += hold;
        if between(0.0, 1.0) < 0.15 {
            // out of view for a while, then back in the same posture
            let gone = between(3.0, 8.0);
            spans.push(span(t, t + gone, "absent"));
            t += gone;
            continue;
        }
        let next = loop {
            let p = postures[(between(0.0, 3.0) as usize).min(2)];
            if p != current {
                break p;
            }
        };
        let transition = between(1.0, 2.5);
        spans.push(span(t, t + transition, "transition"));
        t += transition;
        current = next;
    }
    spans.push(span(t, t + between(8.0, 20.0), current.name()));
    Scenario {
        name: format!("family_{seed}"),
        description: format!(
            "family member {seed}: {width}x{height} camera, {rate_hz} Hz, noise {noise:.3}, dropout {dropout:.2}, occlusion {occlusion:.2}, clutter {clutter}, {} bystanders",
            bystanders.len()
        ),
        spans,
        receiver,
        receiver_velocity: [0.0, 0.0],
        rate_hz,
        noise,
        dropout,
        clutter,
        seed,
        start_ns: 1_760_000_000_000_000_000,
        occlusion,
        bystanders,
        expected: None,
        camera,
    }
}

fn span(start: f64, end: f64, label: &str) -> Span {
    Span {
        start,
        end,
        label: label.into(),
    }
}

/// Time after a span starts within which a reported change still belongs to the transition
/// before it (s): the estimator's 1 s stale timeout (someone leaving) and half a second.
pub const SETTLE: f64 = 1.5;

/// How the estimator did on one member.
#[derive(Debug, Clone, Serialize)]
pub struct MemberScore {
    pub seed: u64,
    pub held_out: bool,
    pub camera: String,
    pub rate_hz: f64,
    pub noise: f64,
    pub minutes: f64,
    pub scored_frames: usize,
    pub accuracy: f64,
    pub true_changes: usize,
    /// Changes reported that did not happen.
    pub spurious_changes: usize,
    /// Of those, reported while the receiver held still (more than [`SETTLE`] into a span
    /// of one posture, or of being out of view): a change where nothing changed. The rest
    /// are reported around a transition (mostly the posture a stand-to-lie passes through).
    pub changes_while_still: usize,
    /// True changes never reported.
    pub missed_changes: usize,
}

/// Runs the estimator over member `s` at its frame times (image boxes, then 3-D boxes), and
/// on through the end of the stream.
pub fn run(params: &EstimatorParams, s: &Scenario) -> Result<MemberScore, ParamError> {
    let mut est = ContextEstimator::new(params.clone())?;
    let mut samples = vec![];
    for f in s.frames() {
        let t = (f.t_ns - s.start_ns) as f64 * 1e-9;
        // the generator's own messages: always accepted
        let _ = est.update_2d(t, &f.d2);
        if let Ok(u) = est.update_3d(t, &f.d3) {
            samples.push((t, u.estimate.posture));
        }
    }
    let truth = Truth::from_spans(&s.spans).map_err(|reason| ParamError {
        name: "spans",
        reason,
    })?;
    let sc = score(&truth, &samples);
    let mut still = 0;
    for w in samples.windows(2) {
        let (t, p) = w[1];
        if p == w[0].1 {
            continue;
        }
        let holding = s
            .spans
            .iter()
            .any(|sp| sp.label != "transition" && t >= sp.start + SETTLE && t < sp.end);
        still += holding as usize;
    }
    let spurious = sc.spurious_initial
        + sc.changes
            .iter()
            .map(|c| c.reported_changes.saturating_sub(1))
            .sum::<usize>();
    Ok(MemberScore {
        seed: s.seed,
        held_out: is_held_out(s.seed),
        camera: format!("{}x{}", s.camera.width, s.camera.height),
        rate_hz: s.rate_hz,
        noise: s.noise,
        minutes: s.duration() / 60.0,
        scored_frames: sc.scored,
        accuracy: sc.accuracy(),
        true_changes: sc.changes.len(),
        spurious_changes: spurious,
        changes_while_still: still,
        missed_changes: sc.changes.iter().filter(|c| c.latency.is_none()).count(),
    })
}

/// Totals over members: accuracy over all their scored frames, spurious changes per 10
/// minutes of stream.
#[derive(Debug, Clone, Serialize)]
pub struct Totals {
    pub members: usize,
    pub minutes: f64,
    pub accuracy: f64,
    pub worst_accuracy: f64,
    pub spurious_per_10_min: f64,
    pub while_still_per_10_min: f64,
    pub missed_changes: usize,
}

pub fn totals(scores: &[MemberScore]) -> Totals {
    let frames: usize = scores.iter().map(|s| s.scored_frames).sum();
    let correct: f64 = scores
        .iter()
        .map(|s| s.accuracy * s.scored_frames as f64)
        .sum();
    let minutes: f64 = scores.iter().map(|s| s.minutes).sum();
    Totals {
        members: scores.len(),
        minutes,
        accuracy: correct / frames.max(1) as f64,
        worst_accuracy: scores.iter().map(|s| s.accuracy).fold(1.0, f64::min),
        spurious_per_10_min: scores.iter().map(|s| s.spurious_changes).sum::<usize>() as f64
            / minutes.max(1e-9)
            * 10.0,
        while_still_per_10_min: scores.iter().map(|s| s.changes_while_still).sum::<usize>() as f64
            / minutes.max(1e-9)
            * 10.0,
        missed_changes: scores.iter().map(|s| s.missed_changes).sum(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scores(p: &EstimatorParams, seeds: impl Iterator<Item = u64>) -> Vec<MemberScore> {
        seeds.map(|seed| run(p, &member(seed)).unwrap()).collect()
    }

    fn print(scores: &[MemberScore]) {
        for s in scores {
            println!(
                "{:>2} {:<5} {:>9} {:>4} Hz noise {:.3}: {:.2} % of {} frames, {} true changes, {} spurious ({} while still), {} missed",
                s.seed,
                if s.held_out { "held" } else { "tune" },
                s.camera,
                s.rate_hz,
                s.noise,
                100.0 * s.accuracy,
                s.scored_frames,
                s.true_changes,
                s.spurious_changes,
                s.changes_while_still,
                s.missed_changes
            );
        }
    }

    #[test]
    fn members_vary_and_are_reproducible() {
        let a = member(4);
        assert_eq!(a, member(4));
        assert!(a.duration() > 180.0);
        let cams: std::collections::BTreeSet<String> = (0..24)
            .map(|s| format!("{}x{}", member(s).camera.width, member(s).camera.height))
            .collect();
        assert!(cams.len() >= 3, "{cams:?}");
        let rates: std::collections::BTreeSet<u64> =
            (0..24).map(|s| member(s).rate_hz as u64).collect();
        assert_eq!(rates.len(), 3, "{rates:?}");
    }

    /// The shipped estimator (both sources) on the held-out members: no posture change
    /// reported while the receiver held still more than once per 10 minutes, every true
    /// change reported, >= 98.5 % of scored frames right. (Measured 2026-12-22: 99.10 %,
    /// 0 while still, 0.37 around transitions.)
    #[test]
    fn the_estimator_holds_still_on_cameras_it_was_not_tuned_on() {
        let held = scores(
            &EstimatorParams::default(),
            (0..24).filter(|s| is_held_out(*s)),
        );
        print(&held);
        let h = totals(&held);
        println!("held out: {h:?}");
        assert!(h.while_still_per_10_min <= 1.0, "held out: {h:?}");
        assert!(h.accuracy >= 0.985, "held out: {h:?}");
        assert_eq!(h.missed_changes, 0, "held out: {h:?}");
    }

    /// The 3-D boxes alone do not depend on the camera: on the held-out members, the
    /// posture is right on >= 99 % of scored frames and every true change is reported.
    /// (Measured 2026-12-22: 99.11 %.)
    #[test]
    fn the_3d_boxes_alone_generalise_over_cameras() {
        let p = EstimatorParams {
            use_2d: false,
            ..EstimatorParams::default()
        };
        let held = scores(&p, (0..24).filter(|s| is_held_out(*s)));
        print(&held);
        let h = totals(&held);
        println!("3-D only, held out: {h:?}");
        assert!(h.accuracy >= 0.99, "held out: {h:?}");
        assert_eq!(h.missed_changes, 0, "held out: {h:?}");
    }

    /// Issue 27's criterion, with both sources as shipped: >= 99 % of scored frames and at
    /// most one change that did not happen per 10 minutes, counting those around transitions
    /// too, on the held-out members: the 16 of seeds 0–23 and 32 more (24–71) first run after
    /// the parameters were chosen. Measured 2026-12-22: 99.10 %, 0.37 per 10 min on the 16;
    /// 99.10 %, 0.81 on the 32 (without the pass-through gate 6.2: the sitting a
    /// stand-to-lie passes through, reported for a moment).
    #[test]
    fn no_change_is_reported_that_did_not_happen() {
        let p = EstimatorParams::default();
        let tune = scores(&p, (0..24).filter(|s| !is_held_out(*s)));
        let held = scores(&p, (0..72).filter(|s| is_held_out(*s)));
        print(&tune);
        print(&held);
        let (t, h) = (totals(&tune), totals(&held));
        println!("tuning set: {t:?}\nheld out: {h:?}");
        assert!(h.accuracy >= 0.99, "held out: {h:?}");
        assert!(h.spurious_per_10_min <= 1.0, "held out: {h:?}");
        assert_eq!(h.missed_changes, 0, "held out: {h:?}");
    }

    /// The pass-through gate's parameters, swept on the tuning set only (seeds 0 mod 3):
    /// `cargo test --release -p hsr_handover --lib family::tests::sweep -- --ignored --nocapture`.
    #[test]
    #[ignore = "a tuning sweep, not a check"]
    fn sweep_the_pass_through_gate_on_the_tuning_set() {
        for window in [0.0, 0.3, 0.5, 0.8, 1.0] {
            for slope in [0.3, 0.5, 0.8, 1.0] {
                let mut p = EstimatorParams::default();
                p.filter.trend_window = window;
                p.filter.pass_through_slope = slope;
                let t = totals(&scores(&p, (0..24).filter(|s| !is_held_out(*s))));
                println!(
                    "window {window:.1} s slope {slope:.1}/s: {:.2} %, {:.2} spurious/10 min ({:.2} while still), {} missed",
                    100.0 * t.accuracy,
                    t.spurious_per_10_min,
                    t.while_still_per_10_min,
                    t.missed_changes
                );
                if window == 0.0 {
                    break;
                }
            }
        }
    }
}
