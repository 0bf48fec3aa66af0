//! Tests of the DMP as a whole (learning, generalisation, stepping, files).

use nalgebra::{DMatrix, UnitQuaternion, Vector3};

use super::metrics::{max_error, pwtd, rmse};
use super::preprocess::{prepare_demonstration, PreprocessOptions};
use super::quaternion::{angle_between, exp_rv};
use super::*;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Minimum-jerk profile s(σ) and its first two derivatives w.r.t. σ.
fn mj(s: f64) -> (f64, f64, f64) {
    (
        10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5),
        30.0 * s.powi(2) - 60.0 * s.powi(3) + 30.0 * s.powi(4),
        60.0 * s - 180.0 * s.powi(2) + 120.0 * s.powi(3),
    )
}

const Y0: Vector3<f64> = Vector3::new(0.15, 0.078, 0.75);
const G: Vector3<f64> = Vector3::new(0.5, 0.078, 1.0);
const BUMP: Vector3<f64> = Vector3::new(0.0, 0.06, 0.08);

/// A hand-over-like demonstration: minimum-jerk from Y0 to G plus a lateral / upward bump
/// `BUMP sin²(π s)` (so g − y0 = 0 in y but the path leaves the straight line).
fn demo_point(t: f64, dur: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let s = t / dur;
    let (p, dp, ddp) = mj(s);
    let pi = std::f64::consts::PI;
    let b = (pi * s).sin().powi(2);
    let db = pi * (2.0 * pi * s).sin();
    let ddb = 2.0 * pi * pi * (2.0 * pi * s).cos();
    // the bump itself follows a min-jerk time warp so that it starts and ends at rest
    let (w, dw, ddw) = (b, db, ddb);
    let pos = Y0 + (G - Y0) * p + BUMP * w;
    let vel = ((G - Y0) * dp + BUMP * dw) / dur;
    let acc = ((G - Y0) * ddp + BUMP * ddw) / (dur * dur);
    (pos, vel, acc)
}

fn demo(dur: f64, dt: f64) -> Demonstration {
    let n = (dur / dt).round() as usize;
    let t: Vec<f64> = (0..=n).map(|k| k as f64 * dt).collect();
    let (mut pos, mut vel, mut acc) = (vec![], vec![], vec![]);
    for &tk in &t {
        let (p, v, a) = demo_point(tk, dur);
        pos.push(p);
        vel.push(v);
        acc.push(a);
    }
    Demonstration {
        t,
        pos,
        vel: Some(vel),
        acc: Some(acc),
        ..Default::default()
    }
}

fn demo_rot(t: f64, dur: f64) -> UnitQuaternion<f64> {
    let s = t / dur;
    let (p, _, _) = mj(s);
    let b = (std::f64::consts::PI * s).sin().powi(2);
    let q0 = UnitQuaternion::from_euler_angles(0.1, -0.2, 3.0);
    exp_rv(&(Vector3::new(0.4, -0.8, 1.2) * p + Vector3::new(0.3, 0.3, 0.0) * b)) * q0
}

fn learn_pos(d: &Demonstration) -> CartesianDmp {
    learn_from_demo(&DmpParams::default(), &LearnOptions::default(), d).unwrap()
}

#[test]
fn minimum_jerk_demo_is_reproduced_below_1mm() {
    let d = demo(1.5, 0.01);
    let dmp = learn_pos(&d);
    assert_eq!(dmp.tau(), 1.5);
    let tr = dmp.rollout(0.01).unwrap();
    assert_eq!(tr.len(), d.t.len());
    let e = rmse(&tr.pos, &d.pos).unwrap();
    let m = max_error(&tr.pos, &d.pos).unwrap();
    println!(
        "reproduction (analytic derivatives): RMSE {:.4} mm, max {:.4} mm",
        e * 1e3,
        m * 1e3
    );
    assert!(e < 1e-3 && m < 2e-3);
    // velocities too
    let ev = rmse(&tr.vel, d.vel.as_ref().unwrap()).unwrap();
    assert!(ev < 0.01, "velocity RMSE {ev}");

    // the same from positions only (finite differences)
    let dp = Demonstration::from_positions(d.t.clone(), d.pos.clone());
    let dmp2 = learn_pos(&dp);
    let tr2 = dmp2.rollout(0.01).unwrap();
    let e2 = rmse(&tr2.pos, &d.pos).unwrap();
    println!("reproduction (finite differences): RMSE {:.4} mm", e2 * 1e3);
    assert!(e2 < 1e-3);

    // LWR is the cruder fit, but still reproduces the demonstration closely
    let lwr = LearnOptions {
        regression: Regression::Lwr,
    };
    let dmp3 = learn_from_demo(&DmpParams::default(), &lwr, &d).unwrap();
    let e3 = rmse(&dmp3.rollout(0.01).unwrap().pos, &d.pos).unwrap();
    println!("reproduction (LWR): RMSE {:.4} mm", e3 * 1e3);
    assert!(e3 < 5e-3);

    // a demonstration that does not start at t = 0, sampled at 120 Hz
    let mut d4 = demo(1.5, 1.0 / 120.0);
    d4.t.iter_mut().for_each(|t| *t += 12.3);
    let dmp4 = learn_pos(&d4);
    assert!((dmp4.tau() - 1.5).abs() < 1e-9);
    let tr4 = dmp4.rollout(1.0 / 120.0).unwrap();
    assert!(rmse(&tr4.pos, &d4.pos).unwrap() < 1e-3);
}

#[test]
fn tau_changes_speed_not_path() {
    let d = demo(1.5, 0.01);
    let mut dmp = learn_pos(&d);
    let base = dmp.rollout(0.01).unwrap();
    for tau in [0.75, 3.0, 2.2] {
        dmp.set_tau(tau).unwrap();
        let tr = dmp.rollout(0.01).unwrap();
        let n = (tau / 0.01f64).round() as usize;
        assert_eq!(tr.len(), n + 1);
        assert!(
            (tr.duration() - tau).abs() < 1e-9,
            "duration {}",
            tr.duration()
        );
        let p = pwtd(&tr.pos, &base.pos).unwrap();
        println!("tau {tau}: PWTD to tau = 1.5 is {:.4} mm", p * 1e3);
        assert!(p < 1e-3);
        // the peak speed scales with 1 / tau
        let vmax = tr.speed().into_iter().fold(0.0, f64::max);
        let vbase = base.speed().into_iter().fold(0.0, f64::max);
        assert!((vmax * tau / (vbase * 1.5) - 1.0).abs() < 0.02);
    }
    assert!(matches!(dmp.set_tau(0.0), Err(DmpError::NonPositiveTau(_))));
    assert!(matches!(
        dmp.set_tau(f64::NAN),
        Err(DmpError::NonPositiveTau(_))
    ));
}

#[test]
fn new_goals_give_bounded_unmirrored_variants() {
    let d = demo(1.5, 0.01);
    let dur = 1.5;
    let mut dmp = learn_pos(&d);
    // the demonstrated shape relative to its straight min-jerk line
    let shape = |t: f64| -> Vector3<f64> {
        let (p, _, _) = demo_point(t, dur);
        p - (Y0 + (G - Y0) * mj(t / dur).0)
    };
    // goals: x on the other side of the start, y moved although g - y0 = 0 in the demo,
    // and the context goals of the original work
    let goals = [
        Vector3::new(-0.2, 0.3, 0.9),
        Vector3::new(0.15, -0.25, 0.75),
        Vector3::new(0.4, 0.078, 1.0),
        Vector3::new(0.7, 0.078, 0.7),
    ];
    // the DMP's own point-to-point motion (zero weights) to the demonstrated goal
    let straight_demo = PositionDmp::straight(DmpParams::default(), dur, Y0, G)
        .unwrap()
        .rollout_for(0.01, 3.0 * dur)
        .unwrap();
    let demo_tr = dmp.rollout_for(0.01, 3.0 * dur).unwrap();
    for g in goals {
        dmp.set_goal(g).unwrap();
        let tr = dmp.rollout_for(0.01, 3.0 * dur).unwrap();
        let end = tr.pos.last().unwrap();
        assert!((end - g).norm() < 1e-3, "end {end} vs goal {g}");
        let dg = (g - G).norm();
        // (a) the Pastor system is linear in (g, f): variant = the DMP's straight
        //     point-to-point motion to the new goal + the demonstrated shape, exactly
        let straight = PositionDmp::straight(DmpParams::default(), dur, Y0, g)
            .unwrap()
            .rollout_for(0.01, 3.0 * dur)
            .unwrap();
        let mut dec: f64 = 0.0;
        for k in 0..tr.len() {
            let r = straight.pos[k] + (demo_tr.pos[k] - straight_demo.pos[k]);
            dec = dec.max((tr.pos[k] - r).norm());
        }
        assert!(dec < 1e-9, "decomposition error {dec}");
        // (b) bounded deviation from the minimum-jerk line to the new goal + demo shape
        let mut dev: f64 = 0.0;
        for (k, p) in tr.pos.iter().enumerate().take(151) {
            let t = tr.t[k];
            let reference = Y0 + (g - Y0) * mj(t / dur).0 + shape(t);
            dev = dev.max((p - reference).norm());
        }
        println!(
            "goal {:?}: |g - g_demo| = {dg:.3} m, max deviation from min-jerk line + shape {:.1} mm ({:.0} % of |Δg|)",
            g.as_slice(),
            dev * 1e3,
            100.0 * dev / dg
        );
        assert!(dev < 0.4 * dg + 1e-3, "deviation {dev} for |dg| {dg}");
        // not mirrored, not rescaled: in y the demonstration has g - y0 = 0 and its
        // shape is exactly the lateral bump; the variant carries the same bump (+60 mm at
        // mid-motion) on top of its point-to-point motion, whatever side the goal is on
        let bump_y = tr.pos[75].y - straight.pos[75].y;
        assert!((bump_y - BUMP.y).abs() < 2e-3, "lateral bump {bump_y}");
        let bump_z = tr.pos[75].z - straight.pos[75].z;
        let demo_bump_z = demo_tr.pos[75].z - straight_demo.pos[75].z;
        assert!((bump_z - demo_bump_z).abs() < 1e-9 && demo_bump_z > 0.0);
        // nothing blows up
        let amax = tr.acc.iter().map(|a| a.norm()).fold(0.0, f64::max);
        assert!(amax < 10.0, "max acceleration {amax}");
    }
}

#[test]
fn goal_switch_mid_motion_converges_without_acceleration_jump() {
    let d = demo(1.5, 0.01);
    let g2 = G + Vector3::new(0.1, -0.15, -0.1);
    // max |acc| and max |Δacc| between consecutive steps, goal switched at 0.6 s
    let run = |alpha_g: Option<f64>, dt: f64| -> (Vector3<f64>, f64, f64) {
        let params = DmpParams {
            alpha_g,
            ..DmpParams::default()
        };
        let mut dmp = learn_from_demo(&params, &LearnOptions::default(), &d).unwrap();
        let mut s = dmp.initial_state();
        let mut prev_acc = dmp.acceleration(&s);
        let (mut amax, mut jump): (f64, f64) = (0.0, 0.0);
        let n = (4.5 / dt).round() as usize;
        let k_switch = (0.6 / dt).round() as usize;
        for k in 0..n {
            if k == k_switch {
                dmp.set_goal(g2).unwrap();
            }
            dmp.step(&mut s, dt, 0.0).unwrap();
            let a = dmp.acceleration(&s);
            amax = amax.max(a.norm());
            jump = jump.max((a - prev_acc).norm());
            prev_acc = a;
        }
        (s.y, amax, jump)
    };
    let (end, amax, jump) = run(Some(12.5), 0.01);
    let (_, _, jump_fine) = run(Some(12.5), 0.001);
    let (end_nf, amax_nf, jump_nf) = run(None, 0.01);
    let (_, _, jump_nf_fine) = run(None, 0.001);
    println!(
        "goal switch at 0.6 s by {:.0} mm: end error {:.4} mm; max |acc| {amax:.2} m/s² (no filter {amax_nf:.2}); \
         max |Δacc| per step at dt 10 ms / 1 ms: filtered {jump:.3} / {jump_fine:.4}, unfiltered {jump_nf:.3} / {jump_nf_fine:.3} m/s²",
        (g2 - G).norm() * 1e3,
        (end - g2).norm() * 1e3
    );
    assert!((end - g2).norm() < 1e-3);
    assert!((end_nf - g2).norm() < 1e-3);
    assert!(amax < 5.0, "max acceleration {amax}");
    // continuous acceleration: the step-to-step change shrinks with dt (no jump) ...
    assert!(jump_fine < 0.2 * jump, "{jump_fine} vs {jump}");
    // ... whereas without the goal filter the acceleration jumps, whatever the step
    assert!(jump_nf_fine > 0.8 * jump_nf && jump_nf > 5.0 * jump);
}

#[test]
fn phase_stopping_slows_the_phase_when_the_robot_lags() {
    let d = demo(1.5, 0.01);
    let params = DmpParams {
        alpha_e: 100.0,
        ..DmpParams::default()
    };
    let dmp = learn_from_demo(&params, &LearnOptions::default(), &d).unwrap();
    let mut free = dmp.initial_state();
    let mut held = dmp.initial_state();
    let mut reset = dmp.initial_state();
    for _ in 0..100 {
        dmp.step(&mut free, 0.01, 0.0).unwrap();
        // the robot is blocked at the start: the measured position stays at y0
        dmp.step_tracking(&mut held, 0.01, &Y0, None, TrackingMode::KeepReference)
            .unwrap();
        dmp.step_tracking(&mut reset, 0.01, &Y0, None, TrackingMode::ResetToMeasured)
            .unwrap();
    }
    println!(
        "phase after 1 s: free {:.4}, blocked robot (reference kept) {:.4}, blocked robot (reset to measured) {:.4}",
        free.x, held.x, reset.x
    );
    assert!((free.x - (-params.alpha_x / 1.5f64).exp()).abs() < 1e-9);
    assert!(
        held.x > 0.3 && held.x > 5.0 * free.x,
        "phase should nearly stop: {}",
        held.x
    );
    assert!(
        reset.x > 2.0 * free.x,
        "phase should slow down: {}",
        reset.x
    );
    assert!(
        (reset.y - Y0).norm() < 0.03,
        "reset state stays near the blocked robot"
    );
    // without phase stopping the gain is zero and nothing slows
    let d0 = learn_pos(&d);
    let mut s0 = d0.initial_state();
    for _ in 0..100 {
        d0.step_tracking(&mut s0, 0.01, &Y0, None, TrackingMode::KeepReference)
            .unwrap();
    }
    assert!((s0.x - free.x).abs() < 1e-12);
    // constant error: exact slowdown
    let mut s = dmp.initial_state();
    dmp.step(&mut s, 0.5, 0.01).unwrap();
    assert!((s.x - (-params.alpha_x * 0.5 / (1.5 * 2.0)).exp()).abs() < 1e-12);
    // bad inputs
    assert!(matches!(
        dmp.step(&mut s, 0.01, f64::NAN),
        Err(DmpError::NonFinite { .. })
    ));
    assert!(matches!(
        dmp.step(&mut s, 0.01, -1.0),
        Err(DmpError::InvalidParameter { .. })
    ));
    assert!(matches!(
        dmp.step(&mut s, 0.0, 0.0),
        Err(DmpError::NonPositiveDt(_))
    ));
    let nan = Vector3::new(f64::NAN, 0.0, 0.0);
    assert!(dmp
        .step_tracking(&mut s, 0.01, &nan, None, TrackingMode::KeepReference)
        .is_err());
}

fn demo_with_rot(dur: f64, dt: f64) -> Demonstration {
    let mut d = demo(dur, dt);
    d.rot = Some(d.t.iter().map(|&t| demo_rot(t, dur)).collect());
    d
}

#[test]
fn batch_rollout_to_many_goals_equals_one_rollout_per_goal() {
    let dmp = learn_pos(&demo_with_rot(1.5, 0.01));
    let goals = [
        Vector3::new(0.5, 0.1, 0.3),
        Vector3::new(-0.2, 0.0, 0.4),
        dmp.start(),
        Vector3::new(0.4, -0.3, -0.1),
        // far from the DMP's own goal, which the batch's affine map is built around
        Vector3::new(3.0, -2.5, 1.5),
    ];
    let batch = dmp.rollout_goals(&goals, 0.01, 2.0).unwrap();
    assert_eq!(batch.len(), goals.len());
    for (g, b) in goals.iter().zip(&batch) {
        let mut one = dmp.clone();
        one.set_goal(*g).unwrap();
        let r = one.rollout_for(0.01, 2.0).unwrap();
        assert_eq!(r.t, b.t);
        for k in 0..r.len() {
            assert!((r.pos[k] - b.pos[k]).norm() < 1e-12, "goal {g:?} step {k}");
            assert!((r.vel[k] - b.vel[k]).norm() < 1e-10);
            assert!((r.acc[k] - b.acc[k]).norm() < 1e-8);
            let (qa, qb) = (r.rot.as_ref().unwrap()[k], b.rot.as_ref().unwrap()[k]);
            assert!(angle_between(&qa, &qb) < 1e-10, "orientation at step {k}");
        }
    }
    // a non-finite goal is refused, naming its row
    let bad = [goals[0], Vector3::new(0.1, f64::NAN, 0.0)];
    assert!(matches!(
        dmp.rollout_goals(&bad, 0.01, 1.0),
        Err(DmpError::NonFinite {
            what: "goals",
            index: 1
        })
    ));
}

#[test]
fn online_stepping_equals_rollout() {
    let d = demo_with_rot(1.5, 0.01);
    let dmp = learn_pos(&d);
    let tr = dmp.rollout_for(0.01, 2.0).unwrap();
    let rot = tr.rot.as_ref().unwrap();
    let mut s = dmp.initial_state();
    for k in 0..tr.len() {
        assert!((s.y - tr.pos[k]).norm() < 1e-12, "step {k}");
        assert!((dmp.velocity(&s) - tr.vel[k]).norm() < 1e-12);
        assert!((dmp.acceleration(&s) - tr.acc[k]).norm() < 1e-9);
        let r = s.rot.as_ref().unwrap();
        assert!(angle_between(&r.q, &rot[k]) < 1e-12);
        dmp.step(&mut s, 0.01, 0.0).unwrap();
    }
    // a state without orientation part is refused
    let mut bad = dmp.initial_state();
    bad.rot = None;
    assert!(matches!(
        dmp.step(&mut bad, 0.01, 0.0),
        Err(DmpError::DimensionMismatch { .. })
    ));
}

#[test]
fn states_from_visits_what_stepping_visits() {
    let d = demo_with_rot(1.5, 0.01);
    let mut dmp = learn_pos(&d).position().clone();
    dmp.set_goal(dmp.goal() + Vector3::new(0.1, -0.05, 0.2))
        .unwrap();
    // a motion that starts moving, heading for an older goal
    let start = dmp.moving_start_state(Vector3::new(0.2, 0.0, -0.1), Some(dmp.goal() * 0.5));
    let states = dmp.states_from(&start, 0.01, 300).unwrap();
    assert_eq!(states.len(), 300);
    let mut s = start;
    for (k, got) in states.iter().enumerate() {
        dmp.step(&mut s, 0.01, 0.0).unwrap();
        assert_eq!(*got, s, "step {k}");
    }
    let mut bad = start;
    bad.y.x = f64::NAN;
    assert!(dmp.states_from(&bad, 0.01, 3).is_err());
    assert!(dmp.states_from(&start, 0.0, 3).is_err());
}

#[test]
fn quaternion_dmp_reproduces_orientation_and_reaches_new_goal() {
    let d = demo_with_rot(1.5, 0.01);
    let q = d.rot.clone().unwrap();
    let mut dmp = QuaternionDmp::learn(
        &DmpParams::default(),
        &LearnOptions::default(),
        &d.t,
        &q,
        None,
        None,
    )
    .unwrap();
    let tr = dmp.rollout(0.01).unwrap();
    let err = tr
        .rot
        .iter()
        .zip(&q)
        .map(|(a, b)| angle_between(a, b))
        .fold(0.0, f64::max);
    println!("orientation reproduction: max error {:.4}°", err / DEG);
    assert!(err < 0.5 * DEG);
    // new goal, 60° further about z
    let g2 = UnitQuaternion::from_euler_angles(0.0, 0.0, 60.0 * DEG) * dmp.goal();
    dmp.set_goal(g2).unwrap();
    let tr2 = dmp.rollout_for(0.01, 4.5).unwrap();
    let end_err = angle_between(tr2.rot.last().unwrap(), &g2);
    println!("new goal orientation: end error {:.4}°", end_err / DEG);
    assert!(end_err < 0.1 * DEG);
    let wmax = tr2.ang_vel.iter().map(|w| w.norm()).fold(0.0, f64::max);
    assert!(wmax < 5.0, "max angular velocity {wmax}");
    // goal switch mid-motion in the Cartesian DMP
    let mut c = learn_pos(&d);
    let mut s = c.initial_state();
    for k in 0..450 {
        if k == 50 {
            c.set_goal_orientation(g2).unwrap();
        }
        c.step(&mut s, 0.01, 0.0).unwrap();
    }
    assert!(angle_between(&s.rot.unwrap().q, &g2) < 0.1 * DEG);
}

#[test]
fn bad_input_gives_specific_errors() {
    let p = DmpParams::default();
    let o = LearnOptions::default();
    let d = demo(1.5, 0.01);
    let learn = |t: &[f64], x: &[Vector3<f64>]| PositionDmp::learn(&p, &o, t, x, None, None);
    assert!(matches!(learn(&[], &[]), Err(DmpError::EmptyDemonstration)));
    assert!(matches!(learn(&[0.0], &[Y0]), Err(DmpError::SingleSample)));
    let mut t = d.t.clone();
    t[10] = f64::NAN;
    assert!(matches!(
        learn(&t, &d.pos),
        Err(DmpError::NonFinite {
            what: "times",
            index: 10
        })
    ));
    let mut x = d.pos.clone();
    x[3].y = f64::INFINITY;
    assert!(matches!(
        learn(&d.t, &x),
        Err(DmpError::NonFinite {
            what: "positions",
            index: 3
        })
    ));
    let mut t = d.t.clone();
    t[20] = t[19];
    assert!(matches!(
        learn(&t, &d.pos),
        Err(DmpError::NonMonotonicTime { index: 20, .. })
    ));
    assert!(matches!(
        learn(&d.t, &d.pos[..100]),
        Err(DmpError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        learn(&d.t[..30], &d.pos[..30]),
        Err(DmpError::TooFewSamples {
            samples: 30,
            num_basis: 50
        })
    ));
    let vel = d.vel.clone().unwrap();
    assert!(matches!(
        PositionDmp::learn(&p, &o, &d.t, &d.pos, Some(&vel[..5]), None),
        Err(DmpError::DimensionMismatch { .. })
    ));
    let bad = DmpParams { num_basis: 1, ..p };
    assert!(matches!(
        PositionDmp::learn(&bad, &o, &d.t, &d.pos, None, None),
        Err(DmpError::InvalidParameter {
            name: "num_basis",
            ..
        })
    ));
    let neg = LearnOptions {
        regression: Regression::Ridge { lambda: -1.0 },
    };
    assert!(matches!(
        PositionDmp::learn(&p, &neg, &d.t, &d.pos, None, None),
        Err(DmpError::InvalidParameter { .. })
    ));
    let dmp = learn_pos(&d);
    assert!(matches!(dmp.rollout(0.0), Err(DmpError::NonPositiveDt(_))));
    assert!(matches!(
        dmp.rollout(-0.01),
        Err(DmpError::NonPositiveDt(_))
    ));
    assert!(matches!(
        PositionDmp::new(p, -1.0, Y0, G, DMatrix::zeros(3, 50)),
        Err(DmpError::NonPositiveTau(_))
    ));
    assert!(matches!(
        PositionDmp::new(p, 1.0, Y0, G, DMatrix::zeros(3, 49)),
        Err(DmpError::DimensionMismatch { .. })
    ));
    let mut dm = dmp.clone();
    assert!(dm.set_goal(Vector3::new(f64::NAN, 0.0, 0.0)).is_err());
    assert!(matches!(
        dm.set_goal_orientation(UnitQuaternion::identity()),
        Err(DmpError::DimensionMismatch { .. })
    ));
    let mut pd = dmp.position().clone();
    assert!(pd.set_weights_flat(&[0.0; 10]).is_err());
    let flat = pd.weights_flat();
    pd.set_weights_flat(&flat).unwrap();
    assert_eq!(pd.weights(), dmp.position().weights());
    // non-unit quaternion in a demonstration
    let qbad =
        vec![
            UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(f64::NAN, 0.0, 0.0, 0.0));
            d.t.len()
        ];
    assert!(matches!(
        QuaternionDmp::learn(&p, &o, &d.t, &qbad, None, None),
        Err(DmpError::NonFinite {
            what: "orientations",
            ..
        })
    ));
}

fn tmp_path(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("hsr_dmp_test_{}_{name}", std::process::id()))
}

#[test]
fn yaml_round_trip_and_validation() {
    let d = demo_with_rot(1.5, 0.01);
    let dmp = learn_pos(&d);
    let info = DmpInfo {
        name: "handover_test".into(),
        frame: "base_link".into(),
        provenance: Some(Provenance {
            source_bag: Some("bags/kth_handover_demo".into()),
            topic: Some("/mocap/baton".into()),
            segment_start: Some(1.9),
            segment_end: Some(3.3),
            notes: None,
        }),
    };
    let path = tmp_path("round_trip.yaml");
    dmp.save_yaml(&path, &info).unwrap();
    let (back, info2) = CartesianDmp::load_yaml(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    assert_eq!(info2, info);
    assert_eq!(back.params(), dmp.params());
    assert_eq!(back.tau(), dmp.tau());
    let (a, b) = (dmp.rollout(0.01).unwrap(), back.rollout(0.01).unwrap());
    assert!(max_error(&a.pos, &b.pos).unwrap() < 1e-12);
    assert!(text.contains("units:") && text.contains("metres") && text.contains("orientation:"));

    let file = DmpFile::from_dmp(&dmp, &info);
    let good = file.to_yaml_string().unwrap();
    assert!(DmpFile::from_yaml_str(&good).is_ok());
    // dimension mismatch
    let mut f = file.clone();
    f.weights.y.pop();
    assert!(matches!(
        DmpFile::from_yaml_str(&f.to_yaml_string().unwrap()),
        Err(DmpError::DimensionMismatch { .. })
    ));
    // NaN weight
    let mut f = file.clone();
    f.weights.x[3] = f64::NAN;
    assert!(matches!(
        DmpFile::from_yaml_str(&f.to_yaml_string().unwrap()),
        Err(DmpError::NonFinite { .. })
    ));
    // non-positive tau
    let mut f = file.clone();
    f.tau = 0.0;
    assert!(matches!(
        DmpFile::from_yaml_str(&f.to_yaml_string().unwrap()),
        Err(DmpError::NonPositiveTau(_))
    ));
    // wrong units
    let mut f = file.clone();
    f.units.length = "millimetres".into();
    assert!(matches!(
        DmpFile::from_yaml_str(&f.to_yaml_string().unwrap()),
        Err(DmpError::InvalidFile(_))
    ));
    // not a unit quaternion
    let mut f = file.clone();
    if let Some(o) = f.orientation.as_mut() {
        o.q0.w = 2.0;
    }
    assert!(matches!(
        DmpFile::from_yaml_str(&f.to_yaml_string().unwrap()),
        Err(DmpError::InvalidFile(_))
    ));
    // unknown field / syntax
    assert!(matches!(
        DmpFile::from_yaml_str(&format!("{good}\nbogus: 1\n")),
        Err(DmpError::Yaml(_))
    ));
    assert!(matches!(
        DmpFile::from_yaml_str("name: [unclosed"),
        Err(DmpError::Yaml(_))
    ));
    // missing file
    assert!(matches!(
        DmpFile::load_yaml(tmp_path("does_not_exist.yaml")),
        Err(DmpError::Io { .. })
    ));
    // position-only DMP has no orientation section
    let pos_only = CartesianDmp::from_position(dmp.position().clone());
    let txt = DmpFile::from_dmp(&pos_only, &info)
        .to_yaml_string()
        .unwrap();
    assert!(!txt.contains("orientation"));
    assert!(DmpFile::from_yaml_str(&txt)
        .unwrap()
        .to_dmp()
        .unwrap()
        .orientation()
        .is_none());
}

#[test]
fn noisy_mocap_demo_through_preprocessing() {
    // 120 Hz mocap: rest 0.5 s, motion 1.5 s, rest 0.5 s; 2 mm noise; duplicated frames
    let mut rng = crate::rng::Rng::new(0x1234_5678_9abc_def1);
    let dt = 1.0 / 120.0;
    let (mut t, mut p, mut q) = (vec![], vec![], vec![]);
    let mut truth = vec![];
    for k in 0..300 {
        let tk = k as f64 * dt;
        let tm = (tk - 0.5).clamp(0.0, 1.5);
        let (pk, _, _) = demo_point(tm, 1.5);
        truth.push((tk, pk));
        let noise = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.002;
        let mut pn = pk + noise;
        let mut qn = demo_rot(tm, 1.5);
        if k % 17 == 5 && k > 0 {
            // duplicated frame: same pose as before, new time stamp
            pn = p[p.len() - 1];
            qn = q[q.len() - 1];
        }
        t.push(tk);
        p.push(pn);
        q.push(qn);
        if k % 41 == 7 {
            // repeated time stamp
            t.push(tk);
            p.push(pn);
            q.push(qn);
        }
    }
    let opts = PreprocessOptions {
        segment: Some((0.5, 2.0)),
        period: 0.01,
        cutoff_hz: Some(6.0),
        rebase_time: true,
    };
    let demo = prepare_demonstration(&t, &p, &q, &opts).unwrap();
    assert!((demo.t.last().unwrap() - 1.5).abs() < 0.011);
    let dmp = learn_pos(&demo);
    let tr = dmp.rollout(0.01).unwrap();
    let clean: Vec<Vector3<f64>> =
        tr.t.iter()
            .map(|&tt| demo_point(tt.min(1.5), 1.5).0)
            .collect();
    let e = pwtd(&tr.pos, &clean).unwrap();
    println!(
        "noisy mocap -> DMP: PWTD to the clean motion {:.2} mm",
        e * 1e3
    );
    assert!(e < 3e-3);
    let rot = tr.rot.clone().unwrap();
    let rerr = rot
        .iter()
        .zip(&tr.t)
        .map(|(r, &tt)| angle_between(r, &demo_rot(tt.min(1.5), 1.5)))
        .fold(0.0, f64::max);
    assert!(rerr < 2.0 * DEG, "orientation error {}°", rerr / DEG);
    // smoothness: the DMP roll-out vs the clean motion and the raw noisy samples
    let ts: Vec<f64> = (0..=150).map(|k| k as f64 * 0.01).collect();
    let clean_vel: Vec<Vector3<f64>> = ts.iter().map(|&tt| demo_point(tt, 1.5).1).collect();
    let dlj_clean = metrics::dlj(&ts, &clean_vel).unwrap();
    let raw_t: Vec<f64> = (60..240).map(|k| k as f64 * dt).collect();
    let raw_p: Vec<Vector3<f64>> = (60..240).map(|k| p[k]).collect();
    let (raw_v, _) = derivatives::central_differences(&raw_t, &raw_p).unwrap();
    let dlj_raw = metrics::dlj(&raw_t, &raw_v).unwrap();
    let dlj_dmp = metrics::dlj(&tr.t, &tr.vel).unwrap();
    let sal_dmp = metrics::sal(&tr.speed(), 100.0, &metrics::SalParams::default()).unwrap();
    let clean_speed: Vec<f64> = clean_vel.iter().map(|v| v.norm()).collect();
    let sal_clean = metrics::sal(&clean_speed, 100.0, &metrics::SalParams::default()).unwrap();
    println!(
        "smoothness: DLJ clean {dlj_clean:.2}, raw mocap {dlj_raw:.2}, DMP {dlj_dmp:.2}; SAL clean {sal_clean:.3}, DMP {sal_dmp:.3}"
    );
    assert!(dlj_dmp > dlj_raw + 3.0);
    assert!((sal_dmp - sal_clean).abs() < 0.3);
}
