//! The fake HSR's base laser over DDS: `/scan` (sensor QoS) in `base_range_sensor_link`
//! with the HSR's 721 beams over ±2.1 rad, ray-cast in the world file it was given, reads
//! as REP 117 says, and a bad world file stops the node with the obstacle's name.

use std::pin::pin;

use futures::StreamExt;
use hsr_handover::perception::laser::{Reading, Scan};
use hsr_handover_msgs::sensor_msgs::LaserScan;
use hsr_handover_nodes::{
    fake_hsr,
    ros::{params::NoParams, qos, RosArgs, RosNode},
};
use hsr_handover_tests::{private_domain, ros_args, within};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_fake_laser_sees_the_world_file() {
    let dir = std::env::temp_dir().join(format!("hsr_scan_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let world = dir.join("room.yaml");
    std::fs::write(
        &world,
        "obstacles:\n  - name: bed\n    box: {center: [2.0, 0.0], size: [1.0, 2.0], z: [0.0, 0.55]}\n  - name: wall\n    box: {center: [0.1675, 1.0], size: [6.0, 0.1], z: [0.0, 2.5]}\n  - name: table top\n    box: {center: [0.1675, -1.0], size: [0.8, 0.8], z: [0.7, 0.74]}\n",
    )
    .unwrap();
    let dds = private_domain(56);
    let wf = format!("world_file:={}", world.display());
    let robot = tokio::spawn(fake_hsr::run(ros_args(&[wf.as_str()]), dds.clone()));
    let (mut t, _): (RosNode, NoParams) =
        RosNode::start("scan_test", &RosArgs::default(), &dds).unwrap();
    let sub = t.subscription::<LaserScan>("/scan", qos::sensor()).unwrap();
    let mut stream = pin!(sub.async_stream());
    let msg = within(20.0, "a /scan from fake_hsr", stream.next())
        .await
        .unwrap()
        .unwrap()
        .0;
    assert_eq!(msg.header.frame_id, "base_range_sensor_link");
    let scan = Scan::read(&msg, Some(721)).unwrap();
    let at = |angle: f64| {
        scan.beams
            .iter()
            .min_by(|a, b| (a.0 - angle).abs().total_cmp(&(b.0 - angle).abs()))
            .unwrap()
            .1
    };
    // the bed's near face at x = 1.5, the laser at x = 0.1675; the wall's at y = 0.95; the
    // table top is above the laser (nothing to the right)
    match (at(0.0), at(std::f64::consts::FRAC_PI_2)) {
        (Reading::Return(bed), Reading::Return(wall)) => {
            assert!((bed - 1.3325).abs() < 1e-3, "bed at {bed}");
            assert!((wall - 0.95).abs() < 2e-3, "wall at {wall}");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(at(-std::f64::consts::FRAC_PI_2), Reading::NoReturn);
    robot.abort();

    // a bad world stops the node, naming the obstacle
    std::fs::write(
        &world,
        "obstacles: [{name: flat bed, box: {center: [2, 0], size: [0, 1], z: [0, 1]}}]\n",
    )
    .unwrap();
    let dds = private_domain(57);
    let err = within(20.0, "fake_hsr to refuse the world", async {
        fake_hsr::run(ros_args(&[wf.as_str()]), dds).await
    })
    .await
    .unwrap_err();
    assert!(err.to_string().contains("flat bed"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
