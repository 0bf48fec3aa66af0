//! The fake HSR's world: boxes and vertical cylinders (a bed, a table, a wall, a chair's
//! legs) in `odom`, loaded from a YAML file, and the base laser's scan of it by ray casting
//! from the laser's pose with its real angles and beam count.
//!
//! The file (`world_file` of the fake HSR) is a [`Scene`] file (its format in
//! [`scene`](crate::motion::scene)); the laser sees what spans its height.

use hsr_handover_msgs::{builtin_interfaces::Time, sensor_msgs::LaserScan, std_msgs::Header};
use serde::{Deserialize, Serialize};

use crate::motion::scene::Scene;
pub use crate::motion::scene::{Obstacle, Shape};
use crate::motion::{
    collision,
    kinematics::{base_pose, HsrKinematics, WholeBody},
};

/// The base laser's frame (Toyota's URDF).
pub const LASER_FRAME: &str = "base_range_sensor_link";

/// The HSR-B's base body as the fake world sees it: a vertical cylinder of the footprint's
/// radius up to the arm's lowest shoulder height (`arm_lift_joint`'s origin, 0.340 m above
/// `base_link` in Toyota's URDF; the arm sits on the base there).
pub const BASE_BODY_HEIGHT: f64 = 0.34;

/// The world: obstacles in `odom`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct World {
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    /// Where the base first stood and how far it has moved from there since (m).
    #[serde(skip)]
    base_travel: Option<([f64; 2], f64)>,
}

/// A laser's geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaserSpec {
    pub angle_min: f64,
    pub angle_max: f64,
    pub beams: usize,
    pub range_min: f64,
    pub range_max: f64,
}

impl LaserSpec {
    /// The HSR-B's base laser (hsr_ros2_doc; Toyota's URDF): ±2.1 rad, 721 beams,
    /// 0.05–60 m, at xyz (0.1675, 0, 0.1844) in `base_link`.
    pub const HSR: LaserSpec = LaserSpec {
        angle_min: -2.1,
        angle_max: 2.1,
        beams: 721,
        range_min: 0.05,
        range_max: 60.0,
    };
    /// The laser's mounting in `base_link` (m).
    pub const HSR_MOUNT: [f64; 3] = crate::perception::laser::HSR_LASER_MOUNT;

    pub fn increment(&self) -> f64 {
        (self.angle_max - self.angle_min) / (self.beams.max(2) - 1) as f64
    }
}

impl World {
    /// A world of these obstacles.
    pub fn new(obstacles: Vec<Obstacle>) -> World {
        World {
            obstacles,
            base_travel: None,
        }
    }

    /// Parses and checks a world file's text ([`Scene`]'s format).
    pub fn from_yaml(text: &str) -> Result<World, String> {
        Ok(World::new(Scene::from_yaml(text)?.obstacles))
    }

    /// Loads a world file.
    pub fn load(path: &std::path::Path) -> Result<World, String> {
        Ok(World::new(Scene::load(path)?.obstacles))
    }

    /// The base is at `xy` (`odom`): obstacles waiting for it to have moved appear.
    pub fn base_at(&mut self, xy: [f64; 2]) {
        let (from, moved) = self.base_travel.get_or_insert((xy, 0.0));
        *moved = moved.max((xy[0] - from[0]).hypot(xy[1] - from[1]));
    }

    /// The obstacles there now.
    pub fn present(&self) -> impl Iterator<Item = &Obstacle> {
        let moved = self.base_travel.map_or(0.0, |(_, m)| m);
        self.obstacles
            .iter()
            .filter(move |o| o.after_base_moved.is_none_or(|d| moved >= d))
    }

    /// Distance (m) along the horizontal ray from `origin` (x, y, z) in direction `heading`
    /// (rad in `odom`) to the first obstacle spanning height z, if any.
    pub fn ray(&self, origin: [f64; 3], heading: f64) -> Option<f64> {
        let (dx, dy) = (heading.cos(), heading.sin());
        self.present()
            .filter_map(|o| match &o.shape {
                Shape::Box {
                    center,
                    size,
                    yaw,
                    z,
                } => {
                    if !(z[0] <= origin[2] && origin[2] <= z[1]) {
                        return None;
                    }
                    // the ray in the box's frame, then the slab method
                    let (c, s) = (yaw.cos(), yaw.sin());
                    let (rx, ry) = (origin[0] - center[0], origin[1] - center[1]);
                    let p = [c * rx + s * ry, -s * rx + c * ry];
                    let d = [c * dx + s * dy, -s * dx + c * dy];
                    let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
                    for k in 0..2 {
                        let h = size[k] / 2.0;
                        if d[k].abs() < 1e-12 {
                            if p[k].abs() > h {
                                return None;
                            }
                        } else {
                            let (a, b) = ((-h - p[k]) / d[k], (h - p[k]) / d[k]);
                            t0 = t0.max(a.min(b));
                            t1 = t1.min(a.max(b));
                        }
                    }
                    (t1 >= t0.max(0.0)).then_some(t0.max(0.0))
                }
                Shape::Cylinder { center, radius, z } => {
                    if !(z[0] <= origin[2] && origin[2] <= z[1]) {
                        return None;
                    }
                    let (rx, ry) = (origin[0] - center[0], origin[1] - center[1]);
                    // |r + t d|^2 = radius^2, |d| = 1
                    let b = rx * dx + ry * dy;
                    let c = rx * rx + ry * ry - radius * radius;
                    if c <= 0.0 {
                        return Some(0.0); // inside
                    }
                    let disc = b * b - c;
                    (disc >= 0.0 && -b - disc.sqrt() >= 0.0).then(|| -b - disc.sqrt())
                }
            })
            .min_by(f64::total_cmp)
    }

    /// The ranges a laser at `pose` (x, y, z, yaw in `odom`) measures, as a driver reports
    /// them (REP 117: `+inf` nothing within `range_max`, `-inf` closer than `range_min`).
    pub fn scan(&self, pose: [f64; 4], spec: &LaserSpec) -> Vec<f32> {
        let inc = spec.increment();
        (0..spec.beams)
            .map(|i| {
                let a = spec.angle_min + i as f64 * inc;
                match self.ray([pose[0], pose[1], pose[2]], pose[3] + a) {
                    Some(d) if d < spec.range_min => f32::NEG_INFINITY,
                    Some(d) if d <= spec.range_max => d as f32,
                    _ => f32::INFINITY,
                }
            })
            .collect()
    }
}

impl World {
    /// The least gap between the arm (upper arm, wrist, hand of the collision model,
    /// `motion::collision`) and the obstacles there now or the robot's own base, torso and
    /// head: (m; negative: they touch), the part and what it is near.
    pub fn arm_clearance(&self, kin: &HsrKinematics, q: &WholeBody) -> (f64, &'static str, String) {
        self.arm_gap_below(kin, q, f64::INFINITY)
    }

    /// As [`World::arm_clearance`], but gaps of `cap` or more are not searched for (each
    /// reads as `cap` or more): cheaper where only the near ones matter.
    pub fn arm_gap_below(
        &self,
        kin: &HsrKinematics,
        q: &WholeBody,
        cap: f64,
    ) -> (f64, &'static str, String) {
        let b = collision::body(kin, q);
        let (part, with, g) = b.self_gap();
        let mut best = (g, part.name(), format!("the robot's {with}"));
        for o in self.present() {
            for (p, c) in collision::Part::ALL.iter().zip(&b.parts) {
                if let Some(g) = c.gap_below(&o.shape, best.0.min(cap)) {
                    best = (g, p.name(), o.name.clone());
                }
            }
        }
        best
    }

    /// What the arm touches (itself or the world) and how deep, if anything.
    pub fn arm_contact(&self, kin: &HsrKinematics, q: &WholeBody) -> Option<(String, f64)> {
        let (g, part, with) = self.arm_gap_below(kin, q, 0.0);
        (g < 0.0).then(|| (format!("the {part} touches {with}"), -g))
    }
}

impl World {
    /// `/scan` as the HSR's base laser measures it with the base at `base` (x, y, yaw in
    /// `odom`): from [`LaserSpec::HSR_MOUNT`] in `base_link`, with its real angles and
    /// beam count.
    pub fn laser_scan(&self, base: [f64; 3], stamp: Time, scan_time: f64) -> LaserScan {
        let [mx, my, mz] = LaserSpec::HSR_MOUNT;
        let at = base_pose(&base) * nalgebra::Point3::new(mx, my, mz);
        let spec = LaserSpec::HSR;
        LaserScan {
            header: Header::new(LASER_FRAME, stamp),
            angle_min: spec.angle_min as f32,
            angle_max: spec.angle_max as f32,
            angle_increment: spec.increment() as f32,
            time_increment: (scan_time / spec.beams as f64) as f32,
            scan_time: scan_time as f32,
            range_min: spec.range_min as f32,
            range_max: spec.range_max as f32,
            ranges: self.scan([at.x, at.y, at.z, base[2]], &spec),
            intensities: vec![],
        }
    }

    /// The obstacle nearest to the base body (a cylinder of `radius` about `(x, y)`, up to
    /// [`BASE_BODY_HEIGHT`]) among those it could touch, and the gap to it (m; 0 or less:
    /// they touch), if there is any such obstacle.
    pub fn base_clearance(&self, xy: [f64; 2], radius: f64) -> Option<(&str, f64)> {
        self.present()
            .filter(|o| o.shape.z_span()[0] < BASE_BODY_HEIGHT)
            .map(|o| (o.name.as_str(), o.shape.distance_2d(xy) - radius))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// The obstacle the base body touches and how far it reaches into it (m), if any.
    pub fn base_contact(&self, xy: [f64; 2], radius: f64) -> Option<(&str, f64)> {
        self.base_clearance(xy, radius)
            .filter(|(_, gap)| *gap < 0.0)
            .map(|(name, gap)| (name, -gap))
    }

    /// Distance from `(x, y)` to the nearest obstacle's footprint among those spanning
    /// height `z` (m; 0 inside one), if any spans it.
    pub fn distance_at_height(&self, xy: [f64; 2], z: f64) -> Option<f64> {
        self.present()
            .filter(|o| {
                let [lo, hi] = o.shape.z_span();
                lo <= z && z <= hi
            })
            .map(|o| o.shape.distance_2d(xy))
            .min_by(f64::total_cmp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROOM: &str = "
obstacles:
  - name: bed
    box: {center: [2.0, 0.0], size: [1.0, 2.0], yaw: 0.0, z: [0.0, 0.55]}
  - name: wall
    box: {center: [-1.5, 0.0], size: [0.1, 6.0], z: [0.0, 2.5]}
  - name: leg
    cylinder: {center: [0.0, 1.0], radius: 0.1, z: [0.0, 0.45]}
  - name: table top
    box: {center: [0.0, -1.0], size: [0.8, 0.8], z: [0.7, 0.74]}
";

    #[test]
    fn rays_hit_what_spans_the_laser_height() {
        let w = World::from_yaml(ROOM).unwrap();
        let z = 0.1844;
        // ahead: the bed's near face at x = 1.5
        assert!((w.ray([0.0, 0.0, z], 0.0).unwrap() - 1.5).abs() < 1e-12);
        // behind: the wall's face at x = -1.45
        assert!((w.ray([0.0, 0.0, z], std::f64::consts::PI).unwrap() - 1.45).abs() < 1e-9);
        // left: the leg, radius 0.1 at 1 m
        assert!((w.ray([0.0, 0.0, z], std::f64::consts::FRAC_PI_2).unwrap() - 0.9).abs() < 1e-9);
        // right: the table top is above the laser: nothing
        assert_eq!(w.ray([0.0, 0.0, z], -std::f64::consts::FRAC_PI_2), None);
        // a turned box: a 45° square's corner
        let turned = World::from_yaml(
            "obstacles: [{name: crate, box: {center: [2.0, 0.0], size: [1.0, 1.0], yaw: 0.7853981633974483, z: [0, 1]}}]",
        )
        .unwrap();
        let d = turned.ray([0.0, 0.0, z], 0.0).unwrap();
        assert!((d - (2.0 - 0.5 * 2f64.sqrt())).abs() < 1e-9, "{d}");
        // the scan: the HSR's beams, the bed straight ahead, REP 117 for nothing and too close
        let ranges = w.scan([0.0, 0.0, z, 0.0], &LaserSpec::HSR);
        assert_eq!(ranges.len(), 721);
        assert!((ranges[360] - 1.5).abs() < 1e-6);
        let near = World::from_yaml(
            "obstacles: [{name: box, cylinder: {center: [0.03, 0], radius: 0.01, z: [0, 1]}}]",
        )
        .unwrap()
        .scan([0.0, 0.0, z, 0.0], &LaserSpec::HSR);
        assert_eq!(near[360], f32::NEG_INFINITY);
        assert_eq!(near[0], f32::INFINITY);
        // bad worlds are refused with the obstacle's name
        let e = World::from_yaml(
            "obstacles: [{name: flat, box: {center: [0, 0], size: [0, 1], z: [0, 1]}}]",
        )
        .unwrap_err();
        assert!(e.contains("flat"), "{e}");
        assert!(World::from_yaml("obstacles: [{name: x, sphere: {center: [0, 0]}}]").is_err());
    }

    #[test]
    fn the_base_touches_what_reaches_below_its_top_and_distances_are_exact() {
        let w = World::from_yaml(ROOM).unwrap();
        // the bed's near face at x = 1.5: a base 0.2 m short of touching, then 0.05 m in
        assert_eq!(w.base_contact([1.085, 0.0], 0.215), None);
        let (name, depth) = w.base_contact([1.335, 0.0], 0.215).unwrap();
        assert_eq!(name, "bed");
        assert!((depth - 0.05).abs() < 1e-9, "{depth}");
        // the table top (0.70-0.74 m) is above the base: no base contact under it
        assert_eq!(w.base_contact([0.0, -1.0], 0.215), None);
        // the gap to the nearest thing the base could touch: the bed, 0.2 m ahead
        let (name, gap) = w.base_clearance([1.085, 0.0], 0.215).unwrap();
        assert_eq!(name, "bed");
        assert!((gap - 0.2).abs() < 1e-9, "{gap}");
        // the laser at its mount, the bed ahead: the scan's middle beam
        let scan = w.laser_scan([0.0, 0.0, 0.0], Time::default(), 0.05);
        assert_eq!(scan.header.frame_id, LASER_FRAME);
        assert!((scan.ranges[360] as f64 - (1.5 - 0.1675)).abs() < 1e-5);
        assert_eq!(w.distance_at_height([0.0, 0.0], 0.2), Some(0.9));
    }
}
