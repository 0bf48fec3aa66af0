//! Recording topics to, and playing them from, rosbag2 MCAP bags over DDS.

use std::{
    path::Path,
    pin::pin,
    sync::{Arc, Mutex},
};

use futures::StreamExt;
use hsr_handover::io::bag::{cdr_decode, BagReader, BagWriter, QosProfileDesc};
use hsr_handover_msgs::RosMessage;
use serde::{de::DeserializeOwned, Serialize};

use crate::{
    dispatch_msg_type,
    ros::{RosNode, SessionError},
    topics::QosKind,
};

/// Errors of the bag tools.
#[derive(Debug, thiserror::Error)]
pub enum BagToolError {
    #[error(transparent)]
    Bag(#[from] hsr_handover::io::bag::BagError),
    #[error(transparent)]
    Session(#[from] SessionError),
    #[error("topic {topic}: type {type_name} is not one the suite knows")]
    UnknownType { topic: String, type_name: String },
}

/// Records topics into a bag while running; `finish` closes it.
pub struct Recorder {
    writer: Arc<Mutex<Option<BagWriter>>>,
    tasks: Vec<tokio::task::JoinHandle<()>>,
    topics: std::collections::BTreeSet<String>,
}

fn now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

fn record_topic<T>(
    node: &mut RosNode,
    topic: &str,
    kind: QosKind,
    writer: &Arc<Mutex<Option<BagWriter>>>,
) -> Result<tokio::task::JoinHandle<()>, BagToolError>
where
    T: RosMessage + Serialize + DeserializeOwned + Send + Sync + 'static,
{
    let sub = node.subscription::<T>(topic, kind.profile())?;
    let id = {
        let mut w = writer.lock().unwrap_or_else(|e| e.into_inner());
        match w.as_mut() {
            Some(w) => w.add_topic::<T>(&node.resolve(topic), &kind.desc())?,
            None => return Ok(tokio::spawn(async {})),
        }
    };
    let writer = writer.clone();
    let log = node.log.clone();
    let name = node.resolve(topic);
    Ok(tokio::spawn(async move {
        let mut stream = pin!(sub.async_stream());
        while let Some(m) = stream.next().await {
            match m {
                Ok((msg, _)) => {
                    let mut w = writer.lock().unwrap_or_else(|e| e.into_inner());
                    if let Some(w) = w.as_mut() {
                        if let Err(e) = w.write(id, now_ns(), &msg) {
                            log.error(format!("recording {name}: {e}"));
                        }
                    }
                }
                Err(e) => log.warn(format!(
                    "recording {name}: undecodable message skipped: {e}"
                )),
            }
        }
    }))
}

impl Recorder {
    /// Starts recording `topics` (`(name, type, qos)`) into a new bag directory `out`.
    pub fn start(
        node: &mut RosNode,
        out: &Path,
        topics: &[(&str, &str, QosKind)],
    ) -> Result<Recorder, BagToolError> {
        let writer = Arc::new(Mutex::new(Some(BagWriter::create(out)?)));
        let mut rec = Recorder {
            writer,
            tasks: Vec::new(),
            topics: Default::default(),
        };
        for (topic, ty, kind) in topics {
            rec.add(node, topic, ty, *kind)?;
        }
        Ok(rec)
    }

    /// Adds a topic while recording; `Ok(false)` if it is already recorded. Types the suite
    /// does not know are refused (the bag is unchanged).
    pub fn add(
        &mut self,
        node: &mut RosNode,
        topic: &str,
        ty: &str,
        kind: QosKind,
    ) -> Result<bool, BagToolError> {
        let resolved = node.resolve(topic);
        if self.topics.contains(&resolved) {
            return Ok(false);
        }
        let t = dispatch_msg_type!(
            ty,
            record_topic(node, topic, kind, &self.writer),
            Err(BagToolError::UnknownType {
                topic: topic.to_string(),
                type_name: ty.to_string()
            })
        )?;
        self.tasks.push(t);
        self.topics.insert(resolved);
        Ok(true)
    }

    /// Adds every discovered topic of a type the suite knows (`--all`). Topics not in the
    /// suite's table are subscribed and recorded with the QoS their publisher offers (from
    /// DDS discovery); if none is announced, best-effort (which matches any publisher) and
    /// recorded as rclcpp's default (reliable, volatile, keep-last 10). Returns the topics
    /// added.
    pub fn add_discovered(&mut self, node: &mut RosNode) -> Vec<String> {
        let mut added = vec![];
        for d in node.discovered_topics_qos() {
            let (topic, ty) = (d.name.clone(), d.type_name.clone());
            if self.topics.contains(&topic) || !is_known_type(&ty) {
                continue;
            }
            let kind = crate::topics::SUITE_TOPICS
                .iter()
                .find(|(t, tt, _)| *t == topic && *tt == ty)
                .map(|(_, _, k)| *k)
                .unwrap_or_else(|| QosKind::offered(&d));
            match self.add(node, &topic, &ty, kind) {
                Ok(true) => added.push(topic),
                Ok(false) => {}
                Err(e) => node.log.warn(format!("not recording {topic}: {e}")),
            }
        }
        added
    }

    /// The topics being recorded.
    pub fn topics(&self) -> Vec<String> {
        self.topics.iter().cloned().collect()
    }

    /// Stops recording and writes `metadata.yaml`.
    pub fn finish(self) -> Result<(), BagToolError> {
        for t in &self.tasks {
            t.abort();
        }
        let w = self.writer.lock().unwrap_or_else(|e| e.into_inner()).take();
        if let Some(w) = w {
            w.finish()?;
        }
        Ok(())
    }
}

// `dispatch_msg_type!` calls `known::<T>()` for the types it knows.
#[allow(clippy::extra_unused_type_parameters)]
fn known<T>() -> bool {
    true
}

/// Whether the suite has a message type of this name (`pkg/msg/Type`).
pub fn is_known_type(ty: &str) -> bool {
    dispatch_msg_type!(ty, known(), false)
}

/// A publisher that decodes CDR bytes of one topic and publishes them.
type RawPublish = Box<dyn Fn(&[u8]) -> Result<(), String> + Send>;

fn raw_publisher<T>(
    node: &mut RosNode,
    topic: &str,
    kind: QosKind,
) -> Result<RawPublish, BagToolError>
where
    T: RosMessage + Serialize + DeserializeOwned + Send + Sync + 'static,
{
    let p = node.publisher::<T>(topic, kind.profile())?;
    Ok(Box::new(move |data: &[u8]| {
        let msg: T = cdr_decode(data).map_err(|e| e.to_string())?;
        p.publish(msg).map_err(|e| e.to_string())
    }))
}

/// Options of a replay.
#[derive(Debug, Clone)]
pub struct PlayOptions {
    /// Playback speed factor (1 = recorded timing).
    pub rate: f64,
    /// Only these topics (empty = all).
    pub topics: Vec<String>,
    /// Print a progress line to stderr every this many seconds of bag time (0 = never).
    pub progress_every: f64,
    /// Publish the bag's time on `/clock` (`rosgraph_msgs/msg/Clock`, ClockQoS) at this rate
    /// (Hz), as `ros2 bag play --clock` does, for nodes with `use_sim_time`.
    pub clock_hz: Option<f64>,
    /// The wall instant at which the bag's start is played (so that another clock source
    /// can follow the same mapping from wall to bag time); `None` = 0.5 s after the
    /// publishers are created, to let subscribers match them.
    pub start_at: Option<std::time::Instant>,
}

impl Default for PlayOptions {
    fn default() -> Self {
        PlayOptions {
            rate: 1.0,
            topics: vec![],
            progress_every: 0.0,
            clock_hz: None,
            start_at: None,
        }
    }
}

/// What a replay did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlayStats {
    /// Messages published.
    pub messages: usize,
    /// Bag time covered (s).
    pub bag_seconds: f64,
    /// Wall time from the first to the last message (s).
    pub wall_seconds: f64,
}

impl PlayStats {
    /// Achieved speed in multiples of real time.
    pub fn speed(&self) -> f64 {
        if self.wall_seconds > 0.0 {
            self.bag_seconds / self.wall_seconds
        } else {
            f64::INFINITY
        }
    }
}

/// `/clock` (`rosgraph_msgs/msg/Clock`, ClockQoS) carrying a bag's time, as `ros2 bag play
/// --clock` publishes it: the bag's start `start_ns` at the wall instant `start_at` (held
/// until then), then advancing `rate` times as fast as wall time, `hz` messages per wall
/// second, until dropped.
pub struct BagClock(tokio::task::JoinHandle<()>);

impl BagClock {
    pub fn start(
        node: &mut RosNode,
        start_ns: u64,
        start_at: std::time::Instant,
        rate: f64,
        hz: f64,
    ) -> Result<BagClock, BagToolError> {
        let publisher = node.publisher::<hsr_handover_msgs::rosgraph_msgs::Clock>(
            "/clock",
            crate::ros::qos::clock(),
        )?;
        let mut tick = tokio::time::interval(std::time::Duration::from_secs_f64(1.0 / hz));
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        Ok(BagClock(tokio::spawn(async move {
            loop {
                tick.tick().await;
                let wall = std::time::Instant::now()
                    .saturating_duration_since(start_at)
                    .as_secs_f64();
                let ns = start_ns as f64 + wall * rate * 1e9;
                let _ = publisher.publish(hsr_handover_msgs::rosgraph_msgs::Clock {
                    clock: hsr_handover_msgs::builtin_interfaces::Time::from_nanos(ns as i64),
                });
            }
        })))
    }
}

impl Drop for BagClock {
    fn drop(&mut self) {
        self.0.abort();
    }
}

/// Replays a bag with its recorded timing and QoS. Returns the number of messages published.
pub async fn play(
    node: &mut RosNode,
    bag: &Path,
    opts: &PlayOptions,
) -> Result<usize, BagToolError> {
    Ok(play_stats(node, bag, opts).await?.messages)
}

/// [`play`], with timing statistics.
pub async fn play_stats(
    node: &mut RosNode,
    bag: &Path,
    opts: &PlayOptions,
) -> Result<PlayStats, BagToolError> {
    play_opened(node, &BagReader::open(bag)?, opts).await
}

/// [`play_stats`] of a bag already opened (and so already checked) by the caller.
pub async fn play_opened(
    node: &mut RosNode,
    reader: &BagReader,
    opts: &PlayOptions,
) -> Result<PlayStats, BagToolError> {
    let mut pubs = std::collections::HashMap::new();
    for t in reader.topics() {
        if !opts.topics.is_empty() && !opts.topics.contains(&t.name) {
            continue;
        }
        let desc = QosProfileDesc::from_rosbag2_yaml(&t.offered_qos_profiles)
            .ok()
            .and_then(|v| v.into_iter().next())
            .unwrap_or(QosProfileDesc {
                reliable: true,
                transient_local: false,
                depth: 10,
            });
        let kind = QosKind::from_desc(&desc);
        let p = dispatch_msg_type!(
            t.type_name.as_str(),
            raw_publisher(node, &t.name, kind),
            Err(BagToolError::UnknownType {
                topic: t.name.clone(),
                type_name: t.type_name.clone()
            })
        )?;
        pubs.insert(t.name.clone(), p);
    }
    let start_bag = reader.start_time_ns();
    // Give subscribers a moment to match the new writers (the clock already runs: nodes
    // on simulated time see the bag's start).
    let start_wall = opts
        .start_at
        .unwrap_or_else(|| std::time::Instant::now() + std::time::Duration::from_millis(500));
    let rate = opts.rate.max(1e-6);
    let _clock = match opts.clock_hz {
        Some(hz) if hz.is_finite() && hz > 0.0 => {
            Some(BagClock::start(node, start_bag, start_wall, rate, hz)?)
        }
        _ => None,
    };
    tokio::time::sleep_until(start_wall.into()).await;
    let mut count = 0;
    let mut last_bag_t = 0.0;
    let mut next_progress = opts.progress_every;
    let total = reader.duration().as_secs_f64();
    for m in reader.messages() {
        let m = m?;
        let Some(p) = pubs.get(&m.topic) else {
            continue;
        };
        let bag_t = (m.log_time_ns.saturating_sub(start_bag)) as f64 * 1e-9;
        let due = start_wall + std::time::Duration::from_secs_f64(bag_t / rate);
        tokio::time::sleep_until(due.into()).await;
        if let Err(e) = p(&m.data) {
            node.log.warn(format!(
                "{}: message at {:.3} s not published: {e}",
                m.topic, bag_t
            ));
        } else {
            count += 1;
        }
        last_bag_t = bag_t;
        if opts.progress_every > 0.0 && bag_t >= next_progress {
            eprintln!(
                "[bag play] {bag_t:6.1} / {total:.1} s  ({count} messages, {:.0} %)",
                100.0 * bag_t / total.max(1e-9)
            );
            while next_progress <= bag_t {
                next_progress += opts.progress_every;
            }
        }
    }
    Ok(PlayStats {
        messages: count,
        bag_seconds: last_bag_t,
        wall_seconds: start_wall.elapsed().as_secs_f64(),
    })
}
