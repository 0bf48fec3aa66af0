//! Rust types wire-compatible with the ROS 2 (Humble) interfaces the hand-over suite uses.
//!
//! Every type is a plain serde struct whose fields are in `.msg` order with the ROS field
//! names, so that CDR (XCDR1, as written by `cdr-encoding` 0.11 / RustDDS / rmw) of the Rust
//! value is byte-identical to what a ROS 2 node sends. One module per ROS package.
//!
//! Every type implements [`RosMessage`]: its ROS type name (`pkg/msg/Type`), the DDS type name
//! parts for `ros2_client::MessageTypeName::new(pkg, name)` and its full `ros2msg` definition
//! text as rosbag2 / MCAP stores it ([`RosMessage::definition`]). With the crate feature `ros2`,
//! every type also implements `ros2_client::Message`.
//!
//! The project's own interface package `hsr_handover_msgs` lives as real ROS interface files in
//! `msgs/hsr_handover_msgs/` (buildable with colcon on the robot); the Rust types in
//! [`hsr_handover_msgs`] take their definition text from those files via `include_str!`, so the
//! two can never drift apart.

use std::collections::BTreeSet;

use serde::de::DeserializeOwned;
use serde::Serialize;

/// Defines `impl RosMessage` (and, with feature `ros2`, `impl ros2_client::Message`) for a type.
///
/// `impl_ros_message!(Type, "pkg", "msg", "Name", TEXT, [Dep1, Dep2, ...]);` where the
/// dependencies are the message types used directly by the fields, in field order.
macro_rules! impl_ros_message {
    ($t:ty, $pkg:literal, $kind:literal, $name:literal, $text:expr, [$($dep:ty),* $(,)?]) => {
        impl $crate::RosMessage for $t {
            const TYPE_NAME: &'static str = concat!($pkg, "/", $kind, "/", $name);
            const PACKAGE: &'static str = $pkg;
            const NAME: &'static str = $name;
            const MSG_TEXT: &'static str = $text;
            fn visit_dependencies(_builder: &mut $crate::DefinitionBuilder) {
                $( _builder.add::<$dep>(); )*
            }
        }
        #[cfg(feature = "ros2")]
        impl ros2_client::Message for $t {}
    };
}

pub mod action_msgs;
pub mod builtin_interfaces;
pub mod control_msgs;
pub mod geometry_msgs;
pub mod hri_msgs;
pub mod hsr_handover_msgs;
pub mod msgdef;
pub mod nav_msgs;
pub mod rosgraph_msgs;
pub mod sensor_msgs;
pub mod std_msgs;
pub mod tf2_msgs;
pub mod trajectory_msgs;
pub mod type_hash;
pub mod vision_msgs;
pub mod visualization_msgs;

/// The line that separates the dependencies in a `ros2msg` definition (80 `=`).
pub const DEFINITION_SEPARATOR: &str =
    "================================================================================";

/// A ROS 2 message type with a known CDR layout and definition.
pub trait RosMessage: Serialize + DeserializeOwned {
    /// Full ROS type name, e.g. `"geometry_msgs/msg/PoseStamped"` (what rosbag2 stores as the
    /// topic type and MCAP schema name).
    const TYPE_NAME: &'static str;
    /// ROS package, e.g. `"geometry_msgs"`.
    const PACKAGE: &'static str;
    /// Type name within the package, e.g. `"PoseStamped"` (for actions: `"FollowJointTrajectory_Goal"`).
    const NAME: &'static str;
    /// The type's own `.msg` text (fields and constants, without its dependencies).
    const MSG_TEXT: &'static str;

    /// [`Self::MSG_TEXT`], or, for a part of an action whose text is cut from the
    /// `.action` file, that part.
    fn msg_text() -> &'static str {
        Self::MSG_TEXT
    }

    /// The name of this type's `MSG:` section in a definition: `pkg/Type` for messages (as
    /// rosbag2 writes it), the full name for action and service parts
    /// (`pkg/action/Type_Feedback`), which readers resolve a part's sibling fields against.
    fn section_name() -> String {
        if Self::TYPE_NAME.contains("/msg/") {
            format!("{}/{}", Self::PACKAGE, Self::NAME)
        } else {
            Self::TYPE_NAME.to_string()
        }
    }

    /// Adds the message types used by the fields (in field order) to `builder`.
    fn visit_dependencies(builder: &mut DefinitionBuilder);

    /// The full `ros2msg` definition text as rosbag2 / MCAP want it: this type's `.msg` text,
    /// then for each (transitive) dependency, depth first in field order and each once, a line
    /// of 80 `=`, a line `MSG: pkg/Type` and that type's `.msg` text.
    fn definition() -> String {
        let mut builder = DefinitionBuilder::new(Self::TYPE_NAME, Self::msg_text());
        Self::visit_dependencies(&mut builder);
        builder.finish()
    }

    /// `(package, type)` for `ros2_client::MessageTypeName::new(package, type)`, e.g.
    /// `("sensor_msgs", "JointState")`, which becomes the DDS type
    /// `sensor_msgs::msg::dds_::JointState_`.
    fn dds_type_name_parts() -> (&'static str, &'static str) {
        (Self::PACKAGE, Self::NAME)
    }
}

/// A ROS 2 action: its name parts and its goal, result and feedback messages.
pub trait RosAction {
    /// Full ROS action name, e.g. `"control_msgs/action/FollowJointTrajectory"`.
    const TYPE_NAME: &'static str;
    /// ROS package, e.g. `"control_msgs"`.
    const PACKAGE: &'static str;
    /// Action name within the package (for `ros2_client::ActionTypeName::new(package, name)`).
    const NAME: &'static str;
    /// The goal message.
    type Goal: RosMessage + Clone;
    /// The result message.
    type Result: RosMessage + Clone;
    /// The feedback message.
    type Feedback: RosMessage;

    /// The `.action` text: goal, `---`, result, `---`, feedback.
    fn action_text() -> String {
        format!(
            "{}---\n{}---\n{}",
            ensure_newline(<Self::Goal as RosMessage>::msg_text()),
            ensure_newline(<Self::Result as RosMessage>::msg_text()),
            ensure_newline(<Self::Feedback as RosMessage>::msg_text())
        )
    }
}

fn ensure_newline(text: &str) -> String {
    if text.ends_with('\n') {
        text.to_owned()
    } else {
        format!("{text}\n")
    }
}

/// Collects a message definition and its dependencies (see [`RosMessage::definition`]).
#[derive(Debug)]
pub struct DefinitionBuilder {
    seen: BTreeSet<&'static str>,
    text: String,
}

impl DefinitionBuilder {
    /// Starts a definition with the root type's name and `.msg` text.
    pub fn new(root_type_name: &'static str, root_text: &str) -> Self {
        let mut seen = BTreeSet::new();
        seen.insert(root_type_name);
        Self {
            seen,
            text: ensure_newline(root_text),
        }
    }

    /// Appends `T` (if not yet present) and then, recursively, its dependencies.
    pub fn add<T: RosMessage>(&mut self) {
        if !self.seen.insert(T::TYPE_NAME) {
            return;
        }
        self.text.push_str(DEFINITION_SEPARATOR);
        self.text.push('\n');
        self.text.push_str("MSG: ");
        self.text.push_str(&T::section_name());
        self.text.push('\n');
        self.text.push_str(&ensure_newline(T::msg_text()));
        T::visit_dependencies(self);
    }

    /// The collected definition text.
    pub fn finish(self) -> String {
        self.text
    }
}

/// The field names of a message struct, in serialization order (from its serde
/// `Deserialize` implementation); empty for a type that is not a struct.
pub fn field_names<T: RosMessage>() -> &'static [&'static str] {
    let mut fields: &'static [&'static str] = &[];
    // The grabber always fails after recording the names: the result is irrelevant.
    let _ = T::deserialize(field_grabber::FieldGrabber(&mut fields));
    fields
}

mod field_grabber {
    use std::fmt;

    use serde::de::{Deserializer, Visitor};

    #[derive(Debug)]
    pub struct Grabbed;

    impl fmt::Display for Grabbed {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("field names grabbed")
        }
    }

    impl std::error::Error for Grabbed {}

    impl serde::de::Error for Grabbed {
        fn custom<T: fmt::Display>(_msg: T) -> Self {
            Grabbed
        }
    }

    pub struct FieldGrabber<'a>(pub &'a mut &'static [&'static str]);

    impl<'de> Deserializer<'de> for FieldGrabber<'_> {
        type Error = Grabbed;

        fn deserialize_any<V: Visitor<'de>>(self, _visitor: V) -> Result<V::Value, Grabbed> {
            Err(Grabbed)
        }

        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _name: &'static str,
            fields: &'static [&'static str],
            _visitor: V,
        ) -> Result<V::Value, Grabbed> {
            *self.0 = fields;
            Err(Grabbed)
        }

        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
            bytes byte_buf option unit unit_struct newtype_struct seq tuple
            tuple_struct map enum identifier ignored_any
        }
    }
}

/// Serde helper for fixed-size arrays longer than 32 (e.g. `float64[36] covariance`):
/// serialized as a CDR array (no length prefix), like serde does for short arrays.
pub mod fixed_array {
    use std::fmt;
    use std::marker::PhantomData;

    use serde::de::{Error, SeqAccess, Visitor};
    use serde::ser::SerializeTuple;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// Serializes `[T; N]` as a tuple of `N` elements.
    pub fn serialize<S, T, const N: usize>(array: &[T; N], serializer: S) -> Result<S::Ok, S::Error>
    where
        S: Serializer,
        T: Serialize,
    {
        let mut tuple = serializer.serialize_tuple(N)?;
        for element in array {
            tuple.serialize_element(element)?;
        }
        tuple.end()
    }

    /// Deserializes `[T; N]` from a tuple of `N` elements.
    pub fn deserialize<'de, D, T, const N: usize>(deserializer: D) -> Result<[T; N], D::Error>
    where
        D: Deserializer<'de>,
        T: Deserialize<'de> + Copy + Default,
    {
        struct ArrayVisitor<T, const N: usize>(PhantomData<T>);

        impl<'de, T, const N: usize> Visitor<'de> for ArrayVisitor<T, N>
        where
            T: Deserialize<'de> + Copy + Default,
        {
            type Value = [T; N];

            fn expecting(&self, formatter: &mut fmt::Formatter) -> fmt::Result {
                write!(formatter, "an array of {N} elements")
            }

            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut array = [T::default(); N];
                for (i, slot) in array.iter_mut().enumerate() {
                    *slot = seq
                        .next_element()?
                        .ok_or_else(|| A::Error::invalid_length(i, &self))?;
                }
                Ok(array)
            }
        }

        deserializer.deserialize_tuple(N, ArrayVisitor::<T, N>(PhantomData))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn definition_lists_each_dependency_once_depth_first() {
        let text = geometry_msgs::PoseStamped::definition();
        let sections: Vec<&str> = text
            .lines()
            .filter_map(|l| l.strip_prefix("MSG: "))
            .collect();
        assert_eq!(
            sections,
            [
                "std_msgs/Header",
                "builtin_interfaces/Time",
                "geometry_msgs/Pose",
                "geometry_msgs/Point",
                "geometry_msgs/Quaternion"
            ]
        );
        assert!(text.starts_with("std_msgs/Header header\ngeometry_msgs/Pose pose\n"));
        assert_eq!(text.matches(DEFINITION_SEPARATOR).count(), 5);
    }

    #[test]
    fn type_names() {
        assert_eq!(
            <geometry_msgs::PoseStamped as RosMessage>::TYPE_NAME,
            "geometry_msgs/msg/PoseStamped"
        );
        assert_eq!(
            sensor_msgs::JointState::dds_type_name_parts(),
            ("sensor_msgs", "JointState")
        );
        assert_eq!(
            <control_msgs::FollowJointTrajectory as RosAction>::TYPE_NAME,
            "control_msgs/action/FollowJointTrajectory"
        );
        assert_eq!(
            <control_msgs::FollowJointTrajectoryGoal as RosMessage>::TYPE_NAME,
            "control_msgs/action/FollowJointTrajectory_Goal"
        );
    }

    #[cfg(feature = "ros2")]
    #[test]
    fn every_type_is_a_ros2_client_message() {
        fn is_message<T: ros2_client::Message>() {}
        is_message::<geometry_msgs::PoseStamped>();
        is_message::<sensor_msgs::JointState>();
        is_message::<hsr_handover_msgs::HandoverPlan>();
        is_message::<<control_msgs::FollowJointTrajectory as RosAction>::Goal>();
        is_message::<<control_msgs::FollowJointTrajectory as RosAction>::Result>();
        is_message::<<control_msgs::FollowJointTrajectory as RosAction>::Feedback>();
        let (pkg, name) = sensor_msgs::JointState::dds_type_name_parts();
        let t = ros2_client::MessageTypeName::new(pkg, name);
        assert_eq!(t.dds_msg_type(), "sensor_msgs::msg::dds_::JointState_");
    }

    #[test]
    fn action_text_has_three_parts() {
        let text = control_msgs::FollowJointTrajectory::action_text();
        assert_eq!(text.matches("\n---\n").count(), 2, "{text}");
        assert!(text.contains("int32 GOAL_TOLERANCE_VIOLATED = -5"));
    }
}
