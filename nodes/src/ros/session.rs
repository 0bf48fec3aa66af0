//! One ROS 2 node on its own DDS participant: domain, network scope, topics, logging.

use std::{collections::HashMap, net::Ipv4Addr};

use hsr_handover_msgs::{RosAction, RosMessage};
use ros2_client::{
    action::{ActionClient, ActionServer},
    dds::{Publisher, Subscription},
    ActionTypeName, Context, MessageTypeName, Name, Node, NodeName, NodeOptions, QosProfile,
    ServiceMapping,
};
use serde::{de::DeserializeOwned, Serialize};

use hsr_handover_msgs::rosgraph_msgs::Clock as ClockMsg;

use super::{
    args::RosArgs,
    clock::Clock,
    log::Logger,
    param_services::{self, NodeParams, ParamStore},
    params, realtime,
    security::{Decision, Security, SecurityError},
};

/// Where the node's DDS participant talks, and as whom.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DdsOptions {
    /// ROS_DOMAIN_ID.
    pub domain_id: u16,
    /// Only use the loopback interface (ROS_LOCALHOST_ONLY=1 /
    /// ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST). Tests and `handover demo` always set this.
    pub localhost_only: bool,
    /// ROS 2 security (`ROS_SECURITY_*`); `None`: off.
    pub security: Option<Security>,
}

/// Errors while bringing a node up.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    #[error("ROS_DOMAIN_ID={0:?} is not a domain id (0..=232)")]
    DomainId(String),
    #[error(transparent)]
    Security(#[from] SecurityError),
    #[error("cannot create the DDS participant on domain {domain}: {reason}")]
    Participant { domain: u16, reason: String },
    #[error("invalid node name {name:?}: {reason}")]
    NodeName { name: String, reason: String },
    #[error("invalid topic name {name:?}: {reason}")]
    TopicName { name: String, reason: String },
    #[error("cannot create {what} on {topic}: {reason}")]
    Create {
        what: &'static str,
        topic: String,
        reason: String,
    },
    #[error(transparent)]
    Params(#[from] params::ParamsError),
    #[error("invalid parameters for node {node}: {reason}")]
    Check { node: String, reason: String },
    #[error("cannot serve the parameters of {node}: {reason}")]
    ParamServices { node: String, reason: String },
}

impl DdsOptions {
    /// Reads `ROS_DOMAIN_ID` (default 0), `ROS_LOCALHOST_ONLY` (Humble),
    /// `ROS_AUTOMATIC_DISCOVERY_RANGE` (Jazzy) and the `ROS_SECURITY_*` variables
    /// ([`Security::from_env`]) from the environment, as rcl does.
    pub fn from_env() -> Result<DdsOptions, SessionError> {
        let domain_id = match std::env::var("ROS_DOMAIN_ID") {
            Ok(s) if !s.trim().is_empty() => match s.trim().parse::<u16>() {
                Ok(d) if d <= 232 => d,
                _ => return Err(SessionError::DomainId(s)),
            },
            _ => 0,
        };
        let localhost_only = std::env::var("ROS_LOCALHOST_ONLY").is_ok_and(|v| v.trim() == "1")
            || std::env::var("ROS_AUTOMATIC_DISCOVERY_RANGE")
                .is_ok_and(|v| v.trim().eq_ignore_ascii_case("LOCALHOST"));
        Ok(DdsOptions {
            domain_id,
            localhost_only,
            security: Security::from_env()?,
        })
    }

    /// A private loopback-only domain (tests, demo).
    pub fn loopback(domain_id: u16) -> DdsOptions {
        DdsOptions {
            domain_id,
            localhost_only: true,
            security: None,
        }
    }

    /// The same, secured with `security`.
    pub fn secured(self, security: Security) -> DdsOptions {
        DdsOptions {
            security: Some(security),
            ..self
        }
    }

    /// Creates the ros2-client context (one DDS participant) for a node with `--enclave`
    /// `enclave`, and the warning to log if security is on but this node runs without it.
    pub fn context(
        &self,
        enclave: Option<&str>,
    ) -> Result<(Context, Option<String>), SessionError> {
        let mut b = ros2_client::dds::rustdds::DomainParticipantBuilder::new(self.domain_id);
        if self.localhost_only {
            b = b.with_only_networks([Ipv4Addr::LOCALHOST]);
        }
        let mut warning = None;
        match self
            .security
            .as_ref()
            .map(|s| s.decide(enclave))
            .transpose()?
        {
            None => {}
            Some(Decision::Unsecured(w)) => warning = Some(w),
            Some(Decision::Enclave { dir, .. }) => {
                // sros2 writes unencrypted keys (and RustDDS reads no other kind)
                b = b.builtin_security(
                    ros2_client::dds::rustdds::DomainParticipantSecurityConfigFiles::with_ros_default_names(
                        dir,
                        String::new(),
                    ),
                );
            }
        }
        let err = |e: &dyn std::fmt::Display| SessionError::Participant {
            domain: self.domain_id,
            reason: e.to_string(),
        };
        let dp = b.build().map_err(|e| err(&e))?;
        let context = Context::from_domain_participant(dp).map_err(|e| err(&e))?;
        Ok((context, warning))
    }
}

/// A running ROS 2 node: its name, parameters, topics (remapped), and logger.
/// Dropping it stops its parameter services and leaves the ROS graph.
///
/// ros2-client's `Spinner` is not run: the suite serves the parameter services itself
/// ([`param_services`]), and the spinner's other work (graph events for `wait_for_service`,
/// a `/clock` reader typed `builtin_interfaces/msg/Time` that real `rosgraph_msgs/msg/Clock`
/// publishers never match) is not used.
pub struct RosNode {
    pub node: Node,
    pub log: Logger,
    args: RosArgs,
    name: String,
    namespace: String,
    topics: HashMap<String, ros2_client::dds::rustdds::Topic>,
    param_services: Option<tokio::task::JoinHandle<()>>,
    clock_task: Option<tokio::task::JoinHandle<()>>,
    clock: Clock,
    live: Box<dyn std::any::Any + Send + Sync>,
    _context: Context,
}

impl Drop for RosNode {
    fn drop(&mut self) {
        for h in [self.param_services.take(), self.clock_task.take()]
            .into_iter()
            .flatten()
        {
            h.abort();
        }
    }
}

impl RosNode {
    /// Creates the node `default_name` (or the `__node` remap), loads its typed config,
    /// checks it ([`NodeParams::check`], the same check every later set goes through) and
    /// serves its parameters. Must be called inside a tokio runtime.
    pub fn start<P: NodeParams>(
        default_name: &str,
        args: &RosArgs,
        dds: &DdsOptions,
    ) -> Result<(RosNode, P), SessionError> {
        let name = args
            .node_name
            .clone()
            .unwrap_or_else(|| default_name.to_string());
        let namespace = args.namespace.clone().unwrap_or_else(|| "/".to_string());
        let node_name = NodeName::new(&namespace, &name).map_err(|e| SessionError::NodeName {
            name: name.clone(),
            reason: e.to_string(),
        })?;
        let fq = node_name.fully_qualified_name();
        let (config, sim_time): (P, bool) = params::load_with_sim_time(args, &fq, &name)?;
        config.check().map_err(|reason| SessionError::Check {
            node: fq.clone(),
            reason,
        })?;
        let store = ParamStore::new(config.clone(), sim_time)?;
        // Before DDS starts its threads, so that they inherit it.
        let priority = config.thread_priority();
        realtime::check_priority(priority).map_err(|reason| SessionError::Check {
            node: fq.clone(),
            reason,
        })?;
        let realtime = (priority > 0).then(|| realtime::set_process_fifo(priority));

        let options = NodeOptions::new()
            .enable_rosout(true)
            .start_parameter_services(false);
        let (context, security_warning) = dds.context(args.enclave.as_deref())?;
        let mut node =
            context
                .new_node(node_name, options)
                .map_err(|e| SessionError::NodeName {
                    name: name.clone(),
                    reason: e.to_string(),
                })?;
        let log = Logger::new(&node, &fq, args.log_level.as_deref());
        if let Some(w) = security_warning {
            log.warn(&w);
        }
        match realtime {
            Some(Ok(threads)) => log.info(format!(
                "SCHED_FIFO priority {priority} on all {threads} threads of the process"
            )),
            Some(Err(e)) => log.warn(&e),
            None => {}
        }
        let (live_tx, live_rx) = tokio::sync::watch::channel(config.clone());
        let services = param_services::serve(
            &mut node,
            &context.get_parameter_events_topic(),
            &fq,
            store,
            live_tx,
            log.clone(),
        )
        .map_err(|reason| SessionError::ParamServices {
            node: fq.clone(),
            reason,
        })?;
        let mut ros = RosNode {
            node,
            log,
            args: args.clone(),
            name,
            namespace,
            topics: HashMap::new(),
            param_services: Some(services),
            clock_task: None,
            clock: Clock::system(),
            live: Box::new(live_rx),
            _context: context,
        };
        if sim_time {
            ros.follow_clock()?;
        }
        Ok((ros, config))
    }

    /// `use_sim_time`: the node's clock follows `/clock`.
    fn follow_clock(&mut self) -> Result<(), SessionError> {
        use futures::StreamExt;
        let sub = self.subscription::<ClockMsg>("/clock", super::qos::clock())?;
        let (tx, rx) = tokio::sync::watch::channel(None);
        let log = self.log.clone();
        self.clock = Clock::simulated(rx);
        self.clock_task = Some(tokio::spawn(async move {
            let mut stream = std::pin::pin!(sub.async_stream());
            while let Some(m) = stream.next().await {
                match m {
                    Ok((c, _)) => {
                        let _ = tx.send(Some(c.clock));
                    }
                    Err(e) => log.warn(format!("undecodable /clock ignored: {e}")),
                }
            }
        }));
        self.log.info(format!(
            "use_sim_time: following {}",
            self.resolve("/clock")
        ));
        Ok(())
    }

    /// The node's clock: the system clock, or `/clock` with `use_sim_time`.
    pub fn clock(&self) -> Clock {
        self.clock.clone()
    }

    /// The node's config as accepted parameter sets change it (see [`NodeParams::LIVE`]).
    /// `P` must be the type the node was started with.
    pub fn live_params<P: NodeParams>(&self) -> Option<tokio::sync::watch::Receiver<P>> {
        self.live
            .downcast_ref::<tokio::sync::watch::Receiver<P>>()
            .cloned()
    }

    /// Topics discovered on the domain so far, as ROS names and types
    /// (`("/joint_states", "sensor_msgs/msg/JointState")`); services and DDS-internal
    /// topics are left out.
    pub fn discovered_topics(&self) -> Vec<(String, String)> {
        self.discovered_topics_qos()
            .into_iter()
            .map(|t| (t.name, t.type_name))
            .collect()
    }

    /// [`RosNode::discovered_topics`] with the QoS their discovery data announces.
    pub fn discovered_topics_qos(&self) -> Vec<DiscoveredTopic> {
        use ros2_client::dds::rustdds::policy::{Durability, History, Reliability};
        self._context
            .discovered_topics_raw()
            .into_iter()
            .filter_map(|t| {
                let d = &t.topic_data;
                let (name, type_name) = ros_topic_of_dds(&d.name, &d.type_name)?;
                Some(DiscoveredTopic {
                    name,
                    type_name,
                    reliable: d
                        .reliability
                        .map(|r| matches!(r, Reliability::Reliable { .. })),
                    transient_local: d.durability.map(|x| !matches!(x, Durability::Volatile)),
                    depth: d.history.and_then(|h| match h {
                        History::KeepLast { depth } => usize::try_from(depth).ok(),
                        History::KeepAll => None,
                    }),
                })
            })
            .collect()
    }

    /// The fully resolved (remapped) name of a topic.
    pub fn resolve(&self, topic: &str) -> String {
        self.args.resolve_topic(&self.name, &self.namespace, topic)
    }

    fn topic<T: RosMessage>(
        &mut self,
        topic: &str,
        qos: &QosProfile,
    ) -> Result<ros2_client::dds::rustdds::Topic, SessionError> {
        let resolved = self.resolve(topic);
        if let Some(t) = self.topics.get(&resolved) {
            return Ok(t.clone());
        }
        let name = Name::parse(&resolved).map_err(|e| SessionError::TopicName {
            name: resolved.clone(),
            reason: e.to_string(),
        })?;
        let (pkg, ty) = (T::PACKAGE, T::NAME);
        let t = self
            .node
            .create_topic(&name, MessageTypeName::new(pkg, ty), qos)
            .map_err(|e| SessionError::Create {
                what: "topic",
                topic: resolved.clone(),
                reason: e.to_string(),
            })?;
        self.topics.insert(resolved, t.clone());
        Ok(t)
    }

    /// A reader of `ros_discovery_info` (every participant's nodes and their readers and
    /// writers; see [`super::writers`]): reliable and transient-local like its writers, with
    /// room for a burst of announcements.
    pub fn discovery_info(
        &mut self,
    ) -> Result<
        ros2_client::Subscription<ros2_client::entities_info::ParticipantEntitiesInfo>,
        SessionError,
    > {
        let qos = super::qos::reliable(64).durability(ros2_client::qos::Durability::TransientLocal);
        let create = |e: &dyn std::fmt::Display| SessionError::Create {
            what: "subscription",
            topic: "ros_discovery_info".into(),
            reason: e.to_string(),
        };
        let topic = self
            ._context
            .create_topic(
                "ros_discovery_info".into(),
                MessageTypeName::new("rmw_dds_common", "ParticipantEntitiesInfo"),
                &qos,
            )
            .map_err(|e| create(&e))?;
        self.node
            .create_subscription(&topic, Some(qos))
            .map_err(|e| create(&e))
    }

    /// The node's namespace (`/` at the root).
    pub fn namespace(&self) -> &str {
        &self.namespace
    }

    /// A publisher with explicit QoS.
    pub fn publisher<T: RosMessage + Serialize>(
        &mut self,
        topic: &str,
        qos: QosProfile,
    ) -> Result<Publisher<T>, SessionError> {
        let t = self.topic::<T>(topic, &qos)?;
        self.node
            .create_publisher(&t, Some(qos))
            .map_err(|e| SessionError::Create {
                what: "publisher",
                topic: self.resolve(topic),
                reason: e.to_string(),
            })
    }

    /// A subscription with explicit QoS.
    pub fn subscription<T: RosMessage + DeserializeOwned + 'static>(
        &mut self,
        topic: &str,
        qos: QosProfile,
    ) -> Result<Subscription<T>, SessionError> {
        let t = self.topic::<T>(topic, &qos)?;
        self.node
            .create_subscription(&t, Some(qos))
            .map_err(|e| SessionError::Create {
                what: "subscription",
                topic: self.resolve(topic),
                reason: e.to_string(),
            })
    }
}

/// How ROS 2 services (and so actions) map onto DDS topics: `enhanced` (rmw_fastrtps, the
/// Humble default), `cyclone` (rmw_cyclonedds) or `basic`.
pub fn service_mapping(name: &str) -> Result<ServiceMapping, String> {
    match name {
        "enhanced" => Ok(ServiceMapping::Enhanced),
        "cyclone" => Ok(ServiceMapping::Cyclone),
        "basic" => Ok(ServiceMapping::Basic),
        other => Err(format!(
            "service mapping must be \"enhanced\", \"cyclone\" or \"basic\", got {other:?}"
        )),
    }
}

impl RosNode {
    fn action_name(&self, name: &str) -> Result<(Name, String), SessionError> {
        let resolved = self.resolve(name);
        let n = Name::parse(&resolved).map_err(|e| SessionError::TopicName {
            name: resolved.clone(),
            reason: e.to_string(),
        })?;
        Ok((n, resolved))
    }

    /// An action client with rclcpp's action QoS (services and feedback reliable, volatile,
    /// depth 10; status transient-local, depth 1).
    #[allow(clippy::type_complexity)]
    pub fn action_client<A: RosAction>(
        &mut self,
        name: &str,
        mapping: ServiceMapping,
    ) -> Result<ActionClient<A::Goal, A::Result, A::Feedback>, SessionError>
    where
        A::Goal: ros2_client::Message + 'static,
        A::Result: ros2_client::Message + 'static,
        A::Feedback: ros2_client::Message + 'static,
    {
        let (n, resolved) = self.action_name(name)?;
        let q = super::qos::action_client();
        self.node
            .create_action_client(mapping, &n, &ActionTypeName::new(A::PACKAGE, A::NAME), q)
            .map_err(|e| SessionError::Create {
                what: "action client",
                topic: resolved,
                reason: e.to_string(),
            })
    }

    /// An action server with rclcpp's action QoS.
    #[allow(clippy::type_complexity)]
    pub fn action_server<A: RosAction>(
        &mut self,
        name: &str,
        mapping: ServiceMapping,
    ) -> Result<ActionServer<A::Goal, A::Result, A::Feedback>, SessionError>
    where
        A::Goal: ros2_client::Message + 'static,
        A::Result: ros2_client::Message + 'static,
        A::Feedback: ros2_client::Message + 'static,
    {
        let (n, resolved) = self.action_name(name)?;
        let q = super::qos::action_server();
        self.node
            .create_action_server(mapping, &n, &ActionTypeName::new(A::PACKAGE, A::NAME), q)
            .map_err(|e| SessionError::Create {
                what: "action server",
                topic: resolved,
                reason: e.to_string(),
            })
    }
}

/// A topic seen in DDS discovery, with the QoS announced for it (if any).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DiscoveredTopic {
    pub name: String,
    pub type_name: String,
    pub reliable: Option<bool>,
    pub transient_local: Option<bool>,
    pub depth: Option<usize>,
}

/// `("rt/joint_states", "sensor_msgs::msg::dds_::JointState_")` →
/// `("/joint_states", "sensor_msgs/msg/JointState")`; `None` for anything that is not a ROS
/// topic of a message type.
pub fn ros_topic_of_dds(topic: &str, type_name: &str) -> Option<(String, String)> {
    let name = topic.strip_prefix("rt/")?;
    let mut parts = type_name.split("::");
    let (pkg, kind, dds, ty) = (parts.next()?, parts.next()?, parts.next()?, parts.next()?);
    if parts.next().is_some() || kind != "msg" || dds != "dds_" || pkg.is_empty() {
        return None;
    }
    let ty = ty.strip_suffix('_')?;
    if ty.is_empty() {
        return None;
    }
    Some((format!("/{name}"), format!("{pkg}/msg/{ty}")))
}

#[cfg(test)]
mod tests {
    use super::ros_topic_of_dds;

    #[test]
    fn dds_names_map_to_ros_topics_and_types() {
        assert_eq!(
            ros_topic_of_dds("rt/joint_states", "sensor_msgs::msg::dds_::JointState_"),
            Some(("/joint_states".into(), "sensor_msgs/msg/JointState".into()))
        );
        assert_eq!(
            ros_topic_of_dds(
                "rt/camera/people",
                "vision_msgs::msg::dds_::Detection2DArray_"
            ),
            Some((
                "/camera/people".into(),
                "vision_msgs/msg/Detection2DArray".into()
            ))
        );
        // Services, DDS-internal topics and malformed type names are not topics to record.
        assert_eq!(
            ros_topic_of_dds(
                "rq/add_two_intsRequest",
                "example_interfaces::srv::dds_::AddTwoInts_Request_"
            ),
            None
        );
        assert_eq!(
            ros_topic_of_dds(
                "ros_discovery_info",
                "rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_"
            ),
            None
        );
        assert_eq!(ros_topic_of_dds("rt/x", "std_msgs::msg::String"), None);
        assert_eq!(ros_topic_of_dds("rt/x", "std_msgs::msg::dds_::_"), None);
    }
}
