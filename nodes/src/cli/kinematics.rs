//! `handover fk` and `handover ik`: the HSR's whole-body kinematics from the command line,
//! as JSON (operators use them to check a hand-over position).

use std::{path::PathBuf, process::ExitCode};

use clap::{value_parser, Arg, ArgAction, ArgMatches, Command};
use hsr_handover::motion::kinematics::{
    HsrKinematics, IkError, IkOptions, IkTarget, OrientationGoal, WholeBody, WHOLE_BODY_JOINTS,
};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use serde_json::{json, Value};
use tokio::runtime::Runtime;

use super::{args::usage, CmdResult};

/// The pose IK starts from unless `--from` says otherwise: the HSR carrying an object in
/// front of its chest (the fake HSR's start pose), base at the odom origin.
const CARRY_POSE: [(&str, f64); 5] = [
    ("arm_lift_joint", 0.05),
    ("arm_flex_joint", -0.7),
    ("arm_roll_joint", 0.0),
    ("wrist_flex_joint", -0.87),
    ("wrist_roll_joint", 0.0),
];

fn urdf_arg() -> Arg {
    Arg::new("urdf")
        .long("urdf")
        .value_parser(value_parser!(PathBuf))
        .help("URDF file (the project's urdf/hsrb.urdf, the official hsrb4s.urdf, ...) [default: embedded urdf/hsrb.urdf]")
}

pub fn commands() -> Vec<Command> {
    vec![
        Command::new("fk")
            .about("Forward kinematics: the pose of hand_palm_link for given joints, as JSON")
            .arg(
                Arg::new("joints")
                    .long("joints")
                    .required(true)
                    .help("name=value,... of odom_x, odom_y, odom_t, arm_lift_joint, arm_flex_joint, arm_roll_joint, wrist_flex_joint, wrist_roll_joint (m, rad); missing joints are 0"),
            )
            .arg(urdf_arg()),
        Command::new("ik")
            .about("Whole-body inverse kinematics for a hand pose, as JSON (exit code 1 if unreachable)")
            .arg(
                Arg::new("target")
                    .long("target")
                    .required(true)
                    .allow_hyphen_values(true)
                    .help("x,y,z[,roll,pitch,yaw] of hand_palm_link in base_footprint (m, rad); without the angles the held object is kept upright, yaw free"),
            )
            .arg(
                Arg::new("from")
                    .long("from")
                    .help("name=value,... joints to start from (warm start) [default: the carry pose, base at the origin]"),
            )
            .arg(
                Arg::new("arm-only")
                    .long("arm-only")
                    .action(ArgAction::SetTrue)
                    .help("keep the base where it is"),
            )
            .arg(
                Arg::new("position-only")
                    .long("position-only")
                    .action(ArgAction::SetTrue)
                    .conflicts_with("arm-only")
                    .help("ignore the orientation (without angles in --target)"),
            )
            .arg(urdf_arg()),
    ]
}

pub fn dispatch(name: &str, a: &ArgMatches, _rt: &Runtime) -> Option<CmdResult> {
    match name {
        "fk" => Some(fk(a)),
        "ik" => Some(ik(a)),
        _ => None,
    }
}

fn model(a: &ArgMatches) -> Result<HsrKinematics, String> {
    match a.get_one::<PathBuf>("urdf") {
        None => Ok(HsrKinematics::default_model()),
        Some(p) => HsrKinematics::from_urdf_file(p).map_err(|e| e.to_string()),
    }
}

/// `name=value,...` onto `q` (whole-body joints only; finite values within the limits).
pub fn parse_joints(kin: &HsrKinematics, text: &str, q: &mut WholeBody) -> Result<(), String> {
    let limits = kin.limits();
    for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (name, value) = item
            .split_once('=')
            .ok_or_else(|| format!("{item:?} is not name=value"))?;
        let (name, value) = (name.trim(), value.trim());
        let i = WHOLE_BODY_JOINTS
            .iter()
            .position(|j| *j == name)
            .ok_or_else(|| {
                format!(
                    "unknown joint {name:?} (known: {})",
                    WHOLE_BODY_JOINTS.join(", ")
                )
            })?;
        let v: f64 = value
            .parse()
            .map_err(|_| format!("{name}: {value:?} is not a number"))?;
        let l = &limits[i];
        if !v.is_finite() || !l.contains(v, 0.0) {
            return Err(format!(
                "{name} = {value} is outside its limits [{}, {}]",
                l.lower, l.upper
            ));
        }
        q[i] = v;
    }
    Ok(())
}

fn numbers(text: &str) -> Result<Vec<f64>, String> {
    text.split(',')
        .map(|s| {
            let s = s.trim();
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("{s:?} is not a finite number"))
        })
        .collect()
}

fn pose_json(p: &Isometry3<f64>) -> Value {
    let t = p.translation.vector;
    let r = p.rotation;
    let (roll, pitch, yaw) = r.euler_angles();
    json!({
        "position": [t.x, t.y, t.z],
        "orientation_xyzw": [r.i, r.j, r.k, r.w],
        "rpy": [roll, pitch, yaw],
    })
}

fn joints_json(q: &WholeBody) -> Value {
    Value::Object(
        WHOLE_BODY_JOINTS
            .iter()
            .enumerate()
            .map(|(i, n)| (n.to_string(), json!(q[i])))
            .collect(),
    )
}

fn print(v: &Value) -> Result<(), String> {
    println!(
        "{}",
        serde_json::to_string_pretty(v).map_err(|e| e.to_string())?
    );
    Ok(())
}

fn fk(a: &ArgMatches) -> CmdResult {
    let kin = model(a)?;
    let mut q = WholeBody::zeros();
    parse_joints(
        &kin,
        a.get_one::<String>("joints").ok_or("no --joints")?,
        &mut q,
    )
    .map_err(usage)?;
    let arm = hsr_handover::motion::kinematics::arm_of(&q);
    let up = kin.hand_pose(&q).rotation * hsr_handover::motion::kinematics::HAND_UP_AXIS;
    print(&json!({
        "joints": joints_json(&q),
        "hand_palm_link": {
            "odom": pose_json(&kin.hand_pose(&q)),
            "base_footprint": pose_json(&kin.hand_pose_in_base(&arm)),
        },
        "up_axis_odom": [up.x, up.y, up.z],
        "arm_smallest_singular_value": kin.arm_singular_values(&arm)[4],
    }))?;
    Ok(ExitCode::SUCCESS)
}

fn ik(a: &ArgMatches) -> CmdResult {
    let kin = model(a)?;
    let t = numbers(a.get_one::<String>("target").ok_or("no --target")?).map_err(usage)?;
    let mut seed = WholeBody::zeros();
    for (n, v) in CARRY_POSE {
        parse_joints(&kin, &format!("{n}={v}"), &mut seed)?;
    }
    if let Some(from) = a.get_one::<String>("from") {
        parse_joints(&kin, from, &mut seed).map_err(usage)?;
    }
    // target in base_footprint of the seed's base pose → odom
    let base = hsr_handover::motion::kinematics::base_pose(
        &hsr_handover::motion::kinematics::base_of(&seed),
    );
    let position = match t.len() {
        3 | 6 => {
            base.transform_point(&Vector3::new(t[0], t[1], t[2]).into())
                .coords
        }
        n => return Err(usage(format!("--target needs 3 or 6 numbers, got {n}"))),
    };
    let orientation = if t.len() == 6 {
        OrientationGoal::Full(base.rotation * UnitQuaternion::from_euler_angles(t[3], t[4], t[5]))
    } else if a.get_flag("position-only") {
        OrientationGoal::Free
    } else {
        OrientationGoal::Upright {
            axis_world: Vector3::z(),
        }
    };
    let target = IkTarget {
        position,
        orientation,
    };
    let opts = IkOptions {
        lock_base: a.get_flag("arm-only"),
        ..IkOptions::default()
    };
    match kin.ik_prefer_arm(&target, &seed, &opts) {
        Ok(sol) => {
            let moved = (0..3).any(|i| (sol.q[i] - seed[i]).abs() > 1e-9);
            print(&json!({
                "reachable": true,
                "joints": joints_json(&sol.q),
                "base_moves": moved,
                "hand_palm_link": {
                    "odom": pose_json(&kin.hand_pose(&sol.q)),
                    "base_footprint": pose_json(&(base.inverse() * kin.hand_pose(&sol.q))),
                },
                "position_error_m": sol.position_error,
                "orientation_error_rad": sol.orientation_error,
                "iterations": sol.iterations,
            }))?;
            Ok(ExitCode::SUCCESS)
        }
        Err(IkError::Unreachable {
            residual_m,
            residual_rad,
            best,
        }) => {
            print(&json!({
                "reachable": false,
                "reason": format!("unreachable: the closest configuration within the joint limits misses by {residual_m:.4} m, {residual_rad:.4} rad"),
                "closest": {
                    "joints": joints_json(&best),
                    "hand_palm_link_odom": pose_json(&kin.hand_pose(&best)),
                },
            }))?;
            Ok(ExitCode::from(1))
        }
        Err(e) => Err(e.to_string().into()),
    }
}
