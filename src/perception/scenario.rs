//! Synthetic person detections for a scripted receiver (the suite's own test scenarios).
//!
//! A scenario is a timeline of postures with transitions between them. For each frame it
//! produces the `vision_msgs` detections a head camera and a 3-D person detector would give:
//! a `Detection3DArray` in the robot frame (box size from the posture's body dimensions,
//! centre at the receiver) and a `Detection2DArray` from a pinhole projection of that box,
//! both with seeded noise, optional clutter (a chair, a far-away bystander) and dropouts.
//! `handover bag synth` writes them to a rosbag2 bag with the expected outcome beside it.

use hsr_handover_msgs::{
    builtin_interfaces::Time,
    geometry_msgs::{Point, Pose, PoseWithCovariance, Quaternion, Vector3 as V3},
    std_msgs::Header,
    vision_msgs::{
        BoundingBox2D, BoundingBox3D, Detection2D, Detection2DArray, Detection3D, Detection3DArray,
        ObjectHypothesis, ObjectHypothesisWithPose, Point2D, Pose2D,
    },
};
use serde::{Deserialize, Serialize};

use crate::{
    perception::posture::{Posture, POSTURES},
    rng::Rng,
};

/// One span of the timeline. `posture: None` = transition (dimensions blend linearly).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Span {
    pub start: f64,
    pub end: f64,
    /// `standing`, `sitting`, `lying`, `transition` or `absent` (nobody in view).
    pub label: String,
}

/// Scenario description (also written next to the bag as `expected.yaml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    pub spans: Vec<Span>,
    /// Receiver position in the robot frame (m) at t = 0, and its velocity (m/s).
    pub receiver: [f64; 2],
    #[serde(default)]
    pub receiver_velocity: [f64; 2],
    /// Detection rate (Hz).
    pub rate_hz: f64,
    /// Relative size noise (1 sigma).
    pub noise: f64,
    /// Probability that a frame is dropped.
    #[serde(default)]
    pub dropout: f64,
    /// Add a chair and a distant bystander.
    #[serde(default)]
    pub clutter: bool,
    pub seed: u64,
    /// Bag start time (ns since epoch).
    pub start_ns: u64,
    /// Probability that a frame's receiver box is partly occluded (lower 30-50 % of the body
    /// hidden, in both the image and the 3-D box).
    #[serde(default)]
    pub occlusion: f64,
    /// Other people in view.
    #[serde(default)]
    pub bystanders: Vec<Bystander>,
    /// What the suite must do with this bag (replay tests compare against it).
    #[serde(default)]
    pub expected: Option<Expected>,
    /// The camera of the image boxes (default: the suite's 640 x 480 wide-angle camera).
    #[serde(default, skip_serializing_if = "SynthCamera::is_default")]
    pub camera: SynthCamera,
}

/// A pinhole camera looking along the robot's +x, for the image boxes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SynthCamera {
    /// Image size (px).
    pub width: f64,
    pub height: f64,
    /// Focal length (px).
    pub focal: f64,
    /// Height of the optical centre above the floor (m).
    pub mount_height: f64,
    /// The head tilts to look at the receiver's box centre (as the HSR's head does when it
    /// tracks a person), boxes are the projection of all eight corners, a box wholly outside
    /// the image is not detected, and a lying receiver lies across the view. Without it (the
    /// suite's scenario bags) the camera looks level and sees a lying body's full length.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub tilt_to_receiver: bool,
}

impl Default for SynthCamera {
    fn default() -> Self {
        SynthCamera {
            width: 640.0,
            height: 480.0,
            focal: 250.0,
            mount_height: 1.0,
            tilt_to_receiver: false,
        }
    }
}

impl SynthCamera {
    fn is_default(&self) -> bool {
        *self == SynthCamera::default()
    }
}

/// Another person in view (never the receiver).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bystander {
    /// Detection id.
    pub id: String,
    /// `standing`, `sitting` or `lying`.
    pub label: String,
    /// Position (m, robot frame) at `from`, and velocity (m/s).
    pub position: [f64; 2],
    #[serde(default)]
    pub velocity: [f64; 2],
    /// In view from..until (s).
    pub from: f64,
    pub until: f64,
}

/// The expected outcome of replaying a scenario through the suite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Expected {
    /// Postures published by context_estimator, in order, repeats merged (`unknown` when
    /// the receiver is lost), leading unknowns (before the first detection) not counted.
    pub postures: Vec<Posture>,
    /// Postures of the plans handover_policy publishes, in order, repeats merged.
    pub plans: Vec<Posture>,
    /// At least this many plans (a moving receiver is re-planned for).
    #[serde(default = "one")]
    pub min_plans: usize,
    /// Replay rate at which the outcome holds with the nodes on the system clock (only the
    /// input faster, the hand-over motions in real time). The replay tests run everything
    /// on simulated time instead (`tests/replay_bags.rs`, 5×), where the rate is free.
    pub replay_rate: f64,
    /// Seconds to keep the suite running after the replay.
    pub settle: f64,
}

fn one() -> usize {
    1
}

/// Body box (depth x, width y, height z) in metres and centre height for a posture label.
fn body(label: &str) -> Option<[f64; 4]> {
    POSTURES.iter().find(|c| c.name == label).map(|c| c.body)
}

/// One generated frame.
#[derive(Debug, Clone)]
pub struct Frame {
    pub t_ns: u64,
    pub d2: Detection2DArray,
    pub d3: Detection3DArray,
}

impl Scenario {
    /// The ground-truth label at time `t` (s from start).
    pub fn label_at(&self, t: f64) -> &str {
        self.spans
            .iter()
            .find(|s| t >= s.start && t < s.end)
            .map(|s| s.label.as_str())
            .unwrap_or("absent")
    }

    /// Ground-truth posture for scoring (`None` in transitions).
    pub fn posture_at(&self, t: f64) -> Option<Posture> {
        match self.label_at(t) {
            "transition" => None,
            "absent" => Some(Posture::Unknown),
            l => l.parse().ok(),
        }
    }

    pub fn duration(&self) -> f64 {
        self.spans.iter().map(|s| s.end).fold(0.0, f64::max)
    }

    /// The receiver's body box for a posture label. With a camera that projects truly (tilting
    /// to the receiver), a lying body lies across the view, as a bed the robot comes to from
    /// its side (seen end-on, a body's image box cannot tell lying from standing).
    fn body_of(&self, label: &str) -> Option<[f64; 4]> {
        let mut b = body(label)?;
        if self.camera.tilt_to_receiver && b[0] > b[1] {
            b.swap(0, 1);
        }
        Some(b)
    }

    /// Body box at `t`, blending through transitions.
    fn body_at(&self, t: f64) -> Option<[f64; 4]> {
        let i = self.spans.iter().position(|s| t >= s.start && t < s.end)?;
        let s = &self.spans[i];
        if s.label != "transition" {
            return self.body_of(&s.label);
        }
        let before = i
            .checked_sub(1)
            .and_then(|j| self.body_of(&self.spans[j].label))?;
        let after = self.spans.get(i + 1).and_then(|n| self.body_of(&n.label))?;
        let a = ((t - s.start) / (s.end - s.start)).clamp(0.0, 1.0);
        let mut out = [0.0; 4];
        for k in 0..4 {
            out[k] = before[k] + a * (after[k] - before[k]);
        }
        Some(out)
    }

    /// All frames of the scenario.
    pub fn frames(&self) -> Vec<Frame> {
        let mut rng = Rng::new(self.seed);
        // Occlusions draw from their own stream, so older scenarios keep their frames.
        let mut rng_extra = Rng::new(self.seed ^ 0x0CC1_0DED);
        let n = (self.duration() * self.rate_hz).floor() as usize;
        let mut out = Vec::with_capacity(n);
        let mut tilt: f64 = 0.0;
        for k in 0..n {
            let t = k as f64 / self.rate_hz;
            if rng.uniform() < self.dropout {
                continue;
            }
            let t_ns = self.start_ns + (t * 1e9).round() as u64;
            let stamp = Time::from_nanos(t_ns as i64);
            let mut d2 = Detection2DArray {
                header: Header::new("head_rgbd_sensor_rgb_frame", stamp),
                detections: vec![],
            };
            let mut d3 = Detection3DArray {
                header: Header::new("base_footprint", stamp),
                detections: vec![],
            };
            // the head's tilt follows the receiver; without one in view it stays where it was
            if let Some(b) = self.body_at(t) {
                let noisy = |v: f64, rng: &mut Rng| v * (1.0 + self.noise * rng.normal());
                let size = [
                    noisy(b[0], &mut rng),
                    noisy(b[1], &mut rng),
                    noisy(b[2], &mut rng),
                ];
                let mut pos = [
                    self.receiver[0] + self.receiver_velocity[0] * t + 0.01 * rng.normal(),
                    self.receiver[1] + self.receiver_velocity[1] * t + 0.01 * rng.normal(),
                    b[3],
                ];
                let score = 0.75 + 0.2 * rng.uniform();
                let mut size = size;
                if self.occlusion > 0.0 && rng_extra.uniform() < self.occlusion {
                    // The lower part of the body hidden (a table, another person).
                    let hidden = (0.3 + 0.2 * rng_extra.uniform()) * size[2];
                    size[2] -= hidden;
                    pos[2] += hidden / 2.0;
                }
                d3.detections.push(det3("1", "person", score, pos, size));
                // the head looks at the body's centre (where the whole body is)
                tilt = (self.camera.mount_height - b[3]).atan2(pos[0]);
                d2.detections
                    .extend(project(&self.camera, tilt, "1", "person", score, pos, size));
            }
            for by in &self.bystanders {
                if t < by.from || t >= by.until {
                    continue;
                }
                let Some(bb) = body(&by.label) else { continue };
                let dt = t - by.from;
                let pos = [
                    by.position[0] + by.velocity[0] * dt,
                    by.position[1] + by.velocity[1] * dt,
                    bb[3],
                ];
                let size = [bb[0], bb[1], bb[2]];
                d3.detections.push(det3(&by.id, "person", 0.85, pos, size));
                d2.detections.extend(project(
                    &self.camera,
                    tilt,
                    &by.id,
                    "person",
                    0.85,
                    pos,
                    size,
                ));
            }
            if self.clutter {
                d3.detections.push(det3(
                    "2",
                    "person",
                    0.8,
                    [3.5, -1.0, 0.87],
                    [0.35, 0.5, 1.75],
                ));
                d2.detections.extend(project(
                    &self.camera,
                    tilt,
                    "2",
                    "person",
                    0.8,
                    [3.5, -1.0, 0.87],
                    [0.35, 0.5, 1.75],
                ));
                d2.detections.extend(project(
                    &self.camera,
                    tilt,
                    "7",
                    "chair",
                    0.7,
                    [1.2, 0.8, 0.45],
                    [0.5, 0.5, 0.9],
                ));
            }
            out.push(Frame { t_ns, d2, d3 });
        }
        out
    }
}

fn hypothesis(class: &str, score: f64) -> Vec<ObjectHypothesisWithPose> {
    vec![ObjectHypothesisWithPose {
        hypothesis: ObjectHypothesis {
            class_id: class.into(),
            score,
        },
        pose: PoseWithCovariance::default(),
    }]
}

fn det3(id: &str, class: &str, score: f64, pos: [f64; 3], size: [f64; 3]) -> Detection3D {
    Detection3D {
        header: Header::default(),
        results: hypothesis(class, score),
        bbox: BoundingBox3D {
            center: Pose {
                position: Point {
                    x: pos[0],
                    y: pos[1],
                    z: pos[2],
                },
                orientation: Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                    w: 1.0,
                },
            },
            size: V3 {
                x: size[0],
                y: size[1],
                z: size[2],
            },
        },
        id: id.into(),
    }
}

/// The image detection of a robot-frame box: [`tilted`] for a camera that tilts to the
/// receiver, else [`level`]; `None` where the camera does not see it.
fn project(
    cam: &SynthCamera,
    tilt: f64,
    id: &str,
    class: &str,
    score: f64,
    pos: [f64; 3],
    size: [f64; 3],
) -> Option<Detection2D> {
    let (centre, extent) = if cam.tilt_to_receiver {
        tilted(cam, tilt, pos, size)?
    } else {
        level(cam, pos, size)
    };
    Some(image_box(id, class, score, centre, extent))
}

/// An image box: its centre and size (px).
type PixelBox = ([f64; 2], [f64; 2]);

/// The image box of a robot-frame box seen by a camera pitched down by `tilt` (rad): the
/// eight corners projected, the box clipped to the image; `None` if it is wholly outside
/// the image or behind the camera.
fn tilted(cam: &SynthCamera, tilt: f64, pos: [f64; 3], size: [f64; 3]) -> Option<PixelBox> {
    let (sin, cos) = tilt.sin_cos();
    let (mut u0, mut u1, mut v0, mut v1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for k in 0..8 {
        let corner =
            |axis: usize| pos[axis] + if k >> axis & 1 == 1 { 0.5 } else { -0.5 } * size[axis];
        let (x, y, dz) = (corner(0), corner(1), corner(2) - cam.mount_height);
        let forward = x * cos - dz * sin;
        let up = x * sin + dz * cos;
        if forward < 0.05 {
            return None; // a corner at or behind the camera: no detector reports it
        }
        let u = cam.width / 2.0 - cam.focal * y / forward;
        let v = cam.height / 2.0 - cam.focal * up / forward;
        (u0, u1, v0, v1) = (u0.min(u), u1.max(u), v0.min(v), v1.max(v));
    }
    let (u0, u1) = (u0.clamp(0.0, cam.width), u1.clamp(0.0, cam.width));
    let (v0, v1) = (v0.clamp(0.0, cam.height), v1.clamp(0.0, cam.height));
    if u1 - u0 < 1.0 || v1 - v0 < 1.0 {
        return None;
    }
    Some(([(u0 + u1) / 2.0, (v0 + v1) / 2.0], [u1 - u0, v1 - v0]))
}

/// Projects a robot-frame box into the synthetic camera looking level along +x, clipped to
/// the image.
fn level(cam: &SynthCamera, pos: [f64; 3], size: [f64; 3]) -> PixelBox {
    let image = [cam.width, cam.height];
    let focal = cam.focal;
    let depth = (pos[0] - size[0] / 2.0).max(0.3);
    let u = |y: f64| image[0] / 2.0 - focal * y / depth;
    let v = |z: f64| image[1] / 2.0 - focal * (z - cam.mount_height) / depth;
    let (u0, u1) = (
        u(pos[1] + size[1] / 2.0).clamp(0.0, image[0]),
        u(pos[1] - size[1] / 2.0).clamp(0.0, image[0]),
    );
    let (v0, v1) = (
        v(pos[2] + size[2] / 2.0).clamp(0.0, image[1]),
        v(pos[2] - size[2] / 2.0).clamp(0.0, image[1]),
    );
    // A box lying along x shows its length in the image only partly (seen end-on): use its
    // larger horizontal extent, as a camera looking at a bed from the side would.
    let w = if size[0] > size[1] {
        (focal * size[0] / depth).min(image[0])
    } else {
        u1 - u0
    };
    ([(u0 + u1) / 2.0, (v0 + v1) / 2.0], [w, v1 - v0])
}

/// An image detection: its box's centre and size (px).
fn image_box(id: &str, class: &str, score: f64, centre: [f64; 2], size: [f64; 2]) -> Detection2D {
    Detection2D {
        header: Header::default(),
        results: hypothesis(class, score),
        bbox: BoundingBox2D {
            center: Pose2D {
                position: Point2D {
                    x: centre[0],
                    y: centre[1],
                },
                theta: 0.0,
            },
            size_x: size[0],
            size_y: size[1],
        },
        id: id.into(),
    }
}

/// The scenario `handover demo` plays: a receiver who stands, then sits, then lies.
pub fn stand_sit_lie() -> Scenario {
    let span = |start: f64, end: f64, label: &str| Span {
        start,
        end,
        label: label.into(),
    };
    Scenario {
        name: "receiver_stand_sit_lie".into(),
        description: "One receiver 1 m in front of the robot: stands (0-20 s), sits down (transition 20-21.5 s), sits (21.5-36.5 s), lies down (36.5-38 s), lies (38-50 s). One hand-over per posture (each span is longer than its hand-over at the 0.15 m/s hand speed limit).".into(),
        spans: vec![span(0.0, 20.0, "standing"), span(20.0, 21.5, "transition"), span(21.5, 36.5, "sitting"), span(36.5, 38.0, "transition"), span(38.0, 50.0, "lying")],
        receiver: [1.0, 0.078],
        receiver_velocity: [0.0, 0.0],
        rate_hz: 15.0,
        noise: 0.03,
        dropout: 0.02,
        clutter: false,
        seed: 7,
        start_ns: 1_760_000_000_000_000_000,
        occlusion: 0.0,
        bystanders: vec![],
        camera: SynthCamera::default(),
        expected: Some(Expected {
            postures: vec![Posture::Standing, Posture::Sitting, Posture::Lying],
            plans: vec![Posture::Standing, Posture::Sitting, Posture::Lying],
            min_plans: 3,
            replay_rate: 1.0,
            settle: 25.0,
        }),
    }
}

fn span(start: f64, end: f64, label: &str) -> Span {
    Span {
        start,
        end,
        label: label.into(),
    }
}

/// A scenario with the common camera settings (15 Hz, noise, dropped frames, occlusions).
fn base(
    name: &str,
    description: &str,
    spans: Vec<Span>,
    receiver: [f64; 2],
    seed: u64,
    expected: Expected,
) -> Scenario {
    Scenario {
        name: name.into(),
        description: description.into(),
        spans,
        receiver,
        receiver_velocity: [0.0, 0.0],
        rate_hz: 15.0,
        noise: 0.05,
        dropout: 0.03,
        clutter: false,
        seed,
        start_ns: 1_760_000_000_000_000_000,
        occlusion: 0.03,
        bystanders: vec![],
        camera: SynthCamera::default(),
        expected: Some(expected),
    }
}

fn expect(postures: &[Posture], plans: &[Posture], replay_rate: f64, settle: f64) -> Expected {
    Expected {
        postures: postures.to_vec(),
        plans: plans.to_vec(),
        min_plans: 1,
        replay_rate,
        settle,
    }
}

/// The names [`by_name`] knows (the bags in `bags/`).
pub const NAMES: &[&str] = &[
    "receiver_stand_sit_lie",
    "receiver_standing",
    "receiver_sitting",
    "receiver_lying",
    "posture_change_during_handover",
    "receiver_moving",
    "receiver_lost",
    "detections_with_clutter",
];

/// The suite's scenario of that name (see [`NAMES`]).
pub fn by_name(name: &str) -> Option<Scenario> {
    use Posture::*;
    let s = match name {
        "receiver_stand_sit_lie" | "stand-sit-lie" => stand_sit_lie(),
        "receiver_standing" => base(
            name,
            "A receiver standing 1.1 m in front of the robot for 10 s (image boxes cut by the frame, occlusions, dropped frames). One hand-over for a standing receiver.",
            vec![span(0.0, 10.0, "standing")],
            [1.1, 0.1],
            11,
            expect(&[Standing], &[Standing], 2.0, 2.0),
        ),
        "receiver_sitting" => base(
            name,
            "A receiver sitting 1.0 m in front of the robot for 10 s. One hand-over for a sitting receiver.",
            vec![span(0.0, 10.0, "sitting")],
            [1.0, 0.0],
            12,
            expect(&[Sitting], &[Sitting], 2.0, 2.0),
        ),
        "receiver_lying" => base(
            name,
            "A receiver lying (bed) 1.3 m in front of the robot for 10 s. One hand-over for a lying receiver.",
            vec![span(0.0, 10.0, "lying")],
            [1.3, 0.078],
            13,
            expect(&[Lying], &[Lying], 2.0, 2.0),
        ),
        "posture_change_during_handover" => base(
            name,
            "The receiver stands (0-4 s), sits down while the robot is handing over (transition 4-5.5 s) and sits (5.5-14 s): the standing hand-over is replaced by a sitting one.",
            vec![span(0.0, 4.0, "standing"), span(4.0, 5.5, "transition"), span(5.5, 14.0, "sitting")],
            [1.0, 0.078],
            14,
            expect(&[Standing, Sitting], &[Standing, Sitting], 1.0, 2.0),
        ),
        "receiver_moving" => {
            let mut s = base(
                name,
                "A standing receiver walks towards the robot from (1.8, 0.4) m to about (1.1, 0.05) m over 12 s: the hand-over is re-planned as they move.",
                vec![span(0.0, 12.0, "standing")],
                [1.8, 0.4],
                15,
                Expected {
                    min_plans: 3,
                    ..expect(&[Standing], &[Standing], 1.0, 2.0)
                },
            );
            s.receiver_velocity = [-0.06, -0.03];
            s
        }
        "receiver_lost" => {
            let mut s = base(
                name,
                "The receiver stands (0-4 s), then walks out of view mid-hand-over (nobody there from 4 s; a bystander 3.6 m away stays in view). The suite may take its stale timeout (1 s: the transition span 4-5 s) to call the receiver lost; then the posture is unknown and the arm holds.",
                vec![span(0.0, 4.0, "standing"), span(4.0, 5.0, "transition"), span(5.0, 10.0, "absent")],
                [1.0, 0.078],
                16,
                expect(&[Standing, Unknown], &[Standing], 1.0, 1.0),
            );
            s.clutter = true;
            s
        }
        "detections_with_clutter" => {
            let mut s = base(
                name,
                "A sitting receiver 1.2 m away with a standing bystander at (1.9, 0.9) m, a passer-by walking between them and the robot (3-6 s), a chair, more occlusions and dropped frames: the receiver stays the one sitting.",
                vec![span(0.0, 8.0, "sitting")],
                [1.2, -0.1],
                17,
                expect(&[Sitting], &[Sitting], 2.0, 2.0),
            );
            s.clutter = true;
            s.occlusion = 0.08;
            s.dropout = 0.06;
            s.bystanders = vec![
                Bystander {
                    id: "4".into(),
                    label: "standing".into(),
                    position: [1.9, 0.9],
                    velocity: [0.0, 0.0],
                    from: 0.0,
                    until: 8.0,
                },
                Bystander {
                    id: "5".into(),
                    label: "standing".into(),
                    position: [0.8, 1.5],
                    velocity: [0.0, -1.0],
                    from: 3.0,
                    until: 6.0,
                },
            ];
            s
        }
        _ => return None,
    };
    Some(s)
}

/// Writes a scenario as a rosbag2 bag (`/person_detections`, `/person_detections_3d`,
/// best-effort like a camera driver) with `scenario.yaml` (the expected outcome) beside it.
pub fn write_bag(s: &Scenario, dir: &std::path::Path) -> Result<(), crate::io::bag::BagError> {
    use crate::io::bag::{BagWriter, QosProfileDesc};
    let mut w = BagWriter::create(dir)?;
    let sensor = QosProfileDesc {
        reliable: false,
        transient_local: false,
        depth: 5,
    };
    let t2 = w.add_topic::<Detection2DArray>("/person_detections", &sensor)?;
    let t3 = w.add_topic::<Detection3DArray>("/person_detections_3d", &sensor)?;
    for f in s.frames() {
        w.write(t2, f.t_ns, &f.d2)?;
        w.write(t3, f.t_ns, &f.d3)?;
    }
    w.finish()?;
    let path = dir.join("scenario.yaml");
    let yaml = serde_yaml::to_string(s).map_err(|e| crate::io::bag::BagError::Io {
        path: path.clone(),
        source: std::io::Error::other(e.to_string()),
    })?;
    std::fs::write(&path, yaml).map_err(|source| crate::io::bag::BagError::Io { path, source })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::posture::{classify_box, PostureThresholds};

    #[test]
    fn generated_boxes_classify_as_their_posture_in_2d_and_3d() {
        let s = stand_sit_lie();
        let th = PostureThresholds::default();
        let mut ok = 0;
        let mut scored = 0;
        for f in s.frames() {
            let t = (f.t_ns - s.start_ns) as f64 * 1e-9;
            let Some(truth) = s.posture_at(t) else {
                continue;
            };
            let b3 = &f.d3.detections[0].bbox.size;
            let b2 = &f.d2.detections[0].bbox;
            scored += 2;
            ok += (classify_box(b3.z, b3.x.max(b3.y), &th) == truth) as usize;
            ok += (classify_box(b2.size_y, b2.size_x, &th) == truth) as usize;
        }
        assert!(ok as f64 / scored as f64 > 0.97, "{ok}/{scored}");
    }

    #[test]
    fn every_named_scenario_has_an_expected_outcome_the_estimator_meets() {
        use crate::{
            perception::estimation::{ContextEstimator, EstimatorParams},
            perception::scoring::{score, Truth},
        };
        for name in NAMES {
            let s = by_name(name).unwrap();
            let e = s.expected.clone().unwrap();
            assert!(e.replay_rate > 0.0 && !e.postures.is_empty(), "{name}");
            // The estimator fed the frames at their times reports the expected sequence.
            let mut est = ContextEstimator::new(EstimatorParams::default()).unwrap();
            let mut samples = vec![];
            for f in s.frames() {
                let t = (f.t_ns - s.start_ns) as f64 * 1e-9;
                est.update_2d(t, &f.d2).unwrap();
                samples.push((t, est.update_3d(t, &f.d3).unwrap().estimate.posture));
            }
            let mut seq: Vec<Posture> = vec![];
            for (_, p) in &samples {
                if seq.last() != Some(p) && !(seq.is_empty() && *p == Posture::Unknown) {
                    seq.push(*p);
                }
            }
            // The bag ends while the receiver is lost: time runs on.
            if s.spans.last().is_some_and(|l| l.label == "absent") {
                let end = s.duration();
                let p = est.tick(end).unwrap().estimate.posture;
                if seq.last() != Some(&p) {
                    seq.push(p);
                }
            }
            assert_eq!(seq, e.postures, "{name}");
            let truth = Truth::from_spans(&s.spans).unwrap();
            let sc = score(&truth, &samples);
            println!("{name}: {sc}");
            sc.check(0.97, 0.5, 0.5)
                .unwrap_or_else(|err| panic!("{name}: {err}"));
        }
        assert!(by_name("nope").is_none());
    }

    /// Nothing in the estimator is tied to one camera rate or noise level: the stand/sit/lie
    /// timeline at 10 and 30 Hz, with low and high box noise, 10 % dropped frames, 10 %
    /// occluded boxes, bystanders and a passer-by: >= 97 % of scored frames, one change per
    /// true change.
    #[test]
    fn estimator_generalises_over_rates_noise_and_clutter() {
        use crate::{
            perception::estimation::{ContextEstimator, EstimatorParams},
            perception::scoring::{score, Truth},
        };
        let clutter = by_name("detections_with_clutter").unwrap().bystanders;
        for (rate_hz, noise, seed) in [
            (10.0, 0.03, 1),
            (10.0, 0.08, 2),
            (30.0, 0.03, 3),
            (30.0, 0.08, 4),
        ] {
            let s = Scenario {
                rate_hz,
                noise,
                seed,
                dropout: 0.1,
                occlusion: 0.1,
                clutter: true,
                bystanders: clutter.clone(),
                ..stand_sit_lie()
            };
            let mut est = ContextEstimator::new(EstimatorParams::default()).unwrap();
            let mut samples = vec![];
            for f in s.frames() {
                let t = (f.t_ns - s.start_ns) as f64 * 1e-9;
                est.update_2d(t, &f.d2).unwrap();
                samples.push((t, est.update_3d(t, &f.d3).unwrap().estimate.posture));
            }
            let sc = score(&Truth::from_spans(&s.spans).unwrap(), &samples);
            println!("{rate_hz} Hz, noise {noise}: {sc}");
            // Noisier, sparser evidence takes longer to be sure of: up to 1 s here (the
            // sample bag's 0.5 s is met with its own noise and rate, see posture_score).
            sc.check(0.97, 1.0, 1.0)
                .unwrap_or_else(|e| panic!("{rate_hz} Hz, noise {noise}: {e}"));
        }
    }

    #[test]
    fn same_seed_same_frames() {
        let a = stand_sit_lie().frames();
        let b = stand_sit_lie().frames();
        assert_eq!(a.len(), b.len());
        assert_eq!(a[10].d3, b[10].d3);
    }
}
