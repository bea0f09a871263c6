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

/// JSON schema of `/armhil/reference`: the desired trajectory and the tracking error per joint.
const REFERENCE_SCHEMA: &str = r#"{"title":"armhil.Reference","type":"object","properties":{
"q_des":{"type":"array","items":{"type":"number"},"description":"desired position, rad"},
"qd_des":{"type":"array","items":{"type":"number"},"description":"desired velocity, rad/s"},
"qdd_des":{"type":"array","items":{"type":"number"},"description":"desired acceleration, rad/s^2"},
"error":{"type":"array","items":{"type":"number"},"description":"e = q_des - q, rad"}}}"#;

/// JSON schema of `/armhil/timing`: one HIL period's timing (null: not measured this tick).
const TIMING_SCHEMA: &str = r#"{"title":"armhil.Timing","type":"object","properties":{
"round_trip_us":{"type":["number","null"],"description":"state publish to torque receive, us (null on a miss)"},
"wake_lateness_us":{"type":["number","null"],"description":"plant wake-up after the tick's deadline, us (null in lockstep)"},
"controller_compute_us":{"type":["number","null"],"description":"compute time the controller reported, us (null on a miss)"},
"plant_step_us":{"type":["number","null"],"description":"the plant's compute for the step that produced this state (what it prepared while it awaited the torque plus the step), us"},
"missed":{"type":"boolean","description":"no torque by the deadline"},
"faulted":{"type":"boolean","description":"the plant was braked over this period"}}}"#;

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
        let json = |topic: &str, name: &str, schema: &'static str| {
            raw(
                ctx,
                topic,
                Schema::new(name, "jsonschema", schema.as_bytes()),
                "json",
            )
        };
        Ok(Channels {
            joint_states: raw(
                ctx,
                topic::JOINT_STATES,
                Schema::new(
                    "sensor_msgs/msg/JointState",
                    "ros2msg",
                    cdr::JOINT_STATE_SCHEMA.as_bytes(),
                ),
                "cdr",
            )?,
            reference: if with_reference {
                Some(json(
                    topic::REFERENCE,
                    "armhil.Reference",
                    REFERENCE_SCHEMA,
                )?)
            } else {
                None
            },
            timing: if with_timing {
                Some(json(topic::TIMING, "armhil.Timing", TIMING_SCHEMA)?)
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
            robot_description: raw(
                ctx,
                topic::ROBOT_DESCRIPTION,
                Schema::new(
                    "std_msgs/msg/String",
                    "ros2msg",
                    cdr::STRING_SCHEMA.as_bytes(),
                ),
                "cdr",
            )?,
            events: ctx.channel_builder(topic::EVENTS).build(),
        })
    }
}

/// Log time `t_ns` (simulated time) for a message.
pub fn at(t_ns: u64) -> PartialMetadata {
    PartialMetadata::with_log_time(t_ns)
}
