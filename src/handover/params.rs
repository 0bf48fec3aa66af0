//! The `dmp_executor` node's parameters (`params/dmp_executor.yaml`): what people edit,
//! validated into a [`TaskConfig`]. Training reads the same file, so the shipped policy is
//! rehearsed with the executor's own limits and carry pose.

use std::path::Path;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::{
    config::{CommandMode, TaskConfig},
    payload::PayloadSettings,
    release::PullSettings,
};
use crate::motion::{executor::ExecutorConfig, limiters::SpeedSeparation};

/// Speed and separation monitoring (ISO/TS 15066) and the path's smoothness.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SpeedParams {
    /// Hand speed within `separation_near` of the receiver (m/s)...
    pub near: f64,
    /// ...beyond `separation_far` (m/s), and linearly in between.
    pub far: f64,
    pub separation_near: f64,
    pub separation_far: f64,
    /// Radius of the receiver's body around their detected position (m).
    pub receiver_radius: f64,
    /// How fast a slowed-down stretch may change its speed multiplier (1/s).
    pub change_rate: f64,
    /// Hand acceleration along a path (m/s²).
    pub max_acceleration: f64,
}

/// The release detector and the release.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReleaseParams {
    /// `pull` (the suite's detector) or `cusum_fz` (the original work's, to compare).
    pub detector: String,
    /// Residual below `max(drift, noise_factor × σ)` counts as no change (N).
    pub drift: f64,
    pub noise_factor: f64,
    /// A sample adds at most this (N).
    pub clip: f64,
    /// The sequential test fires at this (N·s).
    pub threshold: f64,
    /// The first samples after a goal only teach the payload model (s).
    pub baseline_window: f64,
    /// The payload model keeps learning while the statistic is below this share of the
    /// threshold.
    pub adapt_below: f64,
    /// Wrist force noise per axis (N), before it is measured.
    pub sensor_noise: f64,
    /// Prior uncertainty of the object's mass (kg) and of the sensor bias (N).
    pub mass_std: f64,
    pub bias_std: f64,
    /// Forgetting of the payload model (s).
    pub memory: f64,
    /// The gripper measured open this long = the object has left (s); it must open within
    /// `timeout` (s).
    pub confirm_time: f64,
    pub timeout: f64,
}

/// The gripper (`hand_motor_joint`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GripperParams {
    /// Open position (rad; the URDF's upper limit) and how long opening takes (s).
    pub open: f64,
    pub open_time: f64,
    /// It holds something only below this aperture (rad).
    pub holding_max: f64,
}

/// The base kept clear of the laser's returns (`motion::base_clearance`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BaseParams {
    /// Radius of the base's footprint (m; the HSR-B's 430 mm diameter).
    pub footprint_radius: f64,
    /// The least distance from the footprint to a scanned return on a planned path (m).
    pub margin: f64,
    /// A scan older than this while the base moves stops it; a plan that moves the base
    /// needs a scan this fresh (s; 0 = no laser: the base's path is not checked).
    pub scan_timeout: f64,
    /// Beams a scan must have (0 = any; the HSR-B's laser has 721).
    pub scan_beams: i64,
}

/// The arm kept clear of the robot itself, the scene and the receiver
/// (`motion::collision`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArmParams {
    /// The least gap from the arm to the scene and the receiver's body (m).
    pub margin: f64,
    /// The least gap from the arm to the robot's own base, torso and head (m).
    pub self_margin: f64,
    /// Within this of the hand-over point the hand may come nearer the receiver (m).
    pub receiver_exempt: f64,
    /// Known furniture (a world file: boxes and cylinders in `odom`); `""`: none.
    pub scene_file: String,
}

impl Default for ArmParams {
    fn default() -> Self {
        ExecutorParams::default().arm
    }
}

impl Default for BaseParams {
    fn default() -> Self {
        ExecutorParams::default().base
    }
}

/// Parameters of the `dmp_executor` node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExecutorParams {
    /// Name of the `hsr_handover_msgs/action/ExecuteHandover` action.
    pub action_name: String,
    /// Start a hand-over by itself whenever idle and a receiver is seen (the old automatic
    /// behaviour); off: only goals move the arm toward people.
    pub auto_start: bool,
    /// Controller period (s): the DMP is integrated at this step.
    pub control_period: f64,
    /// The arm's carry pose, retreated to after a hand-over: arm_lift, arm_flex,
    /// arm_roll, wrist_flex, wrist_roll (m, rad).
    pub carry_pose: Vec<f64>,
    /// Mass of the held object (kg) for the release detector, unless the goal gives one.
    pub object_mass: f64,
    /// Defaults of the goal's timeouts (s).
    pub receiver_timeout: f64,
    pub pull_timeout: f64,
    pub speed: SpeedParams,
    /// Fraction of each joint velocity limit and of the allowed hand speed a plan may use.
    pub velocity_margin: f64,
    /// Workspace box for the hand-over point in base_footprint (m): [x, y, z].
    pub workspace_min: Vec<f64>,
    pub workspace_max: Vec<f64>,
    /// Refuse plans the limits would make last longer than this times nominal.
    pub max_time_scale: f64,
    /// Keep the object upright.
    pub keep_upright: bool,
    /// IK cost weights: arm [lift, flex, roll, wrist_flex, wrist_roll], base [x, y, yaw].
    pub arm_weights: Vec<f64>,
    pub base_weights: Vec<f64>,
    /// Stop if `/joint_states` is older than this (s).
    pub joint_state_timeout: f64,
    /// The receiver is lost when their context is unknown or older than this (s; 0 = off).
    pub context_timeout: f64,
    /// Stop if the wrist force is older than this while holding the object (s).
    pub wrench_timeout: f64,
    /// Hand within this distance of the hand-over point = arrived (m).
    pub goal_tolerance: f64,
    /// Time after the planned duration to arrive before failing (s).
    pub goal_time_tolerance: f64,
    /// Monitoring, feedback and streaming rate (Hz).
    pub monitor_rate_hz: f64,
    /// URDF for the kinematics; empty = the embedded `urdf/hsrb.urdf`.
    pub urdf_file: String,
    /// Take the kinematics from `/robot_description` (goals are refused until it arrives).
    pub use_robot_description: bool,
    /// `trajectory`: the whole plan at once; `stream`: a rolling horizon.
    pub command_mode: String,
    /// Rolling horizon: how far ahead each streamed command reaches (s).
    pub horizon: f64,
    /// A stop decelerates to rest in this time (s).
    pub stop_time: f64,
    /// Stop if a joint is further than this from its command (m or rad).
    pub max_tracking_error: f64,
    /// `topic`: the controllers' `joint_trajectory` topics; `action`: their
    /// `follow_joint_trajectory` actions.
    pub command_interface: String,
    /// DDS mapping of the action services: `enhanced` (rmw_fastrtps), `cyclone`, `basic`.
    pub service_mapping: String,
    /// The node whose `/handover/plan`s are executed (fully qualified, or relative to the
    /// executor's namespace); plans from other nodes are logged and ignored. `""`: any.
    pub plan_source: String,
    pub release: ReleaseParams,
    pub gripper: GripperParams,
    pub base: BaseParams,
    pub arm: ArmParams,
    /// `SCHED_FIFO` priority of the node's process (1..=99; 0 = the normal scheduler), read at
    /// start-up; see the nodes' `ros::realtime`.
    pub thread_priority: i64,
}

impl Default for SpeedParams {
    fn default() -> Self {
        ExecutorParams::default().speed
    }
}

impl Default for ReleaseParams {
    fn default() -> Self {
        ExecutorParams::default().release
    }
}

impl Default for GripperParams {
    fn default() -> Self {
        ExecutorParams::default().gripper
    }
}

impl Default for ExecutorParams {
    fn default() -> Self {
        let t = TaskConfig::default();
        let c = &t.executor;
        let r = &t.release;
        ExecutorParams {
            thread_priority: 0,
            action_name: "/handover/execute".into(),
            auto_start: t.auto_start,
            control_period: c.dt,
            carry_pose: t.carry_pose.to_vec(),
            object_mass: r.payload.mass,
            receiver_timeout: t.receiver_timeout,
            pull_timeout: t.pull_timeout,
            speed: SpeedParams {
                near: c.speed.speed_near,
                far: c.speed.speed_far,
                separation_near: c.speed.separation_near,
                separation_far: c.speed.separation_far,
                receiver_radius: c.speed.receiver_radius,
                change_rate: c.speed_change_rate,
                max_acceleration: c.max_hand_acceleration,
            },
            velocity_margin: c.velocity_margin,
            workspace_min: c.workspace_min.as_slice().to_vec(),
            workspace_max: c.workspace_max.as_slice().to_vec(),
            max_time_scale: c.max_time_scale,
            keep_upright: c.upright,
            arm_weights: c.ik.weights[3..].to_vec(),
            base_weights: c.ik.weights[..3].to_vec(),
            joint_state_timeout: t.joint_state_timeout,
            context_timeout: t.context_timeout,
            wrench_timeout: t.wrench_timeout,
            goal_tolerance: t.goal_tolerance,
            goal_time_tolerance: t.goal_time_tolerance,
            monitor_rate_hz: 20.0,
            urdf_file: String::new(),
            use_robot_description: false,
            command_mode: "stream".into(),
            horizon: t.horizon,
            stop_time: t.stop_time,
            max_tracking_error: t.max_tracking_error,
            command_interface: "topic".into(),
            service_mapping: "enhanced".into(),
            plan_source: "handover_policy".into(),
            release: ReleaseParams {
                detector: "pull".into(),
                drift: r.drift,
                noise_factor: r.noise_factor,
                clip: r.clip,
                threshold: r.threshold,
                baseline_window: r.baseline_window,
                adapt_below: r.adapt_below,
                sensor_noise: r.payload.noise,
                mass_std: r.payload.mass_std,
                bias_std: r.payload.bias_std,
                memory: r.payload.memory,
                confirm_time: t.release_confirm_time,
                timeout: t.release_timeout,
            },
            gripper: GripperParams {
                open: t.gripper_open,
                open_time: t.gripper_open_time,
                holding_max: t.gripper_holding_max,
            },
            base: BaseParams {
                footprint_radius: t.clearance.footprint_radius,
                margin: t.clearance.margin,
                // the node has a laser: a base move needs its scan (the library's
                // simulations without one use TaskConfig's 0)
                scan_timeout: 0.5,
                scan_beams: crate::perception::laser::HSR_LASER_BEAMS as i64,
            },
            arm: ArmParams {
                margin: t.arm.margin,
                self_margin: t.arm.self_margin,
                receiver_exempt: t.arm.receiver_exempt,
                scene_file: String::new(),
            },
        }
    }
}

/// Why parameters are not valid: which one and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter {name}: {reason}")]
pub struct ParamError {
    pub name: String,
    pub reason: String,
}

fn bad(name: &str, reason: impl Into<String>) -> ParamError {
    ParamError {
        name: name.to_string(),
        reason: reason.into(),
    }
}

/// Why the executor's params file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ParamsFileError {
    #[error("cannot read {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: {source}")]
    Yaml {
        path: String,
        source: serde_yaml::Error,
    },
    #[error("{path} has no `{node}: ros__parameters:` section")]
    Section { path: String, node: String },
    #[error("{path}: {source}")]
    Invalid { path: String, source: ParamError },
}

impl ExecutorParams {
    /// The `node: ros__parameters:` section of a ROS 2 params file (a file the node reads;
    /// wildcards and `-p` overrides are the node's business).
    pub fn from_params_file(path: &Path, node: &str) -> Result<ExecutorParams, ParamsFileError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ParamsFileError::Read {
            path: p.clone(),
            source,
        })?;
        let doc: serde_yaml::Value =
            serde_yaml::from_str(&text).map_err(|source| ParamsFileError::Yaml {
                path: p.clone(),
                source,
            })?;
        let section = doc
            .get(node)
            .or_else(|| doc.get(format!("/{node}")))
            .and_then(|s| s.get("ros__parameters"))
            .cloned()
            .ok_or_else(|| ParamsFileError::Section {
                path: p.clone(),
                node: node.to_string(),
            })?;
        let params: ExecutorParams =
            serde_yaml::from_value(section).map_err(|source| ParamsFileError::Yaml {
                path: p.clone(),
                source,
            })?;
        params
            .task_config()
            .map_err(|source| ParamsFileError::Invalid { path: p, source })?;
        Ok(params)
    }

    /// The validated hand-over configuration.
    pub fn task_config(&self) -> Result<TaskConfig, ParamError> {
        let v3 = |name: &str, v: &[f64]| -> Result<Vector3<f64>, ParamError> {
            if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
                return Err(bad(name, "must be 3 finite numbers"));
            }
            Ok(Vector3::new(v[0], v[1], v[2]))
        };
        if self.arm_weights.len() != 5 || self.arm_weights.iter().any(|w| !(*w > 0.0)) {
            return Err(bad("arm_weights", "needs 5 positive numbers"));
        }
        if self.base_weights.len() != 3 || self.base_weights.iter().any(|w| !(*w > 0.0)) {
            return Err(bad("base_weights", "needs 3 positive numbers"));
        }
        let carry: [f64; 5] = self
            .carry_pose
            .as_slice()
            .try_into()
            .ok()
            .filter(|c: &[f64; 5]| c.iter().all(|v| v.is_finite()))
            .ok_or_else(|| bad("carry_pose", "needs 5 finite joint positions"))?;
        let positive = [
            ("control_period", self.control_period),
            ("speed.change_rate", self.speed.change_rate),
            ("speed.max_acceleration", self.speed.max_acceleration),
            ("velocity_margin", self.velocity_margin),
            ("joint_state_timeout", self.joint_state_timeout),
            ("wrench_timeout", self.wrench_timeout),
            ("receiver_timeout", self.receiver_timeout),
            ("pull_timeout", self.pull_timeout),
            ("goal_tolerance", self.goal_tolerance),
            ("goal_time_tolerance", self.goal_time_tolerance),
            ("monitor_rate_hz", self.monitor_rate_hz),
            ("horizon", self.horizon),
            ("stop_time", self.stop_time),
            ("max_tracking_error", self.max_tracking_error),
            ("gripper.open_time", self.gripper.open_time),
            ("release.confirm_time", self.release.confirm_time),
            ("release.timeout", self.release.timeout),
        ];
        for (n, v) in positive {
            if !(v > 0.0 && v.is_finite()) {
                return Err(bad(n, format!("must be positive, got {v}")));
            }
        }
        if !(self.velocity_margin <= 1.0) {
            return Err(bad("velocity_margin", "must be at most 1"));
        }
        if !(self.context_timeout >= 0.0 && self.context_timeout.is_finite()) {
            return Err(bad("context_timeout", "must be >= 0 (0 = off)"));
        }
        if !(self.object_mass >= 0.0 && self.object_mass.is_finite()) {
            return Err(bad("object_mass", "must be >= 0 kg"));
        }
        if !(self.gripper.open.is_finite() && self.gripper.holding_max < self.gripper.open) {
            return Err(bad("gripper", "need holding_max < open"));
        }
        let mode = match self.command_mode.as_str() {
            "trajectory" => CommandMode::Trajectory,
            "stream" => CommandMode::Stream,
            other => {
                return Err(bad(
                    "command_mode",
                    format!("must be \"trajectory\" or \"stream\", got {other:?}"),
                ))
            }
        };
        if mode == CommandMode::Stream && self.horizon < 2.0 / self.monitor_rate_hz {
            return Err(bad(
                "horizon",
                format!(
                    "{} s must cover at least two re-send periods (2 / monitor_rate_hz = {} s)",
                    self.horizon,
                    2.0 / self.monitor_rate_hz
                ),
            ));
        }
        match self.command_interface.as_str() {
            "topic" | "action" => {}
            other => {
                return Err(bad(
                    "command_interface",
                    format!("must be \"topic\" or \"action\", got {other:?}"),
                ))
            }
        }
        match self.service_mapping.as_str() {
            "enhanced" | "cyclone" | "basic" => {}
            other => {
                return Err(bad(
                    "service_mapping",
                    format!("must be \"enhanced\", \"cyclone\" or \"basic\", got {other:?}"),
                ))
            }
        }
        if self.action_name.trim().is_empty() {
            return Err(bad("action_name", "must not be empty"));
        }
        let mut weights = [0.0; 8];
        weights[..3].copy_from_slice(&self.base_weights);
        weights[3..].copy_from_slice(&self.arm_weights);
        let d = ExecutorConfig::default();
        let executor = ExecutorConfig {
            dt: self.control_period,
            speed: SpeedSeparation {
                speed_near: self.speed.near,
                speed_far: self.speed.far,
                separation_near: self.speed.separation_near,
                separation_far: self.speed.separation_far,
                receiver_radius: self.speed.receiver_radius,
            },
            velocity_margin: self.velocity_margin,
            speed_change_rate: self.speed.change_rate,
            max_hand_acceleration: self.speed.max_acceleration,
            workspace_min: v3("workspace_min", &self.workspace_min)?,
            workspace_max: v3("workspace_max", &self.workspace_max)?,
            max_time_scale: self.max_time_scale,
            upright: self.keep_upright,
            ik: crate::motion::kinematics::IkOptions {
                weights,
                ..d.ik.clone()
            },
            ..d
        };
        executor
            .validate()
            .map_err(|e| bad("speed/limits", e.to_string()))?;
        let r = &self.release;
        let release = PullSettings {
            drift: r.drift,
            noise_factor: r.noise_factor,
            clip: r.clip,
            threshold: r.threshold,
            baseline_window: r.baseline_window,
            adapt_below: r.adapt_below,
            payload: PayloadSettings {
                mass: self.object_mass,
                mass_std: r.mass_std,
                bias_std: r.bias_std,
                noise: r.sensor_noise,
                memory: r.memory,
            },
        };
        release.validate().map_err(|e| bad("release", e))?;
        let detector = r.detector.parse().map_err(|e| bad("release.detector", e))?;
        let clearance = crate::motion::base_clearance::ClearanceConfig {
            footprint_radius: self.base.footprint_radius,
            margin: self.base.margin,
            scan_timeout: self.base.scan_timeout,
        };
        clearance.validate().map_err(|e| bad("base", e))?;
        if self.base.scan_beams < 0 {
            return Err(bad("base.scan_beams", "must be >= 0 (0 = any)"));
        }
        let arm = crate::motion::collision::ArmConfig {
            margin: self.arm.margin,
            self_margin: self.arm.self_margin,
            receiver_exempt: self.arm.receiver_exempt,
        };
        arm.validate().map_err(|e| bad("arm", e))?;
        let scene = if self.arm.scene_file.is_empty() {
            Vec::new()
        } else {
            crate::motion::scene::Scene::load(Path::new(&self.arm.scene_file))
                .map_err(|e| bad("arm.scene_file", e))?
                .known()
        };
        Ok(TaskConfig {
            executor,
            clearance,
            arm,
            scene,
            mode,
            horizon: self.horizon,
            start_delay: TaskConfig::default().start_delay,
            carry_pose: carry,
            joint_state_timeout: self.joint_state_timeout,
            context_timeout: self.context_timeout,
            wrench_timeout: self.wrench_timeout,
            receiver_timeout: self.receiver_timeout,
            pull_timeout: self.pull_timeout,
            goal_tolerance: self.goal_tolerance,
            goal_time_tolerance: self.goal_time_tolerance,
            stop_time: self.stop_time,
            max_tracking_error: self.max_tracking_error,
            release,
            detector,
            gripper_open: self.gripper.open,
            gripper_open_time: self.gripper.open_time,
            gripper_holding_max: self.gripper.holding_max,
            release_confirm_time: r.confirm_time,
            release_timeout: r.timeout,
            auto_start: self.auto_start,
        })
    }

    /// The settings a rehearsed plan depends on (what training must have used for the
    /// shipped policy to predict the executor): as YAML for the policy's provenance.
    pub fn planning_settings(&self) -> serde_yaml::Value {
        let v = serde_json::json!({
            "control_period": self.control_period,
            "carry_pose": self.carry_pose,
            "speed": self.speed,
            "velocity_margin": self.velocity_margin,
            "workspace_min": self.workspace_min,
            "workspace_max": self.workspace_max,
            "max_time_scale": self.max_time_scale,
            "keep_upright": self.keep_upright,
            "arm_weights": self.arm_weights,
            "base_weights": self.base_weights,
        });
        serde_yaml::to_value(v).unwrap_or(serde_yaml::Value::Null)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What ships is what the documentation recommends near people: the rolling horizon,
    /// with which a dead executor stops the arm within 0.5 s (trajectory mode: 6.3 s).
    #[test]
    fn the_shipped_command_mode_is_stream() {
        let file =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("params/dmp_executor.yaml");
        let shipped = ExecutorParams::from_params_file(&file, "dmp_executor").unwrap();
        assert_eq!(shipped.task_config().unwrap().mode, CommandMode::Stream);
        assert_eq!(TaskConfig::default().mode, CommandMode::Stream);
    }

    #[test]
    fn defaults_are_the_task_defaults_and_bad_values_are_named() {
        let p = ExecutorParams::default();
        // but one: the node has a laser, a library simulation need not
        let mut with_laser = TaskConfig::default();
        with_laser.clearance.scan_timeout = 0.5;
        assert_eq!(p.task_config().unwrap(), with_laser);
        for (edit, name) in [
            (
                Box::new(|p: &mut ExecutorParams| p.control_period = -1.0)
                    as Box<dyn Fn(&mut ExecutorParams)>,
                "control_period",
            ),
            (
                Box::new(|p: &mut ExecutorParams| p.base.margin = f64::NAN),
                "base",
            ),
            (
                Box::new(|p: &mut ExecutorParams| p.base.scan_beams = -1),
                "base.scan_beams",
            ),
            (
                Box::new(|p: &mut ExecutorParams| p.command_mode = "fast".into()),
                "command_mode",
            ),
            (
                Box::new(|p: &mut ExecutorParams| p.carry_pose.pop().map(|_| ()).unwrap_or(())),
                "carry_pose",
            ),
            (
                Box::new(|p: &mut ExecutorParams| p.speed.near = 1.0),
                "speed/limits",
            ),
            (
                Box::new(|p: &mut ExecutorParams| p.release.clip = 0.1),
                "release",
            ),
            (
                Box::new(|p: &mut ExecutorParams| p.velocity_margin = f64::NAN),
                "velocity_margin",
            ),
            (
                Box::new(|p: &mut ExecutorParams| p.arm.margin = -0.01),
                "arm",
            ),
            (
                Box::new(|p: &mut ExecutorParams| {
                    p.arm.scene_file = "/nonexistent/scene.yaml".into()
                }),
                "arm.scene_file",
            ),
        ] {
            let mut q = ExecutorParams::default();
            edit(&mut q);
            assert_eq!(q.task_config().unwrap_err().name, name);
        }
    }

    #[test]
    fn a_scene_file_gives_the_arm_its_furniture_known_from_the_start() {
        let dir = std::env::temp_dir().join(format!("hsr_scene_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("scene.yaml");
        std::fs::write(
            &file,
            "obstacles:\n  - {name: table, box: {center: [1.0, 0.0], size: [0.4, 1.2], z: [0.7, 0.74]}}\n  - {name: chair, cylinder: {center: [0.6, 0.3], radius: 0.2, z: [0, 0.45]}, after_base_moved: 0.1}\n",
        )
        .unwrap();
        let mut p = ExecutorParams::default();
        p.arm.scene_file = file.display().to_string();
        let cfg = p.task_config().unwrap();
        let names: Vec<&str> = cfg.scene.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(names, ["table"]);
        std::fs::write(&file, "obstacles: [{name: x, sphere: {}}]").unwrap();
        let e = p.task_config().unwrap_err();
        assert_eq!(e.name, "arm.scene_file");
        assert!(e.reason.contains("scene.yaml"), "{}", e.reason);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_shipped_params_file_is_read() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("params/dmp_executor.yaml");
        let p = ExecutorParams::from_params_file(&path, "dmp_executor").unwrap();
        assert_eq!(
            p,
            ExecutorParams::default(),
            "params/dmp_executor.yaml shows the defaults"
        );
        assert!(matches!(
            ExecutorParams::from_params_file(&path, "fake_hsr"),
            Err(ParamsFileError::Section { .. })
        ));
    }
}
