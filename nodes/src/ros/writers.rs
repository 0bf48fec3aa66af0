//! Which ROS 2 node owns a DDS writer, from what the nodes announce on `ros_discovery_info`
//! (`rmw_dds_common/msg/ParticipantEntitiesInfo`: every participant lists its nodes and
//! their reader and writer GIDs, transient-local). A message's [`ros2_client::MessageInfo`]
//! names its writer; this says whose it is.
//!
//! Without ROS 2 security this checks what peers say about themselves: it keeps a wrong or
//! stray node (a test tool, a second policy, a replayed bag) from being obeyed, not an
//! attacker, who can announce any name. SROS2 access control is what stops those.

use std::{
    collections::HashMap,
    sync::{Arc, Mutex},
};

use futures::StreamExt;
use ros2_client::{entities_info::ParticipantEntitiesInfo, Gid};
use serde::Deserialize;

/// `rmw_dds_common/msg/NodeEntitiesInfo` field by field (ros2-client keeps its GID lists
/// private; its type serializes to exactly this).
#[derive(Deserialize)]
struct Entities {
    node_namespace: String,
    node_name: String,
    writer_gid_seq: Vec<Gid>,
}

#[derive(Default)]
struct Table {
    /// Writer GID → fully qualified name of the node that announced it.
    owner: HashMap<Gid, String>,
    /// Participant GID → the writers it announced (its next announcement replaces them).
    announced: HashMap<Gid, Vec<Gid>>,
}

/// Writer GID → owning node, kept up to date.
#[derive(Clone, Default)]
pub struct WriterOwners {
    table: Arc<Mutex<Table>>,
}

/// `/ns` + `name` → `/ns/name`.
pub fn fully_qualified(namespace: &str, name: &str) -> String {
    if namespace.ends_with('/') {
        format!("{namespace}{name}")
    } else {
        format!("{namespace}/{name}")
    }
}

impl WriterOwners {
    /// Follows the announcements `sub` receives (see [`crate::ros::RosNode::discovery_info`]).
    pub fn follow(sub: ros2_client::Subscription<ParticipantEntitiesInfo>) -> WriterOwners {
        let owners = WriterOwners::default();
        let o = owners.clone();
        tokio::spawn(async move {
            let mut s = std::pin::pin!(sub.async_stream());
            while let Some(m) = s.next().await {
                let Ok((info, _)) = m else { continue };
                let nodes = info.nodes().iter().filter_map(|n| {
                    let e: Entities = serde_json::from_value(serde_json::to_value(n).ok()?).ok()?;
                    Some((
                        fully_qualified(&e.node_namespace, &e.node_name),
                        e.writer_gid_seq,
                    ))
                });
                o.update(info.gid(), nodes);
            }
        });
        owners
    }

    /// A participant's announcement: its nodes and their writers (replacing what it
    /// announced before).
    pub fn update(&self, participant: Gid, nodes: impl IntoIterator<Item = (String, Vec<Gid>)>) {
        let mut t = self.table.lock().unwrap_or_else(|e| e.into_inner());
        for w in t.announced.remove(&participant).unwrap_or_default() {
            t.owner.remove(&w);
        }
        let mut mine = Vec::new();
        for (node, writers) in nodes {
            for w in writers {
                t.owner.insert(w, node.clone());
                mine.push(w);
            }
        }
        t.announced.insert(participant, mine);
    }

    /// The node that announced `writer`, if one has.
    pub fn owner(&self, writer: &Gid) -> Option<String> {
        let t = self.table.lock().unwrap_or_else(|e| e.into_inner());
        t.owner.get(writer).cloned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gid(b: u8) -> Gid {
        Gid::from([b; 16])
    }

    #[test]
    fn an_announcement_replaces_the_participants_last_one() {
        let o = WriterOwners::default();
        o.update(
            gid(1),
            [
                ("/handover_policy".to_string(), vec![gid(10), gid(11)]),
                ("/other".to_string(), vec![gid(12)]),
            ],
        );
        o.update(gid(2), [("/robot/talker".to_string(), vec![gid(20)])]);
        assert_eq!(o.owner(&gid(11)).as_deref(), Some("/handover_policy"));
        assert_eq!(o.owner(&gid(12)).as_deref(), Some("/other"));
        // participant 1 now has only the policy, with one writer
        o.update(gid(1), [("/handover_policy".to_string(), vec![gid(10)])]);
        assert_eq!(o.owner(&gid(10)).as_deref(), Some("/handover_policy"));
        assert_eq!(o.owner(&gid(11)), None);
        assert_eq!(o.owner(&gid(12)), None);
        assert_eq!(o.owner(&gid(20)).as_deref(), Some("/robot/talker"));
        assert_eq!(o.owner(&gid(99)), None);
    }

    #[test]
    fn the_wire_form_of_node_entities_is_read() {
        use ros2_client::{entities_info::NodeEntitiesInfo, NodeName};
        let mut n = NodeEntitiesInfo::new(NodeName::new("/robot", "handover_policy").unwrap());
        n.add_writer(gid(7));
        n.add_reader(gid(8));
        let e: Entities = serde_json::from_value(serde_json::to_value(&n).unwrap()).unwrap();
        assert_eq!(
            fully_qualified(&e.node_namespace, &e.node_name),
            "/robot/handover_policy"
        );
        assert_eq!(e.writer_gid_seq, vec![gid(7)]);
        assert_eq!(fully_qualified("/", "x"), "/x");
    }
}
