//! Hand-overs among furniture: the scenarios the base laser and the base's clearance are
//! tested with, each a simulated hand-over ([`Scenario`]) in a [`World`] and what must
//! happen. The same worlds are written as world files for the fake HSR (`handover bag synth
//! --world`, the DDS scenario tests).
//!
//! | scenario | receiver | furniture | expected |
//! |---|---|---|---|
//! | `bed_edge` | lying at 1.2 m, on a bed | the bed (0.55 m high), its edge 0.75 m ahead | handed over across the edge, the base ≥ margin from it |
//! | `chair_pushed` | lying at 1.35 m | a chair pushed into the base's way once it has moved 5 cm, 0.6 m short of the hand-over point | the base stops short of it; the arm cannot reach across: the goal waits, blocked, and ends ABORTED after `receiver_timeout` |
//! | `footstool_pushed` | sitting at 1.2 m | a footstool pushed in front of them once the base has moved 2 cm | the base stops, its part of the motion is shortened, the arm reaches over the stool: handed over |
//! | `table_between` | sitting at 1.35 m, behind a dining table | the table (top 0.70–0.74 m, 0.4 m deep), its near edge 0.7 m ahead (the carry pose's hand 0.14 m short of it); the executor knows it (`arm.scene_file`) | the policy's point (0.7 m high) lies in the top: it is lifted over it, the arm reaches across: handed over, the arm ≥ its margin from the top |
//! | `wall_behind` | lying at 1.2 m | a wall 0.15 m behind the base | the retreat brings the base back no closer to the wall than it started |
//!
//! The base laser sees ±2.1 rad: the 120° behind the base are blind. A thing put there after
//! the base has passed is not seen (the HSR's rear bumper is what would feel it); the
//! retreat drives the base back along the way it came, which it had seen free.

use nalgebra::Vector2;

use super::{
    simulation::Scenario,
    world::{Obstacle, Shape, World},
};
use crate::perception::posture::Posture;

/// Where the footstool of `footstool_pushed` stands (m): its near side 0.43 m ahead, 3 cm
/// inside the margin of the base's unshortened path.
const FOOTSTOOL_X: f64 = 0.53;

/// A scenario among furniture.
#[derive(Debug, Clone)]
pub struct FurnitureScenario {
    pub name: &'static str,
    pub scenario: Scenario,
    /// Whether the hand-over must complete (false: it may also end blocked, with the base
    /// clear).
    pub must_hand_over: bool,
}

fn obstacle(name: &str, shape: Shape) -> Obstacle {
    Obstacle {
        name: name.into(),
        shape,
        after_base_moved: None,
    }
}

fn lying_at(x: f64, y: f64) -> Scenario {
    Scenario {
        posture: Posture::Lying,
        receiver: Vector2::new(x, y),
        ..Scenario::default()
    }
}

/// A bed (0.9 × 2.0 m, 0.55 m high) with its long edge toward the robot at `edge` m.
pub fn bed(edge: f64, y: f64) -> Obstacle {
    obstacle(
        "bed",
        Shape::Box {
            center: [edge + 0.45, y],
            size: [0.9, 2.0],
            yaw: 0.0,
            z: [0.0, 0.55],
        },
    )
}

/// A dining table (0.4 m deep toward the robot, 1.2 m wide, its top 0.70–0.74 m high) with
/// its near edge at `edge` m: a top and four legs (what the laser sees).
pub fn table(edge: f64, y: f64) -> Vec<Obstacle> {
    let (depth, width, leg) = (0.4, 1.2, 0.025);
    let mut parts = vec![obstacle(
        "the table",
        Shape::Box {
            center: [edge + depth / 2.0, y],
            size: [depth, width],
            yaw: 0.0,
            z: [0.70, 0.74],
        },
    )];
    for (i, (dx, dy)) in [(0.0, -1.0), (0.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
        .into_iter()
        .enumerate()
    {
        parts.push(obstacle(
            &format!("the table's leg {}", i + 1),
            Shape::Cylinder {
                center: [
                    edge + leg + dx * (depth - 2.0 * leg),
                    y + dy * (width / 2.0 - leg),
                ],
                radius: leg,
                z: [0.0, 0.70],
            },
        ));
    }
    parts
}

/// The scenarios of the table in the module's documentation.
pub fn scenarios() -> Vec<FurnitureScenario> {
    let y = 0.078;
    vec![
        FurnitureScenario {
            name: "bed_edge",
            scenario: Scenario {
                world: World::new(vec![bed(0.75, y)]),
                ..lying_at(1.2, y)
            },
            must_hand_over: true,
        },
        FurnitureScenario {
            name: "chair_pushed",
            scenario: Scenario {
                world: World::new(vec![
                    bed(0.9, y),
                    Obstacle {
                        after_base_moved: Some(0.05),
                        ..obstacle(
                            "chair",
                            Shape::Box {
                                center: [0.75, y],
                                size: [0.4, 0.4],
                                yaw: 0.3,
                                z: [0.0, 0.45],
                            },
                        )
                    },
                ]),
                ..lying_at(1.35, y)
            },
            must_hand_over: false,
        },
        FurnitureScenario {
            name: "footstool_pushed",
            scenario: Scenario {
                posture: Posture::Sitting,
                receiver: Vector2::new(1.2, y),
                world: World::new(vec![Obstacle {
                    after_base_moved: Some(0.02),
                    ..obstacle(
                        "footstool",
                        Shape::Cylinder {
                            center: [FOOTSTOOL_X, y],
                            radius: 0.1,
                            z: [0.0, 0.4],
                        },
                    )
                }]),
                ..Scenario::default()
            },
            must_hand_over: true,
        },
        FurnitureScenario {
            name: "table_between",
            scenario: Scenario {
                posture: Posture::Sitting,
                receiver: Vector2::new(1.35, y),
                world: World::new(table(0.7, y)),
                ..Scenario::default()
            },
            must_hand_over: true,
        },
        FurnitureScenario {
            name: "wall_behind",
            scenario: Scenario {
                world: World::new(vec![
                    bed(0.9, y),
                    obstacle(
                        "wall",
                        Shape::Box {
                            center: [-0.215 - 0.15 - 0.05, 0.0],
                            size: [0.1, 4.0],
                            yaw: 0.0,
                            z: [0.0, 2.5],
                        },
                    ),
                ]),
                ..lying_at(1.35, y)
            },
            must_hand_over: true,
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        handover::task::TaskConfig,
        motion::base_clearance::ClearanceConfig,
        policy::upper_level::LinearPolicy,
        robot::{object::ObjectState, simulation::run},
    };
    use hsr_handover_msgs::hsr_handover_msgs::ExecuteHandoverResult as R;

    fn with_laser() -> TaskConfig {
        TaskConfig {
            clearance: ClearanceConfig {
                scan_timeout: 0.5,
                ..ClearanceConfig::default()
            },
            ..TaskConfig::default()
        }
    }

    fn shipped() -> (LinearPolicy, crate::skill::dmp::PositionDmp) {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let policy = LinearPolicy::load(&root.join("params/models/handover_policy.yaml")).unwrap();
        let dmp = crate::skill::dmp::CartesianDmp::load_yaml(&policy.dmp_path)
            .unwrap()
            .0
            .position()
            .clone();
        (policy, dmp)
    }

    /// A laser that goes silent while the base drives stops it (the retreat leaves the base
    /// where it is); without a scan at all, a plan that needs the base is refused, one the arm
    /// alone reaches is not.
    #[test]
    fn no_scan_no_base_motion() {
        let (policy, dmp) = shipped();
        let cfg = with_laser();
        let lying = lying_at(1.2, 0.078);
        let r = run(
            &Scenario {
                laser_stops_at: Some(0.6),
                ..lying.clone()
            },
            &policy,
            &dmp,
            &cfg,
        )
        .unwrap();
        let res = r.result.as_ref().unwrap();
        assert_eq!(res.outcome, R::ABORTED, "{:?}", r.log);
        assert!(res.reason.starts_with("laser scan stale"), "{}", res.reason);
        assert!(
            r.log.iter().any(|(_, l)| l
                .contains("the retreat leaves the base where it is (no fresh laser scan)")),
            "{:?}",
            r.log
        );
        // silent from the start: refused with the reason
        let r = run(
            &Scenario {
                laser_stops_at: Some(-1.0),
                ..lying
            },
            &policy,
            &dmp,
            &cfg,
        )
        .unwrap();
        let res = r.result.as_ref().unwrap();
        assert_eq!(res.outcome, R::REFUSED, "{:?}", r.log);
        assert!(
            res.reason.contains("no laser scan on /scan"),
            "{}",
            res.reason
        );
        // a standing receiver at 1 m: the arm alone, no scan needed
        let r = run(
            &Scenario {
                laser_stops_at: Some(-1.0),
                ..Scenario::default()
            },
            &policy,
            &dmp,
            &cfg,
        )
        .unwrap();
        assert_eq!(r.outcome(), Some(R::HANDED_OVER), "{:?}", r.log);
    }

    /// With the laser and the collision model on, an empty room changes almost nothing: from
    /// hsrb_interface's `go` and `neutral` and from the carry pose, every posture at the
    /// trained receivers' distances is handed over (the base's small backward shifts stay
    /// within `UNSEEN_SLACK`) but one, named in the test.
    #[test]
    fn with_the_laser_on_an_empty_room_changes_nothing() {
        let (policy, dmp) = shipped();
        let cfg = with_laser();
        for start in crate::motion::poses::NamedPose::ALL {
            for posture in Posture::KNOWN {
                for x in [0.9, 1.05, 1.2] {
                    let s = Scenario {
                        start_arm: start.arm(),
                        posture,
                        receiver: Vector2::new(x, 0.078),
                        ..Scenario::default()
                    };
                    let r = run(&s, &policy, &dmp, &cfg).unwrap();
                    if r.outcome() == Some(R::HANDED_OVER) {
                        continue;
                    }
                    // the one exception: a standing receiver's point 0.3 m ahead of the
                    // robot needs the base to back up, more than its laser has seen; the
                    // arm alone would sweep the hand past the head (collision model)
                    let end = r.log.last().map(|(_, l)| l.as_str()).unwrap_or("");
                    assert!(
                        start == crate::motion::poses::NamedPose::Go
                            && posture == Posture::Standing
                            && x == 0.9
                            && end.contains("blocked: the base would move into space"),
                        "{start} {posture:?} at {x} m: {:?}",
                        r.log
                    );
                    assert_eq!(r.base_contact, None);
                }
            }
        }
    }

    #[test]
    fn hand_overs_among_furniture_keep_the_base_and_the_arm_clear() {
        let (policy, dmp) = shipped();
        let margin = with_laser().clearance.margin;
        for f in scenarios() {
            // the executor knows the furniture that is there from the start (a scene file)
            let cfg = TaskConfig {
                scene: crate::motion::scene::Scene {
                    obstacles: f.scenario.world.obstacles.clone(),
                }
                .known(),
                ..with_laser()
            };
            let r = run(&f.scenario, &policy, &dmp, &cfg).unwrap();
            let story: Vec<String> = r.log.iter().map(|(t, l)| format!("{t:.2} {l}")).collect();
            let story = story.join("\n");
            eprintln!(
                "{}: {:?} min clearance {:.3}, arm {:.3} ({})\n{story}",
                f.name,
                r.result
                    .as_ref()
                    .map(|r| (R::outcome_name(r.outcome), &r.reason)),
                r.min_base_clearance,
                r.min_arm_clearance.0,
                r.min_arm_clearance.1,
            );
            assert_eq!(r.base_contact, None, "{}: {story}", f.name);
            assert_eq!(r.arm_contact, None, "{}: {story}", f.name);
            // and the arm its margin from what it knows (1 cm for the controller's tracking)
            let (gap, with) = &r.min_arm_clearance;
            let least = if with.contains("the robot's") {
                cfg.arm.self_margin
            } else {
                cfg.arm.margin
            };
            assert!(
                *gap >= least - 0.01,
                "{}: the arm {gap:.3} m {with}",
                f.name
            );
            if f.must_hand_over {
                assert_eq!(r.outcome(), Some(R::HANDED_OVER), "{}: {story}", f.name);
                assert_eq!(r.object, ObjectState::Taken, "{}", f.name);
            }
            // the base keeps the margin (1 cm for the controller's tracking of the plan)
            assert!(
                r.min_base_clearance >= margin - 0.01,
                "{}: {:.3} m\n{story}",
                f.name,
                r.min_base_clearance
            );
        }
    }
}
