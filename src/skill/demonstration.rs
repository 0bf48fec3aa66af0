//! From a recorded human demonstration (a rosbag2 PoseStamped topic) to a DMP.
//!
//! Pipeline: read the object's poses → remove duplicated / non-monotonic mocap samples →
//! resample to a fixed period → zero-phase low-pass → pick the segment (explicit, or
//! automatically "from rest to transfer", ending when the receiver's grip force rises if a
//! wrench topic is given) → express it in a robot-like frame (start at the origin, the
//! main horizontal direction along +x, z up: the DMP is translation-invariant and the
//! executor sets start and goal) → learn the shape weights → report the metrics.

use std::path::Path;

use nalgebra::{UnitQuaternion, Vector3};

use crate::{
    io::bag::BagReader,
    io::plot::{Figure, Panel, PlotError, Series},
    skill::dmp::{
        metrics::{self, SalParams},
        preprocess::{self, PreprocessOptions, SegmentParams},
        CartesianDmp, Demonstration, DmpError, DmpParams, LearnOptions,
    },
};
use hsr_handover_msgs::geometry_msgs::{PoseStamped, WrenchStamped};

/// What went wrong while learning from a bag.
#[derive(Debug, thiserror::Error)]
pub enum DemoLearnError {
    #[error(transparent)]
    Bag(#[from] crate::io::bag::BagError),
    #[error(transparent)]
    Dmp(#[from] DmpError),
    #[error("topic {0} has no messages")]
    Empty(String),
}

/// Options of [`learn_from_bag`].
#[derive(Debug, Clone)]
pub struct DemoLearnOptions {
    pub topic: String,
    /// Segment in seconds since the bag start; `None` = automatic.
    pub segment: Option<(f64, f64)>,
    /// Wrench topic whose force rise ends the automatic segment (used only if present).
    pub force_topic: Option<String>,
    pub num_basis: usize,
    pub cutoff_hz: f64,
    pub period: f64,
    /// Rotate about z so the demonstration's start→end runs along +x.
    pub align_x: bool,
}

impl Default for DemoLearnOptions {
    fn default() -> Self {
        DemoLearnOptions {
            topic: "/mocap/baton".into(),
            segment: None,
            force_topic: Some("/wrench/taker".into()),
            num_basis: 50,
            cutoff_hz: 6.0,
            period: 0.01,
            align_x: true,
        }
    }
}

/// The learned DMP with the demonstration it reproduces and how well.
#[derive(Debug, Clone)]
pub struct LearnedDemo {
    pub dmp: CartesianDmp,
    /// The preprocessed demonstration in the DMP's frame.
    pub demo: Demonstration,
    /// Segment used (s since the bag start).
    pub segment: (f64, f64),
    pub automatic_segment: bool,
    pub rmse: f64,
    pub max_error: f64,
    pub dlj_demo: f64,
    pub dlj_reproduction: f64,
    /// Spectral arc length of the speed profiles (closer to 0 = smoother).
    pub sal_demo: f64,
    pub sal_reproduction: f64,
    /// The raw samples of the segment (time from the segment start, DMP frame), for plots.
    pub raw: Vec<(f64, Vector3<f64>)>,
    /// The DMP's reproduction at the demonstration's period.
    pub reproduction: crate::skill::dmp::Trajectory,
}

/// Learns a DMP from a PoseStamped topic of a bag.
pub fn learn_from_bag(bag: &Path, opts: &DemoLearnOptions) -> Result<LearnedDemo, DemoLearnError> {
    learn_from_reader(&BagReader::open(bag)?, opts)
}

/// [`learn_from_bag`] on an opened bag.
pub fn learn_from_reader(
    reader: &BagReader,
    opts: &DemoLearnOptions,
) -> Result<LearnedDemo, DemoLearnError> {
    let t0 = reader.start_time_ns();
    let poses = reader.read_topic::<PoseStamped>(&opts.topic)?;
    if poses.is_empty() {
        return Err(DemoLearnError::Empty(opts.topic.clone()));
    }
    // Header stamps are the capture times; fall back to log times if they are all zero.
    let t: Vec<f64> = poses
        .iter()
        .map(|(log, m)| {
            let s = m.header.stamp.to_nanos();
            (if s > 0 { s as u64 } else { *log }).saturating_sub(t0) as f64 * 1e-9
        })
        .collect();
    let p: Vec<Vector3<f64>> = poses
        .iter()
        .map(|(_, m)| Vector3::new(m.pose.position.x, m.pose.position.y, m.pose.position.z))
        .collect();
    let q: Vec<UnitQuaternion<f64>> = poses
        .iter()
        .map(|(_, m)| {
            let o = &m.pose.orientation;
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(o.w, o.x, o.y, o.z))
        })
        .collect();

    // Whole-recording preprocessing first (the filter needs context around the segment).
    let full = preprocess::prepare_demonstration(
        &t,
        &p,
        &q,
        &PreprocessOptions {
            segment: None,
            period: opts.period,
            cutoff_hz: Some(opts.cutoff_hz),
            rebase_time: false,
        },
    )?;
    let (segment, automatic) = match opts.segment {
        Some(s) => (s, false),
        None => {
            let speed: Vec<f64> = full
                .vel
                .as_ref()
                .map(|v| v.iter().map(|x| x.norm()).collect())
                .unwrap_or_default();
            let force = match &opts.force_topic {
                Some(ft) if reader.topic(ft).is_ok() => {
                    let w = reader.read_topic::<WrenchStamped>(ft)?;
                    let ft_t: Vec<f64> = w
                        .iter()
                        .map(|(log, _)| log.saturating_sub(t0) as f64 * 1e-9)
                        .collect();
                    let ft_v: Vec<f64> = w
                        .iter()
                        .map(|(_, m)| {
                            (m.wrench.force.x.powi(2)
                                + m.wrench.force.y.powi(2)
                                + m.wrench.force.z.powi(2))
                            .sqrt()
                        })
                        .collect();
                    Some((ft_t, ft_v))
                }
                _ => None,
            };
            let seg = preprocess::find_transfer_segment(
                &full.t,
                &speed,
                force.as_ref().map(|(a, b)| (a.as_slice(), b.as_slice())),
                &SegmentParams::default(),
            )?;
            ((seg.start, seg.end), true)
        }
    };
    let mut demo = preprocess::prepare_demonstration(
        &t,
        &p,
        &q,
        &PreprocessOptions {
            segment: Some(segment),
            period: opts.period,
            cutoff_hz: Some(opts.cutoff_hz),
            rebase_time: true,
        },
    )?;
    // Into a robot-like frame: start at the origin, horizontal start→end along +x.
    let origin = demo.pos[0];
    let d = demo.pos[demo.pos.len() - 1] - origin;
    let yaw = if opts.align_x && d.x.hypot(d.y) > 1e-6 {
        -d.y.atan2(d.x)
    } else {
        0.0
    };
    let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
    for v in demo.pos.iter_mut() {
        *v = r * (*v - origin);
    }
    for v in demo
        .vel
        .iter_mut()
        .flatten()
        .chain(demo.acc.iter_mut().flatten())
    {
        *v = r * *v;
    }
    if let Some(rot) = demo.rot.as_mut() {
        for x in rot.iter_mut() {
            *x = r * *x;
        }
    }
    for v in demo
        .ang_vel
        .iter_mut()
        .flatten()
        .chain(demo.ang_acc.iter_mut().flatten())
    {
        *v = r * *v;
    }
    let t_first = segment.0.max(t.first().copied().unwrap_or(0.0));
    let raw = t
        .iter()
        .zip(&p)
        .filter(|(ti, _)| **ti >= segment.0 && **ti <= segment.1)
        .map(|(ti, pi)| (ti - t_first, r * (pi - origin)))
        .collect();
    let params = DmpParams::with_num_basis(opts.num_basis);
    let dmp = CartesianDmp::learn(&params, &LearnOptions::default(), &demo)?;
    let dt = demo.t[1] - demo.t[0];
    let repro = dmp.position().rollout(dt)?;
    let n = repro.pos.len().min(demo.pos.len());
    let rmse = metrics::rmse(&repro.pos[..n], &demo.pos[..n])?;
    let max_error = metrics::max_error(&repro.pos[..n], &demo.pos[..n])?;
    let demo_vel = demo.vel.clone().unwrap_or_default();
    let dlj_demo = metrics::dlj(&demo.t, &demo_vel)?;
    let dlj_reproduction = metrics::dlj(&repro.t, &repro.vel)?;
    let speed = |v: &[Vector3<f64>]| v.iter().map(|x| x.norm()).collect::<Vec<_>>();
    let sal_demo = metrics::sal(&speed(&demo_vel), 1.0 / dt, &SalParams::default())?;
    let sal_reproduction = metrics::sal(&speed(&repro.vel), 1.0 / dt, &SalParams::default())?;
    Ok(LearnedDemo {
        dmp,
        demo,
        segment,
        automatic_segment: automatic,
        rmse,
        max_error,
        dlj_demo,
        dlj_reproduction,
        sal_demo,
        sal_reproduction,
        raw,
        reproduction: repro,
    })
}

impl LearnedDemo {
    /// Saves an SVG of demonstration vs. reproduction: x, y, z over time, top (x–y) and side
    /// (x–z) projections, and the speed profiles.
    pub fn save_plot(&self, path: &Path, title: &str) -> Result<(), PlotError> {
        let demo = &self.demo;
        let rep = &self.reproduction;
        let axis = |k: usize| {
            let name = ["x", "y", "z"][k];
            Panel::new(format!("{name} over time"), "t (s)", format!("{name} (m)"))
                .with(Series::faint(
                    "raw mocap",
                    self.raw.iter().map(|(t, p)| (*t, p[k])).collect(),
                ))
                .with(Series::line(
                    "demonstration (filtered)",
                    demo.t
                        .iter()
                        .zip(&demo.pos)
                        .map(|(t, p)| (*t, p[k]))
                        .collect(),
                ))
                .with(Series::line(
                    "DMP reproduction",
                    rep.t
                        .iter()
                        .zip(&rep.pos)
                        .map(|(t, p)| (*t, p[k]))
                        .collect(),
                ))
        };
        let proj = |a: usize, b: usize, title: &str| {
            let n = ["x (m)", "y (m)", "z (m)"];
            Panel::new(title, n[a], n[b])
                .equal_axes()
                .with(Series::faint(
                    "raw mocap",
                    self.raw.iter().map(|(_, p)| (p[a], p[b])).collect(),
                ))
                .with(Series::line(
                    "demonstration (filtered)",
                    demo.pos.iter().map(|p| (p[a], p[b])).collect(),
                ))
                .with(Series::line(
                    "DMP reproduction",
                    rep.pos.iter().map(|p| (p[a], p[b])).collect(),
                ))
        };
        let demo_vel = demo.vel.clone().unwrap_or_default();
        let speed = Panel::new("speed", "t (s)", "|v| (m/s)")
            .with(Series::line(
                format!("demonstration (DLJ {:.2})", self.dlj_demo),
                demo.t
                    .iter()
                    .zip(&demo_vel)
                    .map(|(t, v)| (*t, v.norm()))
                    .collect(),
            ))
            .with(Series::line(
                format!("reproduction (DLJ {:.2})", self.dlj_reproduction),
                rep.t
                    .iter()
                    .zip(&rep.vel)
                    .map(|(t, v)| (*t, v.norm()))
                    .collect(),
            ));
        Figure::new(
            format!(
                "{title}: RMSE {:.2} mm, max {:.2} mm, {} basis functions",
                self.rmse * 1e3,
                self.max_error * 1e3,
                self.dmp.params().num_basis
            ),
            3,
        )
        .with(axis(0))
        .with(axis(1))
        .with(axis(2))
        .with(proj(0, 1, "top view"))
        .with(proj(0, 2, "side view"))
        .with(speed)
        .save_svg(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kth_baton_demonstration_is_reproduced_within_5_mm() {
        let bag = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../shared/bags/kth_handover_demo"
        ));
        assert!(
            bag.exists(),
            "the KTH demonstration bag must be at {}",
            bag.display()
        );
        let l = learn_from_bag(bag, &DemoLearnOptions::default()).unwrap();
        let (a, b) = l.segment;
        assert!(
            a > 1.0 && a < 3.0 && b > 2.5 && b < 4.0,
            "segment {a:.2}..{b:.2} s should cover grasp (~1.9 s) to transfer (~3.3 s)"
        );
        assert!(l.rmse < 0.005, "reproduction RMSE {:.2} mm", l.rmse * 1e3);
        assert!(l.dlj_reproduction.is_finite());
    }

    #[test]
    fn unknown_topic_and_non_pose_topic_are_clear_errors() {
        let bag = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../shared/bags/kth_handover_demo"
        ));
        for topic in ["/mocap/nothing_here", "/wrench/taker"] {
            let opts = DemoLearnOptions {
                topic: topic.into(),
                ..DemoLearnOptions::default()
            };
            let e = learn_from_bag(bag, &opts).unwrap_err().to_string();
            assert!(e.contains(topic), "{topic}: {e}");
        }
        let e = learn_from_bag(Path::new("/nonexistent/bag"), &DemoLearnOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("/nonexistent/bag"), "{e}");
    }
}
