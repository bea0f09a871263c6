//! The topics of a run, on one Foxglove context (the MCAP file's, or the live server's).

use std::sync::Arc;

use foxglove::messages::{FrameTransforms, Log, SceneUpdate};
use foxglove::{Channel, Context, Encode, PartialMetadata, RawChannel, Schema};

use super::cdr;

/// Topic names (docs/visualize.md lists them with their fields).
pub mod topic {
    pub const JOINT_STATES: &str = "/joint_states";
    pub const REFERENCE: &str = "/armhil/reference";
    pub const TIMING: &str = "/armhil/timing";
    pub const TF: &str = "/tf";
    pub const SCENE: &str = "/armhil/scene";
    pub const ROBOT_DESCRIPTION: &str = "/robot_description";
    pub const EVENTS: &str = "/armhil/events";
}

/// Every channel of a run on one context.
pub struct Channels {
    pub joint_states: Arc<RawChannel>,
    pub reference: Option<Arc<RawChannel>>,
    pub timing: Option<Arc<RawChannel>>,
    /// Raw: the tree is encoded once per tick (`foxglove.FrameTransforms`, protobuf) and the
    /// same bytes go to every sink.
    pub tf: Arc<RawChannel>,
    pub scene: Channel<SceneUpdate>,
    pub robot_description: Arc<RawChannel>,
    pub events: Channel<Log>,
}

fn raw(
    ctx: &Arc<Context>,
    topic: &str,
    schema: Schema,
    encoding: &str,
) -> Result<Arc<RawChannel>, foxglove::FoxgloveError> {
    ctx.channel_builder(topic)
        .schema(schema)
        .message_encoding(encoding)
        .build_raw()
}

impl Channels {
    pub fn new(
        ctx: &Arc<Context>,
        with_reference: bool,
        with_timing: bool,
    ) -> Result<Self, foxglove::FoxgloveError> {
        let ros2 = |topic: &str, name: &str, schema: &'static str| {
            raw(
                ctx,
                topic,
                Schema::new(name, "ros2msg", schema.as_bytes()),
                "cdr",
            )
        };
        Ok(Channels {
            joint_states: ros2(
                topic::JOINT_STATES,
                "sensor_msgs/msg/JointState",
                cdr::JOINT_STATE_SCHEMA,
            )?,
            reference: if with_reference {
                Some(ros2(
                    topic::REFERENCE,
                    "armhil_msgs/msg/Reference",
                    cdr::REFERENCE_SCHEMA,
                )?)
            } else {
                None
            },
            timing: if with_timing {
                Some(ros2(
                    topic::TIMING,
                    "armhil_msgs/msg/Timing",
                    cdr::TIMING_SCHEMA,
                )?)
            } else {
                None
            },
            tf: raw(
                ctx,
                topic::TF,
                FrameTransforms::get_schema().expect("foxglove's FrameTransforms has a schema"),
                &FrameTransforms::get_message_encoding(),
            )?,
            scene: ctx.channel_builder(topic::SCENE).build(),
            robot_description: ros2(
                topic::ROBOT_DESCRIPTION,
                "std_msgs/msg/String",
                cdr::STRING_SCHEMA,
            )?,
            events: ctx.channel_builder(topic::EVENTS).build(),
        })
    }
}

/// Log time `t_ns` (simulated time) for a message.
pub fn at(t_ns: u64) -> PartialMetadata {
    PartialMetadata::with_log_time(t_ns)
}
