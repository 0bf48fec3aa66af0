//! The base keeps clear of what its laser sees (no DDS).
//!
//! The HSR-B's base is a vertical cylinder of 0.43 m diameter (Toyota's HSR-B
//! specification: "body diameter 430 mm"; the footprint `move_base` is configured with in
//! hsrb_rosnav_config is the same 0.215 m circle). A planned motion moves the base's centre
//! along `odom_x`/`odom_y`; [`BaseClearance`] refuses one whose footprint would come closer
//! than `margin` to a return of the latest scan ([`Obstacles`], the returns moved into
//! `odom` with the base pose they were measured from). A base already closer than the
//! margin (something came up to it) may move only so that it gets no closer.
//!
//! [`plan_keeping_clear`] shortens a plan whose base part is blocked ([`Shortening`]): the
//! same hand-over planned again with the base's IK cost raised (3×, 10×), so the base moves
//! less and the arm more, the first that keeps clear (more than 10× gave plans from odd arm
//! configurations whose interpolated hand speed the property test caught 0.4 % over the
//! limit, seed 7). The arm takes up to its
//! reach: arm-only, the hand gets 0.62 m ahead of `base_footprint` (IK of the embedded
//! URDF, any height from 0.6 to 1.0 m), and the whole body with a raised base cost reaches
//! about as far, so a base held 5 cm short of where it would go is what shortening can make
//! up. If no plan keeps clear, it is refused as [`PlanError::Blocked`] ("blocked: an
//! obstacle at … m"), which a hand-over waits out like a receiver out of reach.

use nalgebra::{Vector2, Vector3};

use super::{
    collision::{ArmClearance, HAND_RADIUS, LIFT_SLACK},
    executor::{
        plan_from_any_start, transition::plan_through, ExecutorConfig, JointPlan, MotionStart,
    },
    kinematics::{arm_of, base_pose, HsrKinematics, WholeBody, ARM_OFFSET},
    plan_error::PlanError,
};
use crate::{
    perception::laser::{Scan, HSR_LASER_MOUNT},
    skill::dmp::PositionDmp,
};

/// The HSR-B's footprint radius (m): half its 430 mm body diameter (see the module).
pub const HSR_FOOTPRINT_RADIUS: f64 = 0.215;

/// A base displacement below this (m or rad) is "the base stays".
const BASE_STILL: f64 = 1e-6;

/// The base's clearance settings (`dmp_executor`'s `base.*` parameters).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClearanceConfig {
    /// Radius of the base's footprint (m).
    pub footprint_radius: f64,
    /// The least distance from the footprint to a scanned return (m).
    pub margin: f64,
    /// A scan older than this while the base moves stops it (s); 0: no laser, the base's
    /// path is not checked (for simulations without one).
    pub scan_timeout: f64,
}

impl Default for ClearanceConfig {
    fn default() -> Self {
        ClearanceConfig {
            footprint_radius: HSR_FOOTPRINT_RADIUS,
            margin: 0.1,
            scan_timeout: 0.0,
        }
    }
}

impl ClearanceConfig {
    pub fn validate(&self) -> Result<(), String> {
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        if ok(self.footprint_radius) && ok(self.margin) && ok(self.scan_timeout) {
            Ok(())
        } else {
            Err(format!(
                "base clearance: footprint_radius, margin and scan_timeout must be finite and >= 0 (got {self:?})"
            ))
        }
    }
}

/// Scanned returns in `odom` (x, y).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Obstacles {
    points: Vec<Vector2<f64>>,
    /// What the laser saw free, if these came from a scan.
    view: Option<View>,
}

/// The free space a scan saw: from the laser along each beam up to what it measured.
#[derive(Debug, Clone, PartialEq)]
struct View {
    origin: Vector2<f64>,
    yaw: f64,
    angle_min: f64,
    increment: f64,
    /// Free range per beam (m): up to the return, `range_max` for no return, 0 for a beam
    /// too close or not measured.
    free: Vec<f64>,
}

impl View {
    /// Whether `p` (`odom`) lies on a beam short of what the beam measured (and of its two
    /// neighbours': a point between beams is as free as the nearer of them says).
    fn sees_free(&self, p: &Vector2<f64>) -> bool {
        let d = p - self.origin;
        let r = d.norm();
        let a = (d.y.atan2(d.x) - self.yaw + std::f64::consts::PI)
            .rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        let k = ((a - self.angle_min) / self.increment).round();
        if !(k >= 0.0 && (k as usize) < self.free.len()) {
            return false;
        }
        let k = k as usize;
        let lo = k.saturating_sub(1);
        let hi = (k + 1).min(self.free.len() - 1);
        self.free[lo..=hi].iter().all(|f| r < *f)
    }
}

impl Obstacles {
    /// The returns of `scan` (the base laser, at [`HSR_LASER_MOUNT`] in `base_link`)
    /// measured with the base at `base` (x, y, yaw in `odom`).
    pub fn from_scan(scan: &Scan, base: [f64; 3]) -> Obstacles {
        let pose = base_pose(&base);
        let origin = pose
            .transform_point(&nalgebra::Point3::new(
                HSR_LASER_MOUNT[0],
                HSR_LASER_MOUNT[1],
                0.0,
            ))
            .coords
            .xy();
        let free = scan.free_ranges();
        let (angle_min, increment) = match scan.beams.as_slice() {
            [a, b, ..] => (a.0, b.0 - a.0),
            [a] => (a.0, 1.0),
            [] => (0.0, 1.0),
        };
        let view = Some(View {
            origin,
            yaw: base[2],
            angle_min,
            increment,
            free,
        });
        let points = scan
            .points()
            .into_iter()
            .map(|[x, y]| {
                let p = nalgebra::Point3::new(HSR_LASER_MOUNT[0] + x, HSR_LASER_MOUNT[1] + y, 0.0);
                pose.transform_point(&p).coords.xy()
            })
            .collect();
        Obstacles { points, view }
    }

    /// Returns given in `odom` directly.
    pub fn from_points(points: impl IntoIterator<Item = [f64; 2]>) -> Obstacles {
        Obstacles {
            points: points
                .into_iter()
                .filter(|p| p.iter().all(|v| v.is_finite()))
                .map(|[x, y]| Vector2::new(x, y))
                .collect(),
            view: None,
        }
    }

    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The return nearest to `xy` and its distance from it (m).
    pub fn nearest(&self, xy: &Vector2<f64>) -> Option<(f64, Vector2<f64>)> {
        self.points
            .iter()
            .map(|p| ((p - xy).norm(), *p))
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }
}

/// The base's path kept `margin` from every return, and its footprint in space the laser
/// saw free or the base itself has just occupied (refuses).
///
/// The laser sees ±2.1 rad at its height (0.18 m): the 120° behind the base are blind. A
/// footprint there is free only where the base has been during this hand-over (its
/// `trail`, or where the path starts): the way it came, not the space behind it.
#[derive(Debug, Clone, Copy)]
pub struct BaseClearance<'a> {
    pub obstacles: &'a Obstacles,
    pub footprint_radius: f64,
    pub margin: f64,
    /// Where the base's centre has been (`odom`), its footprint known free.
    pub trail: &'a [[f64; 2]],
}

/// A path is checked every this much of the base's travel (m): a point between two checked
/// ones is at most this far from one of them.
const CHECK_STEP: f64 = 0.002;

/// Points on a footprint's leading edge checked to be in known free space.
const RIM_POINTS: usize = 16;

/// How far beyond where it has been the base may move into space the laser has not seen
/// (m). The whole-body IK shifts the base backward, into the blind sector, as the arm swings
/// out from hsrb_interface's `go` or `neutral` (by up to 10 cm for every receiver the
/// policy was trained for, 0.9–1.2 m away): refusing that would refuse most hand-overs from
/// those poses. So the base keeps the margin from what the laser sees, and comes at most
/// this much nearer to what it cannot see: from a start the margin (0.1 m) clear of
/// everything, it touches nothing; a receiver nearer than that (0.7 m) needs more and is
/// refused as blocked.
pub const UNSEEN_SLACK: f64 = 0.1;

impl<'a> BaseClearance<'a> {
    pub fn new(obstacles: &'a Obstacles, cfg: &ClearanceConfig) -> BaseClearance<'a> {
        BaseClearance {
            obstacles,
            footprint_radius: cfg.footprint_radius,
            margin: cfg.margin,
            trail: &[],
        }
    }

    /// With the base's trail (where its footprint is known free).
    pub fn with_trail(self, trail: &'a [[f64; 2]]) -> BaseClearance<'a> {
        BaseClearance { trail, ..self }
    }

    /// Whether the leading edge of the footprint centred at `xy`, moving in direction
    /// `heading`, lies in known free space (see the type), the footprint centred at `start`
    /// counting as known; `None`: yes (or no scan view to judge by), else a rim point that
    /// does not. The leading edge is the rim within 60° of the heading: what the footprint
    /// sweeps into (the rest it has just swept).
    fn unseen_rim(
        &self,
        xy: &Vector2<f64>,
        heading: f64,
        start: &Vector2<f64>,
        trail: &[Vector2<f64>],
    ) -> Option<Vector2<f64>> {
        let view = self.obstacles.view.as_ref()?;
        let r = self.footprint_radius;
        let inside = |c: &Vector2<f64>, p: &Vector2<f64>| (p - c).norm() <= r + UNSEEN_SLACK;
        let lead = std::f64::consts::FRAC_PI_3;
        (0..RIM_POINTS)
            .map(|i| {
                let a = heading - lead + 2.0 * lead * i as f64 / (RIM_POINTS - 1) as f64;
                xy + Vector2::new(a.cos(), a.sin()) * r
            })
            .find(|p| {
                !(inside(start, p) || trail.iter().any(|c| inside(c, p)) || view.sees_free(p))
            })
    }

    /// The first point of a path whose base is inside the margin (and closer than at the
    /// start), as the refusal; a path whose base does not move passes.
    pub fn check_points(&self, t: &[f64], q: &[WholeBody]) -> Result<(), PlanError> {
        let Some(first) = q.first() else {
            return Ok(());
        };
        let moves = q
            .iter()
            .any(|p| (0..3).any(|j| (p[j] - first[j]).abs() > BASE_STILL));
        if !moves {
            return Ok(());
        }
        let xy = |p: &WholeBody| Vector2::new(p[0], p[1]);
        let start = xy(first);
        // only what the path can come near counts: the returns and trail points within
        // reach of its bounding box
        let (mut lo, mut hi) = (start, start);
        for p in q {
            lo = lo.inf(&xy(p));
            hi = hi.sup(&xy(p));
        }
        let r = self.footprint_radius;
        let within = |p: &Vector2<f64>, by: f64| {
            p.x >= lo.x - by && p.x <= hi.x + by && p.y >= lo.y - by && p.y <= hi.y + by
        };
        let reach = r + self.margin + CHECK_STEP;
        let near: Vec<Vector2<f64>> = self
            .obstacles
            .points
            .iter()
            .filter(|p| within(p, reach))
            .copied()
            .collect();
        let trail: Vec<Vector2<f64>> = self
            .trail
            .iter()
            .map(|c| Vector2::new(c[0], c[1]))
            .filter(|c| within(c, 2.0 * r + UNSEEN_SLACK))
            .collect();
        let clearance = |p: &Vector2<f64>| {
            near.iter()
                .map(|o| ((o - p).norm() - r, *o))
                .min_by(|a, b| a.0.total_cmp(&b.0))
        };
        let c0 = clearance(&start).map_or(f64::INFINITY, |c| c.0);
        // a base already inside the margin may move out, or along, but not closer
        let floor = self.margin.min(c0 - 1e-3);
        let mut prev = start;
        let mut checked = start;
        for (k, p) in q.iter().enumerate() {
            let here = xy(p);
            // every CHECK_STEP of the base's travel, and its end
            if k + 1 < q.len() && (here - checked).norm() < CHECK_STEP {
                continue;
            }
            checked = here;
            let step = here - prev;
            if step.norm() > 1e-9 && (here - start).norm() > 1e-3 {
                let heading = step.y.atan2(step.x);
                prev = here;
                if let Some(at) = self.unseen_rim(&here, heading, &start, &trail) {
                    return Err(PlanError::Unseen {
                        at: [at.x, at.y],
                        t: t.get(k).copied().unwrap_or(0.0),
                    });
                }
            }
            if let Some((c, at)) = clearance(&here) {
                if c < floor {
                    return Err(PlanError::Blocked {
                        distance: c0,
                        at: [at.x, at.y],
                        margin: self.margin,
                        t: t.get(k).copied().unwrap_or(0.0),
                    });
                }
            }
        }
        Ok(())
    }
}

/// How much the base's IK cost is raised, in turn, to shorten a blocked base path.
const COST_RAISES: [f64; 2] = [3.0, 10.0];

/// How a plan was changed to keep clear.
#[derive(Debug, Clone, PartialEq)]
pub enum Shortening {
    /// Not at all: the plan as planned keeps clear.
    None,
    /// The base's IK cost raised this many times.
    Cost(f64),
    /// Not the base's: the arm lifts the hand over this first (it was below its top, in
    /// front of it).
    LiftedOver(String),
}

impl std::fmt::Display for Shortening {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Shortening::None => write!(f, "not shortened"),
            Shortening::Cost(c) => write!(f, "the base's IK cost raised {c:.0}x"),
            Shortening::LiftedOver(o) => write!(f, "the arm lifts the hand over {o} first"),
        }
    }
}

/// How many times a lift over a thing is raised before the plan gives up.
const LIFT_TRIES: usize = 3;

/// Plans a hand-over motion ([`plan_from_any_start`]) whose base keeps `clear`'s margin
/// (none: unchecked), shortening the base part if it must (see the module), and whose arm
/// keeps `arm`'s clearances ([`collision`](super::collision); none: unchecked). The plan
/// that is returned passed both.
#[allow(clippy::too_many_arguments)]
pub fn plan_keeping_clear(
    kin: &HsrKinematics,
    cfg: &ExecutorConfig,
    start: &MotionStart,
    goal_base: &Vector3<f64>,
    receiver_base: Option<&Vector3<f64>>,
    dmp: &PositionDmp,
    fragility: f64,
    clear: Option<&BaseClearance>,
    arm: Option<&ArmClearance>,
) -> Result<(JointPlan, Shortening), PlanError> {
    let arm_check = |p: &JointPlan| match arm {
        Some(a) => ArmClearance {
            handover_point: Some(p.goal_odom),
            ..*a
        }
        .check_points(&p.t, &p.q),
        None => Ok(()),
    };
    let base_check = |p: &JointPlan| clear.map_or(Ok(()), |c| c.check_points(&p.t, &p.q));
    // A hand below a table's top in front of it: lift the arm over it first, then the DMP.
    let lift_first = |blocked: &PlanError| -> Option<(JointPlan, Shortening)> {
        let (Some(a), PlanError::ArmBlocked { with, .. }) = (arm, blocked) else {
            return None;
        };
        let top = a.scene.iter().find(|o| &o.name == with)?.shape.z_span()[1];
        let need = top + a.cfg.margin + HAND_RADIUS + LIFT_SLACK;
        let hand = kin.hand_pose(&start.q).translation.z;
        let mut via = arm_of(&start.q);
        let upper = kin.limits()[ARM_OFFSET].upper;
        if hand >= need || via[0] >= upper {
            return None;
        }
        via[0] = (via[0] + need - hand).min(upper);
        // The DMP's shape may dip on its way from the lifted arm to the point: a plan that
        // still comes too near the same thing lifts the arm higher by twice the shortfall
        // (the dip is mid-way between the lifted arm and the point), a few times at most.
        for _ in 0..LIFT_TRIES {
            let p = plan_through(
                kin,
                cfg,
                start,
                "the arm lifted over it",
                via,
                goal_base,
                receiver_base,
                dmp,
                fragility,
            )
            .ok()?;
            base_check(&p).ok()?;
            match arm_check(&p) {
                Ok(()) => return Some((p, Shortening::LiftedOver(with.clone()))),
                Err(PlanError::ArmBlocked {
                    with: again,
                    gap,
                    margin,
                    ..
                }) if &again == with && via[0] < upper => {
                    via[0] = (via[0] + 2.0 * (margin - gap) + 0.01).min(upper);
                }
                Err(_) => return None,
            }
        }
        None
    };
    // the configured plan's own refusal stands
    let first = plan_from_any_start(kin, cfg, start, goal_base, receiver_base, dmp, fragility)?;
    let blocked = match base_check(&first) {
        Ok(()) => {
            return match arm_check(&first) {
                Ok(()) => Ok((first, Shortening::None)),
                Err(e) => lift_first(&e).ok_or(e),
            };
        }
        Err(e) => e,
    };
    for factor in COST_RAISES {
        let mut c = cfg.clone();
        for w in c.ik.weights.iter_mut().take(3) {
            *w *= factor;
        }
        // (a shortened plan that fails is only one try less)
        if let Ok(p) = plan_from_any_start(kin, &c, start, goal_base, receiver_base, dmp, fragility)
        {
            if base_check(&p).is_ok() && arm_check(&p).is_ok() {
                return Ok((p, Shortening::Cost(factor)));
            }
        }
    }
    Err(blocked)
}

/// A joint-space move's base target kept clear: `target` if the straight base move to it
/// keeps `clear`'s margin, else `target` with the base where `start` has it (the arm alone
/// moves).
pub fn joint_move_target(
    clear: Option<&BaseClearance>,
    start: &WholeBody,
    target: &WholeBody,
) -> (WholeBody, Option<PlanError>) {
    let Some(clear) = clear else {
        return (*target, None);
    };
    let steps = 50;
    let t: Vec<f64> = (0..=steps).map(|k| k as f64 / steps as f64).collect();
    let q: Vec<WholeBody> = t.iter().map(|s| start + (target - start) * *s).collect();
    match clear.check_points(&t, &q) {
        Ok(()) => (*target, None),
        Err(e) => {
            let mut stay = *target;
            for j in 0..3 {
                stay[j] = start[j];
            }
            (stay, Some(e))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::{kinematics::whole_body, poses::NamedPose};
    use hsr_handover_msgs::sensor_msgs::LaserScan;

    fn wall_at_x(x: f64) -> Obstacles {
        Obstacles::from_points((-20..=20).map(|k| [x, k as f64 * 0.05]))
    }

    #[test]
    fn scan_returns_land_in_odom_through_the_laser_mount_and_the_base_pose() {
        // one return 1 m straight ahead of the laser
        let mut ranges = vec![f32::INFINITY; 721];
        ranges[360] = 1.0;
        let msg = LaserScan {
            angle_min: -2.1,
            angle_max: 2.1,
            angle_increment: 4.2 / 720.0,
            range_min: 0.05,
            range_max: 60.0,
            ranges,
            ..Default::default()
        };
        let scan = Scan::read(&msg, Some(721)).unwrap();
        let o = Obstacles::from_scan(&scan, [1.0, 2.0, std::f64::consts::FRAC_PI_2]);
        assert_eq!(o.len(), 1);
        // the base faces +y: the return is 1.1675 m along +y of the base
        let (d, p) = o.nearest(&Vector2::new(1.0, 2.0)).unwrap();
        assert!((p - Vector2::new(1.0, 3.1675)).norm() < 1e-6, "{p}");
        assert!((d - 1.1675).abs() < 1e-6);
    }

    /// The laser sees ±2.1 rad: backing up moves the footprint into its blind sector,
    /// refused unless the base has been there; driving ahead into seen space passes.
    #[test]
    fn the_base_moves_only_where_the_laser_saw_free_space_or_it_has_been() {
        let msg = LaserScan {
            angle_min: -2.1,
            angle_max: 2.1,
            angle_increment: 4.2 / 720.0,
            range_min: 0.05,
            range_max: 60.0,
            ranges: vec![f32::INFINITY; 721],
            ..Default::default()
        };
        let scan = Scan::read(&msg, Some(721)).unwrap();
        let o = Obstacles::from_scan(&scan, [0.0; 3]);
        let c = BaseClearance::new(&o, &ClearanceConfig::default());
        let arm = NamedPose::Carry.arm();
        let line = |x1: f64| -> (Vec<f64>, Vec<WholeBody>) {
            let t: Vec<f64> = (0..=20).map(|k| k as f64 * 0.1).collect();
            let q = t
                .iter()
                .map(|s| whole_body([x1 * s / 2.0, 0.0, 0.0], arm))
                .collect();
            (t, q)
        };
        let (t, q) = line(0.5);
        c.check_points(&t, &q).unwrap();
        let (t, q) = line(-0.3);
        let e = c.check_points(&t, &q).unwrap_err();
        assert!(
            matches!(e, PlanError::Unseen { .. }) && e.keeps_waiting(),
            "{e}"
        );
        assert!(e
            .to_string()
            .starts_with("blocked: the base would move into space its laser has not seen"));
        // where it came from is known: back along its trail
        let trail: Vec<[f64; 2]> = (0..=15).map(|k| [-0.3 + k as f64 * 0.02, 0.0]).collect();
        c.with_trail(&trail).check_points(&t, &q).unwrap();
        // a wall 1 m ahead: the space behind it is not seen free either
        let mut ranges = vec![f32::INFINITY; 721];
        for r in ranges.iter_mut().take(460).skip(260) {
            *r = 1.0;
        }
        let scan = Scan::read(&LaserScan { ranges, ..msg }, Some(721)).unwrap();
        let o = Obstacles::from_scan(&scan, [0.0; 3]);
        let c = BaseClearance {
            margin: 0.0,
            ..BaseClearance::new(&o, &ClearanceConfig::default())
        };
        let (t, q) = line(2.0);
        assert!(c.check_points(&t, &q).is_err());
    }

    #[test]
    fn a_base_path_into_the_margin_is_refused_one_out_of_it_passes() {
        let o = wall_at_x(1.0);
        let c = BaseClearance::new(&o, &ClearanceConfig::default());
        let arm = NamedPose::Carry.arm();
        let path = |x1: f64| -> (Vec<f64>, Vec<WholeBody>) {
            let t: Vec<f64> = (0..=10).map(|k| k as f64 * 0.1).collect();
            let q = t
                .iter()
                .map(|s| whole_body([x1 * s, 0.0, 0.0], arm))
                .collect();
            (t, q)
        };
        // the footprint's edge stops 1 - 0.6 - 0.215 = 0.185 m short: clear
        let (t, q) = path(0.6);
        c.check_points(&t, &q).unwrap();
        // 1 - 0.7 - 0.215 = 0.085 < 0.1: blocked, at 1 - 0.215 = 0.785 m from the base
        let (t, q) = path(0.7);
        let e = c.check_points(&t, &q).unwrap_err();
        let text = e.to_string();
        assert!(text.starts_with("blocked: an obstacle at 0.79 m"), "{text}");
        assert!(matches!(e, PlanError::Blocked { .. }) && e.keeps_waiting());
        // a base that does not move passes, however close
        let near = wall_at_x(0.25);
        let c = BaseClearance::new(&near, &ClearanceConfig::default());
        let still = vec![whole_body([0.0; 3], arm); 3];
        c.check_points(&[0.0, 0.1, 0.2], &still).unwrap();
        // inside the margin already: backing away passes, closing in does not
        let (t, q) = path(-0.3);
        c.check_points(&t, &q).unwrap();
        let (t, q) = path(0.01);
        assert!(c.check_points(&t, &q).is_err());
    }

    #[test]
    fn a_blocked_base_is_shortened_and_the_arm_takes_the_rest_or_the_plan_waits() {
        let kin = HsrKinematics::default_model();
        let cfg = ExecutorConfig::default();
        let dmp = crate::motion::executor::fixtures::dmp(2.0);
        let start = MotionStart::at_rest(whole_body([0.0; 3], NamedPose::Carry.arm()));
        // a point the arm alone does not reach (0.9 m ahead): the base drives 0.32 m, 5 cm
        // more than it must (the IK shares the move between base and arm by their costs)
        let goal = Vector3::new(0.9, 0.0, 0.8);
        let (free, how) =
            plan_keeping_clear(&kin, &cfg, &start, &goal, None, &dmp, 0.0, None, None).unwrap();
        assert_eq!(how, Shortening::None);
        assert!(free.uses_base);
        let travel = |p: &JointPlan| p.q.last().unwrap()[0];
        let driven = travel(&free);
        // a wall whose margin the unshortened base path would enter by 3 cm
        let wall_x = driven + HSR_FOOTPRINT_RADIUS + 0.07;
        let o = wall_at_x(wall_x);
        let clear = BaseClearance::new(&o, &ClearanceConfig::default());
        assert!(clear.check_points(&free.t, &free.q).is_err());
        let plan_among = |clear: &BaseClearance| {
            plan_keeping_clear(
                &kin,
                &cfg,
                &start,
                &goal,
                None,
                &dmp,
                0.0,
                Some(clear),
                None,
            )
        };
        let (short, how) = plan_among(&clear).expect("the arm reaches the rest");
        assert!(matches!(how, Shortening::Cost(_)), "{how}");
        clear.check_points(&short.t, &short.q).unwrap();
        assert!(travel(&short) < driven, "{} < {driven}", travel(&short));
        assert!((short.hand.last().unwrap() - short.goal_odom).norm() < 2e-3);
        // a wall right in front: nothing passes, the refusal says blocked
        let o = wall_at_x(HSR_FOOTPRINT_RADIUS + 0.12);
        let clear = BaseClearance::new(&o, &ClearanceConfig::default());
        let e = plan_among(&clear).unwrap_err();
        assert!(e.to_string().starts_with("blocked:"), "{e}");
        // the retreat's base stays where a wall is in the way
        let back = whole_body([-0.5, 0.0, 0.0], NamedPose::Carry.arm());
        let behind = wall_at_x(-0.6);
        let clear = BaseClearance::new(&behind, &ClearanceConfig::default());
        let (target, why) = joint_move_target(Some(&clear), &start.q, &back);
        assert!(why.is_some());
        assert_eq!(target[0], 0.0);
        let (target, why) = joint_move_target(None, &start.q, &back);
        assert!(why.is_none() && target[0] == -0.5);
    }
}
