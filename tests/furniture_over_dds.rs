//! Hand-overs among furniture over DDS: the fake HSR in a world file (its `/scan` ray-cast
//! in it, contacts on `/fake_hsr/contacts`), `dmp_executor` reading `/scan`,
//! `handover_policy`, and the test as perception (the receiver's context in
//! `base_footprint`, from the odometry) and as the operator. The scenarios are
//! `hsr_handover::robot::furniture`'s: a footstool pushed into the base's way (the base
//! stops, its part is shortened, the hand-over completes), a chair pushed into it (blocked:
//! the goal waits with the reason, then gives up), a wall behind the robot (the retreat), a
//! bed edge between the robot and a lying receiver, a table between it and a sitting one
//! (the arm lifts the hand over the table first). Every one: no contact of the base or the
//! arm (the fake HSR's collision model), the base never inside the margin.

use std::time::Duration;

use hsr_handover::{
    motion::{
        base_clearance::HSR_FOOTPRINT_RADIUS,
        kinematics::{whole_body, HsrKinematics, ARM_JOINTS},
    },
    perception::posture::Posture,
    robot::furniture,
};
use hsr_handover_msgs::{
    geometry_msgs::Point,
    hsr_handover_msgs::{
        ExecuteHandoverGoal, ExecuteHandoverResult as R, ExecutionStatus, ReceiverContext,
    },
    nav_msgs::Odometry,
    sensor_msgs::JointState,
    std_msgs::{Header, String as StringMsg},
    visualization_msgs::MarkerArray,
};
use hsr_handover_nodes::{
    convert::stamp_now,
    dmp_executor, fake_hsr, handover_policy,
    ros::{params::NoParams, qos, RosArgs, RosNode},
};
use hsr_handover_tests::{collect, private_domain, ros_args, wait_for, Operator};

/// The executor's margin (`params/dmp_executor.yaml`, `base.margin`) less 1 cm for the
/// controller's tracking of the plan.
const MARGIN: f64 = 0.1 - 0.01;

struct Outcome {
    result: hsr_handover_msgs::hsr_handover_msgs::ExecuteHandoverResult,
    contacts: Vec<String>,
    statuses: Vec<String>,
    /// Least distance of the base's footprint to the furniture it could touch (m).
    min_clearance: f64,
    /// The furniture the executor drew with its last plan's markers (ns `scene`).
    scene_markers: Vec<String>,
    /// Least gap of the arm to the furniture or the robot itself (collision model, from the
    /// joint states and the odometry; m) and what it was near.
    arm_gap: f64,
    arm_near: String,
}

async fn run(name: &str, domain: u16, receiver_timeout: f64) -> Outcome {
    let f = furniture::scenarios()
        .into_iter()
        .find(|f| f.name == name)
        .expect("a scenario");
    let s = &f.scenario;
    let dir = std::env::temp_dir().join(format!("hsr_furniture_{name}_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let world_file = dir.join("world.yaml");
    std::fs::write(&world_file, serde_yaml::to_string(&s.world).unwrap()).unwrap();
    let dds = private_domain(domain);
    let (rx, ry) = (s.receiver.x, s.receiver.y);
    let robot = tokio::spawn(fake_hsr::run(
        ros_args(&[
            &format!("world_file:={}", world_file.display()),
            &format!("receiver.position:=[{rx}, {ry}]"),
            "receiver.behaviour:=takes",
        ]),
        dds.clone(),
    ));
    // the executor knows the furniture there from the start (its scene file: the same
    // world; what is pushed in later it must see with its laser)
    let exec = tokio::spawn(dmp_executor::run(
        ros_args(&[&format!("arm.scene_file:={}", world_file.display())]),
        dds.clone(),
    ));
    let policy = tokio::spawn(handover_policy::run(ros_args(&[]), dds.clone()));
    let (mut t, _): (RosNode, NoParams) =
        RosNode::start("furniture_test", &RosArgs::default(), &dds).unwrap();
    let contexts = t
        .publisher::<ReceiverContext>("/handover/receiver_context", qos::reliable(10))
        .unwrap();
    let odom = collect(
        t.subscription::<Odometry>("/omni_base_controller/wheel_odom", qos::reliable(10))
            .unwrap(),
    );
    let markers = collect(
        t.subscription::<MarkerArray>("/handover/markers", qos::reliable(10))
            .unwrap(),
    );
    let joints = collect(
        t.subscription::<JointState>("/joint_states", qos::sensor())
            .unwrap(),
    );
    let contacts = collect(
        t.subscription::<StringMsg>("/fake_hsr/contacts", qos::reliable(10))
            .unwrap(),
    );
    let status = collect(
        t.subscription::<ExecutionStatus>("/handover/status", qos::reliable(10))
            .unwrap(),
    );
    let operator = Operator::new(&mut t);
    // perception: the receiver where they are in the world, seen from where the base is
    let posture = s.posture.to_msg();
    {
        let odom = odom.clone();
        tokio::spawn(async move {
            loop {
                if let Some((_, o)) = odom.lock().unwrap().last() {
                    let p = &o.pose.pose;
                    let yaw = hsr_handover_nodes::convert::yaw_of(&p.orientation).unwrap_or(0.0);
                    let (dx, dy) = (rx - p.position.x, ry - p.position.y);
                    let (sn, cs) = yaw.sin_cos();
                    let _ = contexts.publish(ReceiverContext {
                        header: Header::new("base_footprint", stamp_now()),
                        posture,
                        confidence: 1.0,
                        receiver_position: Point {
                            x: cs * dx + sn * dy,
                            y: -sn * dx + cs * dy,
                            z: 0.9,
                        },
                        ..Default::default()
                    });
                }
                tokio::time::sleep(Duration::from_millis(100)).await;
            }
        });
    }
    wait_for(20.0, "odometry", || !odom.lock().unwrap().is_empty()).await;
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let result = tokio::time::timeout(
        Duration::from_secs(90),
        operator.client.execute(
            ExecuteHandoverGoal {
                receiver_timeout,
                pull_timeout: 10.0,
                ..Default::default()
            },
            |_| {},
            Duration::from_secs(20),
            Duration::from_secs(90),
        ),
    )
    .await
    .expect("a result in time")
    .expect("a result");
    tokio::time::sleep(Duration::from_millis(300)).await;
    // the base's clearance along the odometry, with the world as it was then
    let mut world = s.world.clone();
    let mut min_clearance = f64::INFINITY;
    for (_, o) in odom.lock().unwrap().iter() {
        let xy = [o.pose.pose.position.x, o.pose.pose.position.y];
        world.base_at(xy);
        if let Some((_, gap)) = world.base_clearance(xy, HSR_FOOTPRINT_RADIUS) {
            min_clearance = min_clearance.min(gap);
        }
    }
    // the arm's gap, each joint state with the odometry received last before it
    let kin = HsrKinematics::default_model();
    let (mut arm_gap, mut arm_near) = (f64::INFINITY, String::new());
    {
        let odom = odom.lock().unwrap();
        let mut world = s.world.clone();
        let mut k = 0;
        for (at, js) in joints.lock().unwrap().iter() {
            while k + 1 < odom.len() && odom[k + 1].0 <= *at {
                k += 1;
            }
            let Some((_, o)) = odom.get(k) else { continue };
            let arm: Option<Vec<f64>> = ARM_JOINTS
                .iter()
                .map(|n| js.name.iter().position(|m| m == n).map(|i| js.position[i]))
                .collect();
            let Some(arm) = arm else { continue };
            let p = &o.pose.pose;
            let yaw = hsr_handover_nodes::convert::yaw_of(&p.orientation).unwrap_or(0.0);
            let q = whole_body(
                [p.position.x, p.position.y, yaw],
                [arm[0], arm[1], arm[2], arm[3], arm[4]],
            );
            world.base_at([p.position.x, p.position.y]);
            let (gap, part, with) = world.arm_clearance(&kin, &q);
            if gap < arm_gap {
                (arm_gap, arm_near) = (gap, format!("the {part} to {with}"));
            }
        }
    }
    let scene_markers: Vec<String> = markers
        .lock()
        .unwrap()
        .last()
        .map(|(_, m)| {
            m.markers
                .iter()
                .filter(|k| k.ns == "scene")
                .map(|k| k.text.clone())
                .collect()
        })
        .unwrap_or_default();
    for n in [robot, exec, policy] {
        n.abort();
    }
    let _ = std::fs::remove_dir_all(&dir);
    let statuses = status
        .lock()
        .unwrap()
        .iter()
        .map(|(_, m)| m.reason.clone())
        .collect();
    let contacts = contacts
        .lock()
        .unwrap()
        .iter()
        .map(|(_, m)| m.data.clone())
        .collect();
    eprintln!(
        "{name}: {} ({}), least base clearance {min_clearance:.3} m, least arm gap {arm_gap:.3} m ({arm_near}), contacts {contacts:?}",
        R::outcome_name(result.outcome),
        result.reason
    );
    assert_eq!(
        Posture::from_msg(result.posture),
        Some(s.posture),
        "{}",
        result.reason
    );
    Outcome {
        result,
        contacts,
        statuses,
        min_clearance,
        arm_gap,
        arm_near,
        scene_markers,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_footstool_pushed_into_the_way_stops_the_base_and_the_arm_reaches_over_it() {
    let o = run("footstool_pushed", 58, 0.0).await;
    assert_eq!(o.result.outcome, R::HANDED_OVER, "{}", o.result.reason);
    assert!(o.contacts.is_empty(), "{:?}", o.contacts);
    assert!(o.min_clearance >= MARGIN, "{:.3} m", o.min_clearance);
    assert!(
        o.statuses
            .iter()
            .any(|s| s.starts_with("blocked: an obstacle at")),
        "{:?}",
        o.statuses
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_chair_pushed_into_the_way_blocks_the_base_and_the_goal_says_so() {
    let o = run("chair_pushed", 59, 6.0).await;
    assert_eq!(o.result.outcome, R::ABORTED, "{}", o.result.reason);
    assert!(
        o.result.reason.starts_with("blocked: an obstacle at")
            && o.result.reason.contains("the way stayed blocked for 6 s"),
        "{}",
        o.result.reason
    );
    assert!(o.contacts.is_empty(), "{:?}", o.contacts);
    assert!(o.min_clearance >= MARGIN, "{:.3} m", o.min_clearance);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_wall_behind_the_robot_is_not_backed_into() {
    let o = run("wall_behind", 60, 0.0).await;
    assert_eq!(o.result.outcome, R::HANDED_OVER, "{}", o.result.reason);
    assert!(o.contacts.is_empty(), "{:?}", o.contacts);
    // it starts 0.15 m from the wall (inside the margin) and comes no closer
    assert!(o.min_clearance >= 0.15 - 0.01, "{:.3} m", o.min_clearance);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_lying_receiver_is_handed_the_object_across_the_bed_edge() {
    let o = run("bed_edge", 62, 0.0).await;
    assert_eq!(o.result.outcome, R::HANDED_OVER, "{}", o.result.reason);
    assert!(o.contacts.is_empty(), "{:?}", o.contacts);
    assert!(o.min_clearance >= MARGIN, "{:.3} m", o.min_clearance);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_sitting_receiver_behind_a_table_is_handed_the_object_over_it() {
    let o = run("table_between", 63, 0.0).await;
    assert_eq!(o.result.outcome, R::HANDED_OVER, "{}", o.result.reason);
    // the fake HSR reports any contact of the arm with the table (or the robot itself)
    assert!(o.contacts.is_empty(), "{:?}", o.contacts);
    assert!(o.min_clearance >= MARGIN, "{:.3} m", o.min_clearance);
    assert!(
        o.arm_gap >= 0.05 - 0.01,
        "the arm came {:.3} m from {}",
        o.arm_gap,
        o.arm_near
    );
    // an operator sees the furniture the executor knows with its plan (RViz, Foxglove)
    let known: Vec<String> = furniture::table(0.7, 0.078)
        .into_iter()
        .map(|o| o.name)
        .collect();
    assert_eq!(o.scene_markers, known);
}
