//! Conversions between ROS messages and the library's plain types.

use hsr_handover::robot::controller::Waypoint;
use hsr_handover_msgs::{
    builtin_interfaces::{Duration, Time},
    geometry_msgs::{Point, Quaternion},
    trajectory_msgs::{JointTrajectory, JointTrajectoryPoint},
};
use nalgebra::{UnitQuaternion, Vector3};

/// System-clock time in seconds since the epoch (tests, tools). Nodes take time from their
/// [`crate::ros::Clock`], which follows `/clock` with `use_sim_time`.
pub fn now_secs() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

pub fn stamp_now() -> Time {
    Time::from_secs_f64(now_secs())
}

/// A stamp in seconds; `None` for the zero stamp (a trajectory's "start now", a message
/// its sender did not stamp).
pub fn stamp_secs(t: &Time) -> Option<f64> {
    if t.sec == 0 && t.nanosec == 0 {
        None
    } else {
        Some(t.to_secs_f64())
    }
}

pub fn waypoints(msg: &JointTrajectory) -> Vec<Waypoint> {
    msg.points
        .iter()
        .map(|p| Waypoint {
            t: p.time_from_start.to_secs_f64(),
            positions: p.positions.clone(),
            velocities: p.velocities.clone(),
            accelerations: p.accelerations.clone(),
        })
        .collect()
}

pub fn point_msg(t: f64, positions: Vec<f64>, velocities: Vec<f64>) -> JointTrajectoryPoint {
    JointTrajectoryPoint {
        positions,
        velocities,
        accelerations: vec![],
        effort: vec![],
        time_from_start: Duration::from_secs_f64(t),
    }
}

pub fn point(v: &Vector3<f64>) -> Point {
    Point {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

pub fn vector(p: &Point) -> Vector3<f64> {
    Vector3::new(p.x, p.y, p.z)
}

pub fn vector3(v: &hsr_handover_msgs::geometry_msgs::Vector3) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

pub fn quaternion(q: &UnitQuaternion<f64>) -> Quaternion {
    Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

/// Yaw-only orientation.
pub fn yaw_quaternion(yaw: f64) -> Quaternion {
    quaternion(&UnitQuaternion::from_euler_angles(0.0, 0.0, yaw))
}

/// Yaw of a (not necessarily normalised) quaternion; `None` if it is degenerate or not finite.
pub fn yaw_of(q: &Quaternion) -> Option<f64> {
    let n = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
    if !n.is_finite() || n < 1e-6 {
        return None;
    }
    let (x, y, z, w) = (q.x / n, q.y / n, q.z / n, q.w / n);
    Some((2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z)))
}

/// A tree edge as tf2 broadcasts it.
pub fn transform_stamped(
    e: &hsr_handover::robot::state_publisher::FrameTransform,
    stamp: Time,
) -> hsr_handover_msgs::geometry_msgs::TransformStamped {
    let t = &e.transform.translation.vector;
    hsr_handover_msgs::geometry_msgs::TransformStamped {
        header: hsr_handover_msgs::std_msgs::Header::new(e.parent.clone(), stamp),
        child_frame_id: e.child.clone(),
        transform: hsr_handover_msgs::geometry_msgs::Transform {
            translation: hsr_handover_msgs::geometry_msgs::Vector3 {
                x: t.x,
                y: t.y,
                z: t.z,
            },
            rotation: quaternion(&e.transform.rotation),
        },
    }
}
