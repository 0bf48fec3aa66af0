//! People with preferences, for testing a robot that learns from its hand-overs: a
//! population file (`receivers_file` of `fake_hsr`, `--receivers` of `handover simulate` and
//! `handover demo`).
//!
//! ```yaml
//! receivers:
//!   - name: tall_adult
//!     posture: standing
//!     height: 1.92            # m, their stature
//!     position: [1.0, 0.05]   # m in odom, where they are (handover simulate; the fake HSR
//!                             # takes the position from the detections)
//!     preferred:              # where they like to take the object, relative to their body:
//!       toward_robot: 0.52    #   m from their position toward the robot (the odom origin)
//!       sideways: 0.0         #   m to their left, facing the robot
//!       height: 1.12          #   m above the floor
//!     reach_time: {base: 0.3, per_m: 4.0}   # s to reach for it, + s per m from the point
//!     max_distance: 0.3       # m: presented farther from their point, they do not take it
//! ```
//!
//! The reach time grows linearly with the distance between the presented object and the
//! preferred point, as Fitts' law has movement time grow with distance at a fixed target
//! size; farther than `max_distance` they do not take it at all (the goal ends NOT_TAKEN).
//! Without a population the simulated receiver behaves as it always did (no preference: it
//! takes whatever is presented within reach after `reaction_time`).

use std::path::Path;

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

use crate::perception::posture::Posture;

/// Where a receiver likes to take the object, and how they react to where it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Preference {
    /// The preferred point (world frame, m).
    pub point: Vector3<f64>,
    /// Reach time `base + per_m × distance(presented, point)` (s, s/m).
    pub reach_base: f64,
    pub reach_per_m: f64,
    /// Presented farther than this from the point, they do not take it (m).
    pub max_distance: f64,
}

impl Preference {
    /// How long they take to reach for an object presented at `object`, or `None` if they
    /// will not take it there.
    pub fn reach_time(&self, object: &Vector3<f64>) -> Option<f64> {
        let d = (object - self.point).norm();
        (d <= self.max_distance).then_some(self.reach_base + self.reach_per_m * d)
    }
}

/// A preferred point relative to the receiver's body.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Relative {
    /// From their position toward the robot (m).
    pub toward_robot: f64,
    /// To their left as they face the robot (m).
    pub sideways: f64,
    /// Above the floor (m).
    pub height: f64,
}

/// Reach time parameters (s, s/m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReachTime {
    pub base: f64,
    pub per_m: f64,
}

/// One person of a population.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Member {
    pub name: String,
    pub posture: String,
    /// Stature (m).
    pub height: f64,
    /// Where they are in odom (m).
    pub position: [f64; 2],
    pub preferred: Relative,
    pub reach_time: ReachTime,
    pub max_distance: f64,
}

/// A population file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Population {
    pub receivers: Vec<Member>,
}

impl Member {
    pub fn posture(&self) -> Posture {
        self.posture.parse().unwrap_or(Posture::Unknown)
    }

    /// Their preference when they are at `at` (odom, m) and the robot at `robot`.
    pub fn preference_at(&self, at: Vector2<f64>, robot: Vector2<f64>) -> Preference {
        let toward = (robot - at).try_normalize(1e-9).unwrap_or(-Vector2::x());
        // facing the robot, their left is the toward direction turned +90 degrees
        let left = Vector2::new(-toward.y, toward.x);
        let p = at + toward * self.preferred.toward_robot + left * self.preferred.sideways;
        Preference {
            point: Vector3::new(p.x, p.y, self.preferred.height),
            reach_base: self.reach_time.base,
            reach_per_m: self.reach_time.per_m,
            max_distance: self.max_distance,
        }
    }

    /// Their preference where the population file puts them, the robot at the odom origin.
    pub fn preference(&self) -> Preference {
        self.preference_at(Vector2::from(self.position), Vector2::zeros())
    }

    fn validate(&self) -> Result<(), String> {
        let p = self.posture();
        if p == Posture::Unknown {
            return Err(format!(
                "{}: posture {:?} is not standing, sitting or lying",
                self.name, self.posture
            ));
        }
        let finite = [
            self.height,
            self.position[0],
            self.position[1],
            self.preferred.toward_robot,
            self.preferred.sideways,
            self.preferred.height,
            self.reach_time.base,
            self.reach_time.per_m,
            self.max_distance,
        ];
        if finite.iter().any(|v| !v.is_finite()) {
            return Err(format!("{}: every number must be finite", self.name));
        }
        if !(self.height > 0.5 && self.height < 2.5) {
            return Err(format!(
                "{}: height {} m is not a person's",
                self.name, self.height
            ));
        }
        if self.reach_time.base < 0.0 || self.reach_time.per_m < 0.0 || self.max_distance <= 0.0 {
            return Err(format!(
                "{}: reach_time base and per_m >= 0, max_distance > 0",
                self.name
            ));
        }
        if !(0.0..=2.5).contains(&self.preferred.height) {
            return Err(format!(
                "{}: preferred height {} m",
                self.name, self.preferred.height
            ));
        }
        Ok(())
    }
}

impl Population {
    pub fn load(path: &Path) -> Result<Population, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("receivers file {}: {e}", path.display()))?;
        let p: Population = serde_yaml::from_str(&text)
            .map_err(|e| format!("receivers file {}: {e}", path.display()))?;
        p.validate()
            .map_err(|e| format!("receivers file {}: {e}", path.display()))?;
        Ok(p)
    }

    pub fn validate(&self) -> Result<(), String> {
        if self.receivers.is_empty() {
            return Err("no receivers".into());
        }
        for m in &self.receivers {
            m.validate()?;
        }
        Ok(())
    }

    /// The first member of `posture`.
    pub fn by_posture(&self, posture: Posture) -> Option<&Member> {
        self.receivers.iter().find(|m| m.posture() == posture)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn member() -> Member {
        Member {
            name: "tall".into(),
            posture: "standing".into(),
            height: 1.92,
            position: [1.0, 0.0],
            preferred: Relative {
                toward_robot: 0.5,
                sideways: 0.1,
                height: 1.15,
            },
            reach_time: ReachTime {
                base: 0.3,
                per_m: 4.0,
            },
            max_distance: 0.3,
        }
    }

    #[test]
    fn the_preferred_point_is_relative_to_the_body_and_the_reach_grows_with_the_distance() {
        let p = member().preference();
        // 0.5 m toward the robot (−x), 0.1 m to their left facing it (−y)
        assert!(
            (p.point - Vector3::new(0.5, -0.1, 1.15)).norm() < 1e-12,
            "{}",
            p.point
        );
        assert_eq!(p.reach_time(&p.point), Some(0.3));
        let off = p.point + Vector3::new(0.0, 0.0, 0.2);
        assert!((p.reach_time(&off).unwrap() - 1.1).abs() < 1e-12);
        assert_eq!(p.reach_time(&(p.point + Vector3::new(0.4, 0.0, 0.0))), None);
    }

    #[test]
    fn bad_populations_are_refused_by_name() {
        let mut m = member();
        m.posture = "crouching".into();
        let e = Population { receivers: vec![m] }.validate().unwrap_err();
        assert!(e.contains("tall") && e.contains("crouching"), "{e}");
        let mut m = member();
        m.height = 3.0;
        assert!(Population { receivers: vec![m] }.validate().is_err());
        assert!(Population { receivers: vec![] }.validate().is_err());
        for f in [
            "params/receivers/preferences.yaml",
            "params/receivers/held_out.yaml",
        ] {
            let p = Population::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(f)).unwrap();
            assert!(p.receivers.len() >= 3, "{f}");
        }
    }
}
