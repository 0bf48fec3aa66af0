//! What is around the robot, as boxes and vertical cylinders in `odom` (a bed, a table, a
//! wall, a chair's legs): the fake HSR's world file and the executor's `scene_file` share
//! this format.
//!
//! ```yaml
//! obstacles:
//!   - name: bed                          # for messages
//!     box: {center: [1.6, 0.0], size: [2.0, 0.9], yaw: 0.0, z: [0.0, 0.55]}
//!   - name: chair_leg
//!     cylinder: {center: [0.9, 0.4], radius: 0.02, z: [0.0, 0.45]}
//! ```
//!
//! `center` and `size` are metres in `odom` (the box's footprint, turned by `yaw` rad), `z`
//! the heights it spans. An obstacle with `after_base_moved: D` (m) is not there until the
//! base has moved `D` from where it first stood (the fake HSR's chair pushed into its way
//! mid-approach; the executor, which cannot know that, leaves such obstacles out).
//!
//! Every shape is a vertical prism (a footprint times a height span), so the distance from
//! a point to it is exact: `sqrt(d_xy² + d_z²)`, the horizontal distance to the footprint
//! and the vertical distance to the span.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// One obstacle's shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum Shape {
    Box {
        center: [f64; 2],
        size: [f64; 2],
        #[serde(default)]
        yaw: f64,
        z: [f64; 2],
    },
    Cylinder {
        center: [f64; 2],
        radius: f64,
        z: [f64; 2],
    },
}

/// A named obstacle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Obstacle {
    pub name: String,
    #[serde(flatten)]
    pub shape: Shape,
    /// Appears once the base has moved this far from where it first stood (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub after_base_moved: Option<f64>,
}

pub(crate) fn check(name: &str, shape: &Shape) -> Result<(), String> {
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    let (ok, what) = match shape {
        Shape::Box {
            center,
            size,
            yaw,
            z,
        } => (
            finite(center)
                && finite(size)
                && yaw.is_finite()
                && finite(z)
                && size[0] > 0.0
                && size[1] > 0.0
                && z[1] > z[0],
            "a box needs finite values, a positive size and z[0] < z[1]",
        ),
        Shape::Cylinder { center, radius, z } => (
            finite(center) && radius.is_finite() && *radius > 0.0 && finite(z) && z[1] > z[0],
            "a cylinder needs finite values, a positive radius and z[0] < z[1]",
        ),
    };
    if ok {
        Ok(())
    } else {
        Err(format!("obstacle {name:?}: {what}"))
    }
}

impl Shape {
    /// The heights it spans (m).
    pub fn z_span(&self) -> [f64; 2] {
        match self {
            Shape::Box { z, .. } | Shape::Cylinder { z, .. } => *z,
        }
    }

    /// Horizontal distance from `(x, y)` to its footprint (m; 0 inside).
    pub fn distance_2d(&self, xy: [f64; 2]) -> f64 {
        match self {
            Shape::Box {
                center, size, yaw, ..
            } => {
                let (c, s) = (yaw.cos(), yaw.sin());
                let (rx, ry) = (xy[0] - center[0], xy[1] - center[1]);
                let p = [c * rx + s * ry, -s * rx + c * ry];
                let dx = (p[0].abs() - size[0] / 2.0).max(0.0);
                let dy = (p[1].abs() - size[1] / 2.0).max(0.0);
                dx.hypot(dy)
            }
            Shape::Cylinder { center, radius, .. } => {
                ((xy[0] - center[0]).hypot(xy[1] - center[1]) - radius).max(0.0)
            }
        }
    }

    /// Distance from a point to the shape (m; 0 inside).
    pub fn distance(&self, p: &Vector3<f64>) -> f64 {
        let [lo, hi] = self.z_span();
        let dz = (lo - p.z).max(p.z - hi).max(0.0);
        self.distance_2d([p.x, p.y]).hypot(dz)
    }

    /// The shape moved by `(dx, dy)` (m).
    pub fn shifted(&self, dx: f64, dy: f64) -> Shape {
        let mut s = self.clone();
        match &mut s {
            Shape::Box { center, .. } | Shape::Cylinder { center, .. } => {
                center[0] += dx;
                center[1] += dy;
            }
        }
        s
    }
}

/// A scene file: obstacles in `odom` (the module's format).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
}

impl Scene {
    /// Parses and checks a scene file's text.
    pub fn from_yaml(text: &str) -> Result<Scene, String> {
        let s: Scene = serde_yaml::from_str(text).map_err(|e| format!("world file: {e}"))?;
        for o in &s.obstacles {
            check(&o.name, &o.shape)?;
            if o.after_base_moved
                .is_some_and(|d| !(d.is_finite() && d >= 0.0))
            {
                return Err(format!(
                    "obstacle {:?}: after_base_moved must be a distance >= 0 m",
                    o.name
                ));
            }
        }
        Ok(s)
    }

    /// Loads a scene file.
    pub fn load(path: &std::path::Path) -> Result<Scene, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("world file {}: {e}", path.display()))?;
        Scene::from_yaml(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// The obstacles there from the start (those that appear later left out).
    pub fn known(&self) -> Vec<Obstacle> {
        self.obstacles
            .iter()
            .filter(|o| o.after_base_moved.is_none())
            .cloned()
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_distances_are_exact_for_prisms() {
        let table = Shape::Box {
            center: [1.0, 0.0],
            size: [0.8, 1.2],
            yaw: 0.0,
            z: [0.70, 0.74],
        };
        // above the top, beside it, below its near edge diagonally, inside
        assert!((table.distance(&Vector3::new(1.0, 0.0, 0.80)) - 0.06).abs() < 1e-12);
        assert!((table.distance(&Vector3::new(0.5, 0.0, 0.72)) - 0.1).abs() < 1e-12);
        let d = table.distance(&Vector3::new(0.3, 0.0, 0.40));
        assert!((d - 0.3f64.hypot(0.3)).abs() < 1e-12, "{d}");
        assert_eq!(table.distance(&Vector3::new(1.0, 0.2, 0.72)), 0.0);
        let post = Shape::Cylinder {
            center: [0.0, 0.0],
            radius: 0.1,
            z: [0.0, 1.0],
        }
        .shifted(1.0, 0.0);
        assert!((post.distance(&Vector3::new(1.0, 0.5, 1.2)) - 0.4f64.hypot(0.2)).abs() < 1e-12);
    }

    #[test]
    fn scene_files_are_checked_and_later_obstacles_are_not_known() {
        let s = Scene::from_yaml(
            "obstacles:\n  - {name: table, box: {center: [1, 0], size: [0.8, 1.2], z: [0.7, 0.74]}}\n  - {name: chair, cylinder: {center: [0.6, 0], radius: 0.2, z: [0, 0.45]}, after_base_moved: 0.05}\n",
        )
        .unwrap();
        assert_eq!(s.obstacles.len(), 2);
        assert_eq!(s.known().len(), 1);
        let e = Scene::from_yaml(
            "obstacles: [{name: slab, box: {center: [0, 0], size: [1, 1], z: [1, 0.5]}}]",
        )
        .unwrap_err();
        assert!(e.contains("slab"), "{e}");
        assert!(Scene::from_yaml("obstacles: [{name: x, cylinder: {center: [0, 0], radius: 0.1, z: [0, 1]}, after_base_moved: -1}]").is_err());
    }
}
