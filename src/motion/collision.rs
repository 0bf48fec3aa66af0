//! The HSR-B's collision model, and the arm kept clear of the robot itself and of the scene.
//!
//! Toyota's URDF describes the links' collision geometry as meshes (not shipped), so the
//! model is written from the URDF's frames and the robot's published size:
//!
//! | part | shape | on | size | from |
//! |---|---|---|---|---|
//! | `base` | vertical cylinder | `base_footprint` | r 0.215 m, z 0–0.24 m | Toyota's published 430 mm body; the height of the project URDF's base visual (the arm reaches the floor in front of it) |
//! | `torso` | vertical cylinder | `base_footprint` | r 0.08 m, z 0.24 m to the head | the column between the base and the head (`torso_lift_joint`: 0.752 m + half the arm lift, the URDF's mimic), behind the shoulder's housing (`arm_flex_joint` 0.141 m ahead of it) |
//! | `head` | vertical cylinder on the pan axis | `torso_lift_link` | r 0.10 m, 0.22 m high | any pan; narrow enough for the upper arm to pass beside it (its axis 0.166 m from the pan axis) |
//! | `upper arm` | capsule | `arm_flex_link` | from 0.10 m up the link (the shoulder housing is part of the lift) to `arm_roll_joint` (0.345 m), r 0.045 m | the URDF's joint origins; the arm's 0.06–0.09 m section |
//! | `wrist` | capsule | `wrist_flex_link` → `hand_palm_link` | r 0.04 m | the URDF's joint origins; the force/torque sensor's 0.08 m |
//! | `hand` | capsule | `hand_palm_link` | 0–0.06 m along its z (toward the fingertips and the held object), r 0.05 m | the gripper's 0.1 m width |
//!
//! Pairs checked against each other (self-collision): the wrist and the hand against the
//! base, the torso and the head; the upper arm against the base. The upper arm is not
//! checked against the torso or the head: `arm_flex_joint`'s limits (−2.62…0 rad) keep it
//! from swinging back, and at 0 (upright) it is as close to them as it ever comes.
//!
//! Against the scene (a [`Scene`](super::scene::Scene)'s boxes and cylinders, and the
//! receiver's body): every part, the base left to the laser
//! (the `base_clearance` module). The receiver's body is not checked against
//! the hand and the wrist while the hand is within [`ArmConfig::receiver_exempt`] of the
//! hand-over point: there they must be close.
//!
//! A plan passes if no pair comes closer than its margin, or, for a pair already closer at
//! the plan's start (a start pose the model calls touching), no closer than at the start:
//! the arm may move out, never in. Configurations are checked every [`CHECK_STEP`] of the
//! fastest part's travel.

use nalgebra::{Isometry3, Point3, Vector3};

use super::{
    kinematics::{arm_of, base_of, base_pose, HsrKinematics, WholeBody},
    plan_error::PlanError,
    scene::{Obstacle, Shape},
};
use crate::perception::posture::Posture;

/// The base's collision cylinder (m): the HSR-B's 430 mm body, 0.24 m high.
pub const BASE_RADIUS: f64 = 0.215;
pub const BASE_TOP: f64 = 0.24;
/// The torso column's radius (m).
pub const TORSO_RADIUS: f64 = 0.08;
/// `torso_lift_joint`'s origin above `base_link` and its mimic multiplier of
/// `arm_lift_joint` (Toyota's URDF; checked against `urdf/hsrb.urdf` by a test).
pub const TORSO_LIFT_ORIGIN: f64 = 0.752;
pub const TORSO_LIFT_MIMIC: f64 = 0.5;
/// The head's cylinder on the pan axis (m).
pub const HEAD_RADIUS: f64 = 0.10;
pub const HEAD_HEIGHT: f64 = 0.22;
/// The hand's capsule radius (m).
pub const HAND_RADIUS: f64 = 0.05;

/// Configurations along a path are checked every this much travel of the fastest part (m).
pub const CHECK_STEP: f64 = 0.01;

/// A moving part of the arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    UpperArm,
    Wrist,
    Hand,
}

impl Part {
    pub const ALL: [Part; 3] = [Part::UpperArm, Part::Wrist, Part::Hand];

    pub fn name(self) -> &'static str {
        match self {
            Part::UpperArm => "upper arm",
            Part::Wrist => "wrist",
            Part::Hand => "hand",
        }
    }

    fn radius(self) -> f64 {
        match self {
            Part::UpperArm => 0.045,
            Part::Wrist => 0.04,
            Part::Hand => HAND_RADIUS,
        }
    }
}

/// A segment with a radius (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    pub a: Vector3<f64>,
    pub b: Vector3<f64>,
    pub radius: f64,
}

/// Golden-section steps of the search along a capsule's axis: the distance from a point
/// of a segment to a convex shape is convex along it, so the search finds its minimum to
/// 0.618^12 (0.3 %) of the segment's length.
const SEARCH_STEPS: usize = 12;

impl Capsule {
    /// The gap between its surface and `shape` (m; negative: it reaches into it by that).
    pub fn gap(&self, shape: &Shape) -> f64 {
        let d = |s: f64| shape.distance(&(self.a + (self.b - self.a) * s));
        let (mut lo, mut hi) = (0.0, 1.0);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        let (mut f1, mut f2) = (d(x1), d(x2));
        for _ in 0..SEARCH_STEPS {
            if f1 <= f2 {
                hi = x2;
                x2 = x1;
                f2 = f1;
                x1 = hi - g * (hi - lo);
                f1 = d(x1);
            } else {
                lo = x1;
                x1 = x2;
                f1 = f2;
                x2 = lo + g * (hi - lo);
                f2 = d(x2);
            }
        }
        let best = f1.min(f2).min(d(0.0)).min(d(1.0));
        // inside: the point distance is 0 and says nothing of the depth; a shape's
        // penetration depth is not needed, only that it touches
        best - self.radius
    }

    /// Whether it comes closer than `floor` to `shape`: its gap if so. A lower bound first
    /// (the distance from the segment's middle, less half its length, is at most the least
    /// distance from any of its points) spares most searches.
    pub fn gap_below(&self, shape: &Shape, floor: f64) -> Option<f64> {
        let half = 0.5 * (self.b - self.a).norm();
        let lower = shape.distance(&(0.5 * (self.a + self.b))) - half - self.radius;
        if lower >= floor {
            return None;
        }
        let g = self.gap(shape);
        (g < floor).then_some(g)
    }

    fn moved(&self, t: &Isometry3<f64>) -> Capsule {
        Capsule {
            a: t.transform_point(&Point3::from(self.a)).coords,
            b: t.transform_point(&Point3::from(self.b)).coords,
            radius: self.radius,
        }
    }
}

/// The robot's parts for one configuration, in `odom`.
#[derive(Debug, Clone)]
pub struct Body {
    /// Upper arm, wrist, hand ([`Part::ALL`] order).
    pub parts: [Capsule; 3],
    /// Base, torso and head.
    pub fixed: [(&'static str, Shape); 3],
    /// The hand's position (`hand_palm_link`, `odom`).
    pub palm: Vector3<f64>,
}

/// The robot's collision body at `q` (the module's table).
pub fn body(kin: &HsrKinematics, q: &WholeBody) -> Body {
    let arm = arm_of(q);
    let f = kin.arm_link_frames(&arm);
    let world = base_pose(&base_of(q));
    let in_base = [
        Capsule {
            a: f[1].transform_point(&Point3::new(0.0, 0.0, 0.10)).coords,
            b: f[2].translation.vector,
            radius: Part::UpperArm.radius(),
        },
        Capsule {
            a: f[3].translation.vector,
            b: f[5].translation.vector,
            radius: Part::Wrist.radius(),
        },
        Capsule {
            a: f[5].translation.vector,
            b: f[5].transform_point(&Point3::new(0.0, 0.0, 0.06)).coords,
            radius: Part::Hand.radius(),
        },
    ];
    let head_z = TORSO_LIFT_ORIGIN + TORSO_LIFT_MIMIC * arm[0];
    let at = [world.translation.x, world.translation.y];
    let cyl = |radius: f64, z: [f64; 2]| Shape::Cylinder {
        center: at,
        radius,
        z,
    };
    Body {
        parts: in_base.map(|c| c.moved(&world)),
        fixed: [
            ("base", cyl(BASE_RADIUS, [0.0, BASE_TOP])),
            ("torso", cyl(TORSO_RADIUS, [BASE_TOP, head_z])),
            ("head", cyl(HEAD_RADIUS, [head_z, head_z + HEAD_HEIGHT])),
        ],
        palm: world
            .transform_point(&Point3::from(f[5].translation.vector))
            .coords,
    }
}

/// The self-collision pairs: a part and the fixed bodies it is checked against
/// (indices into [`Body::fixed`]).
const SELF_PAIRS: [(Part, &[usize]); 3] = [
    (Part::UpperArm, &[0]),
    (Part::Wrist, &[0, 1, 2]),
    (Part::Hand, &[0, 1, 2]),
];

/// The nearest self-collision pair at `q`: (part, body part, gap in m).
pub fn self_gap(kin: &HsrKinematics, q: &WholeBody) -> (Part, &'static str, f64) {
    nearest_self(&body(kin, q))
}

impl Body {
    /// The nearest self-collision pair: (part, body part, gap in m).
    pub fn self_gap(&self) -> (Part, &'static str, f64) {
        nearest_self(self)
    }
}

fn nearest_self(b: &Body) -> (Part, &'static str, f64) {
    let mut best = (Part::Hand, "base", f64::INFINITY);
    for (part, with) in SELF_PAIRS {
        let c = &b.parts[part as usize];
        for &i in with {
            let g = c.gap(&b.fixed[i].1);
            if g < best.2 {
                best = (part, b.fixed[i].0, g);
            }
        }
    }
    best
}

/// A self-collision pair closer than `floor`, if any.
fn self_below(b: &Body, floor: f64) -> Option<(Part, &'static str, f64)> {
    SELF_PAIRS.iter().find_map(|(part, with)| {
        with.iter().find_map(|&i| {
            b.parts[*part as usize]
                .gap_below(&b.fixed[i].1, floor)
                .map(|g| (*part, b.fixed[i].0, g))
        })
    })
}

/// The receiver's body as the arm keeps clear of it: from the context's posture and
/// position (`odom`), an adult's (1.7 m) proportions, thin enough not to reach the
/// hand-over point the policy was trained for (0.6/0.5/0.3 m in front of a standing,
/// sitting or lying receiver).
///
/// - standing: the torso and head, a cylinder of 0.15 m radius up to 1.7 m;
/// - sitting: the torso and head above the seat, 0.15 m radius from 0.45 m to 1.35 m;
/// - lying: the body on its bed, a 0.4 × 1.8 m box across the line from the robot, up to
///   0.8 m (a 0.55 m bed and 0.25 m of body).
pub fn receiver_body(posture: Posture, at: [f64; 2], robot: [f64; 2]) -> Option<Obstacle> {
    let shape = match posture {
        Posture::Standing => Shape::Cylinder {
            center: at,
            radius: 0.15,
            z: [0.0, 1.7],
        },
        Posture::Sitting => Shape::Cylinder {
            center: at,
            radius: 0.15,
            z: [0.45, 1.35],
        },
        Posture::Lying => Shape::Box {
            center: at,
            size: [0.4, 1.8],
            yaw: (at[1] - robot[1]).atan2(at[0] - robot[0]),
            z: [0.0, 0.8],
        },
        Posture::Unknown => return None,
    };
    Some(Obstacle {
        name: format!("the {posture} receiver"),
        shape,
        after_base_moved: None,
    })
}

/// How close the arm may come (the `arm.*` parameters of the executor).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmConfig {
    /// From the scene and the receiver's body (m).
    pub margin: f64,
    /// From the robot's own base, torso and head (m).
    pub self_margin: f64,
    /// The hand and the wrist may come closer to the receiver than the margin while the
    /// hand is within this of the hand-over point (m).
    pub receiver_exempt: f64,
}

impl Default for ArmConfig {
    fn default() -> ArmConfig {
        ArmConfig {
            margin: 0.05,
            self_margin: 0.005,
            receiver_exempt: 0.25,
        }
    }
}

impl ArmConfig {
    pub fn validate(&self) -> Result<(), String> {
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        if ok(self.margin) && ok(self.self_margin) && ok(self.receiver_exempt) {
            Ok(())
        } else {
            Err(
                "arm.margin, arm.self_margin and arm.receiver_exempt must be finite and >= 0 m"
                    .into(),
            )
        }
    }
}

/// The arm's path kept clear of the robot itself, the scene and the receiver (the module).
#[derive(Debug, Clone, Copy)]
pub struct ArmClearance<'a> {
    pub kin: &'a HsrKinematics,
    pub cfg: &'a ArmConfig,
    /// Things around the robot (`odom`).
    pub scene: &'a [Obstacle],
    /// The receiver's body (`odom`), if known.
    pub receiver: Option<&'a Obstacle>,
    /// The hand-over point (`odom`), if the path ends at one.
    pub handover_point: Option<Vector3<f64>>,
}

impl ArmClearance<'_> {
    /// The first configuration of a path at which a part comes closer than its margin (and
    /// closer than at the start), as the refusal.
    pub fn check_points(&self, t: &[f64], q: &[WholeBody]) -> Result<(), PlanError> {
        let Some(first) = q.first() else {
            return Ok(());
        };
        let b0 = body(self.kin, first);
        // the scene near the path only: within reach of the arm from the base's path
        let reach = 1.3;
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in q {
            for i in 0..2 {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        }
        let near: Vec<(&Obstacle, bool)> = self
            .scene
            .iter()
            .map(|o| (o, false))
            .chain(self.receiver.map(|o| (o, true)))
            .filter(|(o, _)| {
                let c = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
                let half = ((hi[0] - lo[0]) / 2.0).hypot((hi[1] - lo[1]) / 2.0);
                o.shape.distance_2d(c) < half + reach
            })
            .collect();
        let exempt = |b: &Body, part: Part, receiver: bool| {
            receiver
                && part != Part::UpperArm
                && self
                    .handover_point
                    .is_some_and(|h| (b.palm - h).norm() < self.cfg.receiver_exempt)
        };
        // the floors: the margin, or the start's gap if already closer
        let self_floor = self.cfg.self_margin.min(nearest_self(&b0).2 - 1e-3);
        let scene_floor: Vec<[f64; 3]> = near
            .iter()
            .map(|(o, _)| {
                let mut f = [0.0; 3];
                for (k, c) in b0.parts.iter().enumerate() {
                    f[k] = self.cfg.margin.min(c.gap(&o.shape) - 1e-3);
                }
                f
            })
            .collect();
        let mut last: Option<[Capsule; 3]> = None;
        for (k, p) in q.iter().enumerate() {
            let end = k + 1 == q.len();
            let b = body(self.kin, p);
            if let Some(l) = &last {
                let moved = l
                    .iter()
                    .zip(&b.parts)
                    .map(|(x, y)| (x.a - y.a).norm().max((x.b - y.b).norm()))
                    .fold(0.0, f64::max);
                if moved < CHECK_STEP && !end && k != 0 {
                    continue;
                }
            }
            last = Some(b.parts);
            let at = t.get(k).copied().unwrap_or(0.0);
            if let Some((part, with, g)) = self_below(&b, self_floor) {
                return Err(PlanError::SelfCollision {
                    part: part.name(),
                    with,
                    gap: g,
                    t: at,
                });
            }
            for ((o, receiver), floor) in near.iter().zip(&scene_floor) {
                for (i, part) in Part::ALL.into_iter().enumerate() {
                    if exempt(&b, part, *receiver) {
                        continue;
                    }
                    if let Some(g) = b.parts[i].gap_below(&o.shape, floor[i]) {
                        return Err(PlanError::ArmBlocked {
                            part: part.name(),
                            with: o.name.clone(),
                            gap: g,
                            margin: self.cfg.margin,
                            t: at,
                        });
                    }
                }
            }
        }
        Ok(())
    }
}

/// How much higher than the margin and the hand's radius a lifted hand-over point is (m):
/// the hand tilts on the way and the plan's path is not a straight line.
pub const LIFT_SLACK: f64 = 0.03;

/// A hand-over point (`odom`) over a scene obstacle's top, lower than the margin and the
/// hand's radius above it, lifted to that height; `None`: it is clear (or not over one).
pub fn lift_over(
    scene: &[Obstacle],
    point: &Vector3<f64>,
    cfg: &ArmConfig,
) -> Option<(Vector3<f64>, String)> {
    let mut lifted: Option<(Vector3<f64>, String)> = None;
    for o in scene {
        let hi = o.shape.z_span()[1];
        let need = hi + cfg.margin + HAND_RADIUS + LIFT_SLACK;
        // under its top, at most the hand's size below it (a point well under a table is
        // not lifted through it)
        let z = lifted.as_ref().map_or(point.z, |(p, _)| p.z);
        if o.shape.distance_2d([point.x, point.y]) <= HAND_RADIUS && z < need && z > hi - 0.25 {
            lifted = Some((Vector3::new(point.x, point.y, need), o.name.clone()));
        }
    }
    lifted
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::{kinematics::whole_body, poses::NamedPose};

    fn kin() -> HsrKinematics {
        HsrKinematics::default_model()
    }

    fn table(center: [f64; 2], size: [f64; 2], z: [f64; 2]) -> Obstacle {
        Obstacle {
            name: "table".into(),
            shape: Shape::Box {
                center,
                size,
                yaw: 0.0,
                z,
            },
            after_base_moved: None,
        }
    }

    #[test]
    fn the_torso_and_head_dimensions_match_the_urdf() {
        let robot = urdf_rs::read_from_string(crate::motion::kinematics::DEFAULT_URDF).unwrap();
        let torso = robot
            .joints
            .iter()
            .find(|j| j.name == "torso_lift_joint")
            .unwrap();
        assert!((torso.origin.xyz[2] - TORSO_LIFT_ORIGIN).abs() < 1e-12);
        let mimic = torso.mimic.as_ref().unwrap();
        assert_eq!(mimic.joint, "arm_lift_joint");
        assert!((mimic.multiplier.unwrap_or(1.0) - TORSO_LIFT_MIMIC).abs() < 1e-12);
        let base = robot.links.iter().find(|l| l.name == "base_link").unwrap();
        match &base.visual[0].geometry {
            urdf_rs::Geometry::Cylinder { radius, length } => {
                assert!((radius - BASE_RADIUS).abs() < 1e-12);
                assert!((length - BASE_TOP).abs() < 1e-12);
            }
            g => panic!("base visual {g:?}"),
        }
    }

    #[test]
    fn the_named_poses_are_clear_of_the_robot_and_folded_poses_are_not() {
        let k = kin();
        let neutral_raised = [0.0, 0.3, 0.69].map(|lift| {
            let mut arm = NamedPose::Neutral.arm();
            arm[0] = lift;
            arm
        });
        for arm in NamedPose::ALL
            .map(NamedPose::arm)
            .into_iter()
            .chain(neutral_raised)
        {
            let (part, with, g) = self_gap(&k, &whole_body([0.0; 3], arm));
            assert!(g > 0.01, "{arm:?}: {} {with} {g}", part.name());
        }
        // the hand folded back into the head (wrist flexed up at its limit, the arm upright)
        let (part, with, g) = self_gap(&k, &whole_body([0.0; 3], [0.2, 0.0, 0.0, 1.22, 0.0]));
        assert!(
            g < 0.0 && (with == "head" || with == "torso"),
            "{} {with} {g}",
            part.name()
        );
        // the arm pointing down at the floor at the lowest lift: into the base
        let (part, with, g) = self_gap(&k, &whole_body([0.0; 3], [0.0, -2.62, 0.0, 0.0, 0.0]));
        assert!(g < 0.0 && with == "base", "{} {with} {g}", part.name());
        // the same from a raised lift reaches past it, over the floor in front
        let (_, _, g) = self_gap(&k, &whole_body([0.0; 3], [0.5, -2.62, 0.0, 0.0, 0.0]));
        assert!(g > 0.0, "{g}");
    }

    #[test]
    fn capsule_gaps_are_exact_to_the_search() {
        let c = Capsule {
            a: Vector3::new(0.0, 0.0, 1.0),
            b: Vector3::new(1.0, 0.0, 0.9),
            radius: 0.05,
        };
        let table = Shape::Box {
            center: [1.5, 0.0],
            size: [1.0, 1.0],
            yaw: 0.0,
            z: [0.7, 0.74],
        };
        // the segment's end is over the table's near half: 0.9 - 0.74 - 0.05 above
        assert!((c.gap(&table) - 0.11).abs() < 1e-3, "{}", c.gap(&table));
        // a capsule through a post
        let post = Shape::Cylinder {
            center: [0.5, 0.0],
            radius: 0.1,
            z: [0.0, 2.0],
        };
        assert!(c.gap(&post) < 0.0);
        // the bound agrees with the search
        assert_eq!(c.gap_below(&table, 0.05), None);
        let g = c.gap_below(&table, 0.2).unwrap();
        assert!((g - c.gap(&table)).abs() < 1e-12);
        assert!(c.gap_below(&post, 0.0).is_some());
    }

    fn straight(k: &HsrKinematics, from: [f64; 5], to: [f64; 5]) -> (Vec<f64>, Vec<WholeBody>) {
        let n = 100;
        let a = whole_body([0.0; 3], from);
        let b = whole_body([0.0; 3], to);
        let _ = k;
        (
            (0..=n).map(|i| i as f64 * 0.05).collect(),
            (0..=n)
                .map(|i| a + (b - a) * (i as f64 / n as f64))
                .collect(),
        )
    }

    #[test]
    fn a_path_through_a_table_is_refused_with_its_name_and_a_path_over_it_passes() {
        let k = kin();
        let cfg = ArmConfig::default();
        let scene = [table([0.75, 0.0], [0.5, 1.2], [0.68, 0.72])];
        let clear = ArmClearance {
            kin: &k,
            cfg: &cfg,
            scene: &scene,
            receiver: None,
            handover_point: None,
        };
        // the arm swung forward to horizontal at a lift that puts it at the table's height
        let (t, q) = straight(
            &k,
            [0.35, 0.0, 0.0, -1.57, 0.0],
            [0.35, -1.57, 0.0, 0.0, 0.0],
        );
        let e = clear.check_points(&t, &q).unwrap_err();
        let text = e.to_string();
        assert!(
            text.starts_with("blocked: the") && text.contains("table"),
            "{text}"
        );
        assert!(e.keeps_waiting());
        // the same swing high above it
        let (t, q) = straight(
            &k,
            [0.69, 0.0, 0.0, -1.57, 0.0],
            [0.69, -1.2, 0.0, -0.37, 0.0],
        );
        clear.check_points(&t, &q).unwrap();
        // folding the hand into the head is refused as a self-collision, not waited out
        let (t, q) = straight(&k, [0.2, 0.0, 0.0, -1.57, 0.0], [0.2, 0.0, 0.0, 1.22, 0.0]);
        let e = ArmClearance {
            scene: &[],
            ..clear
        }
        .check_points(&t, &q)
        .unwrap_err();
        assert!(matches!(e, PlanError::SelfCollision { .. }), "{e}");
        assert!(!e.keeps_waiting());
        // a start already touching may move out
        let (t, q) = straight(&k, [0.0, -2.62, 0.0, 0.0, 0.0], [0.3, -1.0, 0.0, -0.5, 0.0]);
        ArmClearance {
            scene: &[],
            ..clear
        }
        .check_points(&t, &q)
        .unwrap();
    }

    #[test]
    fn the_receiver_is_kept_clear_except_by_the_hand_at_the_handover_point() {
        let k = kin();
        let cfg = ArmConfig::default();
        // a standing receiver 0.9 m away, the hand reaching toward them
        let body = receiver_body(Posture::Standing, [0.9, 0.078], [0.0, 0.0]).unwrap();
        let (t, q) = straight(&k, [0.3, 0.0, 0.0, -1.57, 0.0], [0.3, -1.57, 0.0, 0.0, 0.0]);
        let end = k.hand_pose(q.last().unwrap()).translation.vector;
        let clear = ArmClearance {
            kin: &k,
            cfg: &cfg,
            scene: &[],
            receiver: Some(&body),
            handover_point: None,
        };
        // without a hand-over point there, the hand comes too close
        let e = clear.check_points(&t, &q).unwrap_err();
        assert!(e.to_string().contains("standing receiver"), "{e}");
        // at the hand-over point it may
        ArmClearance {
            handover_point: Some(end),
            ..clear
        }
        .check_points(&t, &q)
        .unwrap();
        assert!(receiver_body(Posture::Unknown, [1.0, 0.0], [0.0, 0.0]).is_none());
    }

    #[test]
    fn a_point_in_a_table_top_is_lifted_over_it_and_one_beside_it_is_not() {
        let cfg = ArmConfig::default();
        let scene = [table([0.9, 0.0], [0.6, 1.0], [0.70, 0.74])];
        let (p, name) = lift_over(&scene, &Vector3::new(0.8, 0.0, 0.7), &cfg).unwrap();
        assert_eq!(name, "table");
        assert!((p.z - (0.74 + 0.05 + HAND_RADIUS + LIFT_SLACK)).abs() < 1e-12);
        assert_eq!(lift_over(&scene, &Vector3::new(0.8, 0.0, 0.9), &cfg), None);
        assert_eq!(lift_over(&scene, &Vector3::new(0.4, 0.0, 0.7), &cfg), None);
        // far under the top (a shelf under it): not lifted through it
        assert_eq!(lift_over(&scene, &Vector3::new(0.8, 0.0, 0.3), &cfg), None);
    }
}
