//! What a person looks at while and after a run goes: `run.mcap` beside trajectory.csv with
//! every tick (Foxglove, PlotJuggler and ROS 2's bag tools open it), and, with `--live`, a
//! Foxglove WebSocket server streaming the same topics decimated. Fed from the recorder side
//! of the crossbeam channel (or `armhil sim`'s loop), never from the 1 kHz loop.
//!
//! Timestamps are simulated time (`t` of the row, ns), so lockstep and realtime runs line up.

mod cdr;
mod channels;
mod live;
mod scene;

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::sync::Arc;

use foxglove::messages::{log::Level, Log, SceneUpdate};
use foxglove::{Context, Encode, McapAttachment, McapWriterHandle};

use crate::control::TrajectorySample;
use crate::dynamics::JointVector;
use crate::model::RobotModel;
use crate::record::Row;

pub use cdr::{joint_state, string_message, JOINT_STATE_SCHEMA, STRING_SCHEMA};
pub use channels::topic;
pub use live::{LiveOptions, LiveServer, DEFAULT_LIVE_ADDR};
pub use scene::{link_frame, ArmFrames, BASE_FRAME, TOOL_FRAME};

use channels::{at, Channels};

/// The recording's name in the run folder.
pub const RUN_MCAP: &str = "run.mcap";

/// One HIL period's timing, µs (NaN: not measured this tick), and its flags.
#[derive(Clone, Copy, Debug)]
pub struct TickTiming {
    pub round_trip_us: f64,
    pub wake_lateness_us: f64,
    pub controller_compute_us: f64,
    pub plant_step_us: f64,
    pub missed: bool,
    pub faulted: bool,
}

/// What the view needs to know about a run before its first tick.
pub struct ViewSetup<'a, const N: usize> {
    pub model: &'a RobotModel<N>,
    pub with_reference: bool,
    /// HIL runs carry per-tick timing; `armhil sim` does not.
    pub with_timing: bool,
    /// Stream live too (None: run.mcap only).
    pub live: Option<LiveServer>,
}

/// Why the view could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    #[error("{path}: cannot write the MCAP recording: {source}")]
    Mcap {
        path: String,
        source: foxglove::FoxgloveError,
    },
}

/// The topics on one context, and when each was last sent (for decimation).
struct Stream {
    channels: Channels,
    /// Send states every this many ticks, transforms every `tf_every` (1: every tick).
    state_every: u64,
    tf_every: u64,
    /// Republish the scene and the URDF every this many ticks (0: once, at the start).
    static_every: u64,
}

/// Writes a run's view, tick by tick.
pub struct RunView<const N: usize> {
    mcap_context: Arc<Context>,
    mcap: McapWriterHandle<BufWriter<File>>,
    path: String,
    recorded: Stream,
    live: Option<(LiveServer, Stream)>,
    frames: ArmFrames<N>,
    scene: SceneUpdate,
    names: Vec<String>,
    urdf: String,
    /// This tick's tf tree, encoded (reused: no allocation per tick).
    tf_bytes: Vec<u8>,
    ticks: u64,
    was_faulted: bool,
}

/// run.mcap's encoding: zstd chunks at level 1, compressed on the recorder's own thread.
/// zstd's default (level 3, one worker thread per core) cost as much CPU as the plant and
/// controller together in a lockstep run, for files about 15 % smaller.
fn mcap_options() -> foxglove::McapWriteOptions {
    foxglove::McapWriteOptions::new()
        .compression_level(1)
        .compression_threads(0)
}

fn t_ns(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

impl<const N: usize> RunView<N> {
    /// Creates `path` (an MCAP file; it must not exist) and, with `setup.live`, attaches the
    /// live server.
    pub fn create(path: &Path, period_s: f64, setup: ViewSetup<N>) -> Result<Self, ViewError> {
        let shown = path.display().to_string();
        let fail = |source| ViewError::Mcap {
            path: shown.clone(),
            source,
        };
        let mcap_context = Context::new();
        let mcap = mcap_context
            .mcap_writer_with_options(mcap_options())
            .create_new_buffered_file(path)
            .map_err(fail)?;
        let frames = ArmFrames::new(setup.model);
        let urdf = frames.urdf();
        mcap.attach(&McapAttachment {
            log_time: 0,
            create_time: 0,
            name: "armhil_model.urdf".into(),
            media_type: "application/xml".into(),
            data: urdf.as_bytes().into(),
        })
        .map_err(fail)?;
        let recorded = Stream {
            channels: Channels::new(&mcap_context, setup.with_reference, setup.with_timing)
                .map_err(fail)?,
            state_every: 1,
            tf_every: 1,
            static_every: 0,
        };
        let live = match setup.live {
            Some(server) => {
                let channels =
                    Channels::new(server.context(), setup.with_reference, setup.with_timing)
                        .map_err(fail)?;
                let stream = server.stream_settings(period_s, channels);
                Some((server, stream))
            }
            None => None,
        };
        Ok(RunView {
            mcap_context,
            mcap,
            path: shown,
            recorded,
            live,
            scene: frames.scene(0),
            frames,
            names: setup.model.joints.iter().map(|j| j.name.clone()).collect(),
            urdf,
            tf_bytes: Vec::with_capacity(1024),
            ticks: 0,
            was_faulted: false,
        })
    }

    /// Tick `row` (and its HIL timing): every topic on run.mcap, decimated on the live view.
    pub fn tick(&mut self, row: &Row<N>, timing: Option<&TickTiming>) {
        let t = t_ns(row.t);
        let k = self.ticks;
        self.ticks += 1;
        self.tf_bytes.clear();
        // Into a Vec, which grows as needed: encoding cannot run out of room.
        let tf_encoded = self
            .frames
            .transforms(t, &row.q)
            .encode(&mut self.tf_bytes)
            .is_ok();
        let messages = TickMessages {
            t,
            joint_state: joint_state(
                t,
                BASE_FRAME,
                &self.names,
                row.q.as_slice(),
                row.qd.as_slice(),
                row.tau.as_slice(),
            ),
            reference: row.desired.as_ref().map(|d| reference_message(d, &row.q)),
            timing: timing.map(timing_message),
            tf: tf_encoded.then_some(self.tf_bytes.as_slice()),
            scene: &self.scene,
            urdf: &self.urdf,
        };
        messages.send(&self.recorded, k);
        if let Some((_, live)) = &self.live {
            messages.send(live, k);
        }
        if let Some(timing) = timing {
            self.events(t, row.t, timing);
        }
    }

    /// Misses, faults (braking) and resumptions as log messages, on both sinks, undecimated.
    fn events(&mut self, t: u64, t_s: f64, timing: &TickTiming) {
        let log = |level: Level, message: String| {
            let msg = Log {
                timestamp: Some(scene::timestamp(t)),
                level: level as i32,
                message,
                name: "armhil-plant".into(),
                ..Default::default()
            };
            self.recorded.channels.events.log_with_meta(&msg, at(t));
            if let Some((_, live)) = &self.live {
                live.channels.events.log_with_meta(&msg, at(t));
            }
        };
        if timing.missed {
            log(
                Level::Warning,
                format!("deadline missed at t = {t_s:.3} s (torque held or zeroed)"),
            );
        }
        if timing.faulted && !self.was_faulted {
            log(
                Level::Error,
                format!("fault at t = {t_s:.3} s: braking (holding position)"),
            );
        }
        if !timing.faulted && self.was_faulted {
            log(
                Level::Info,
                format!("controller answers again at t = {t_s:.3} s: resumed"),
            );
        }
        self.was_faulted = timing.faulted;
    }

    /// Closes run.mcap (its summary and index are written here) and stops the live server.
    pub fn finish(self) -> Result<(), ViewError> {
        if let Some((server, _)) = self.live {
            server.stop();
        }
        let path = self.path;
        self.mcap
            .close()
            .map_err(|source| ViewError::Mcap { path, source })?;
        drop(self.mcap_context);
        Ok(())
    }
}

/// One tick's encoded messages, sent to either stream.
struct TickMessages<'a> {
    t: u64,
    joint_state: Vec<u8>,
    reference: Option<Vec<u8>>,
    timing: Option<Vec<u8>>,
    tf: Option<&'a [u8]>,
    scene: &'a SceneUpdate,
    urdf: &'a str,
}

/// `/armhil/reference`: the desired trajectory at t and `e = q_des - q` (as trajectory.csv).
pub fn reference_message<const N: usize>(d: &TrajectorySample<N>, q: &JointVector<N>) -> Vec<u8> {
    let error = d.q - q;
    cdr::reference(
        d.q.as_slice(),
        d.qd.as_slice(),
        d.qdd.as_slice(),
        error.as_slice(),
    )
}

/// `/armhil/timing`, in the schema's field order (NaN stays NaN: not measured).
pub fn timing_message(x: &TickTiming) -> Vec<u8> {
    cdr::timing(
        [
            x.round_trip_us,
            x.wake_lateness_us,
            x.controller_compute_us,
            x.plant_step_us,
        ],
        x.missed,
        x.faulted,
    )
}

impl TickMessages<'_> {
    fn send(&self, to: &Stream, k: u64) {
        let c = &to.channels;
        let t = self.t;
        if k == 0 || (to.static_every > 0 && k.is_multiple_of(to.static_every)) {
            c.scene.log_with_meta(self.scene, at(t));
            c.robot_description
                .log_with_meta(&string_message(self.urdf), at(t));
        }
        if k.is_multiple_of(to.state_every) {
            c.joint_states.log_with_meta(&self.joint_state, at(t));
            if let (Some(ch), Some(m)) = (&c.reference, &self.reference) {
                ch.log_with_meta(m, at(t));
            }
            if let (Some(ch), Some(m)) = (&c.timing, &self.timing) {
                ch.log_with_meta(m, at(t));
            }
        }
        if let Some(tf) = self.tf.filter(|_| k.is_multiple_of(to.tf_every)) {
            c.tf.log_with_meta(tf, at(t));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timing_messages_carry_every_field_in_the_schemas_order() {
        let timing = TickTiming {
            round_trip_us: 41.5,
            wake_lateness_us: f64::NAN,
            controller_compute_us: 3.25,
            plant_step_us: 7.0,
            missed: true,
            faulted: false,
        };
        assert_eq!(
            timing_message(&timing),
            cdr::timing([41.5, f64::NAN, 3.25, 7.0], true, false)
        );
    }

    #[test]
    fn reference_messages_carry_the_desired_state_and_the_error() {
        let desired = TrajectorySample::<2> {
            q: JointVector::<2>::new(1.0, -0.5),
            qd: JointVector::<2>::new(0.25, 0.0),
            qdd: JointVector::<2>::new(-2.0, f64::NAN),
        };
        let q = JointVector::<2>::new(0.75, -0.5);
        assert_eq!(
            reference_message(&desired, &q),
            cdr::reference(&[1.0, -0.5], &[0.25, 0.0], &[-2.0, f64::NAN], &[0.25, 0.0])
        );
    }
}
