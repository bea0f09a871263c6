//! ROS 2's CDR encoding (little-endian XCDR1, as ROS 2 bags carry it) of the ROS messages a
//! run writes: `sensor_msgs/msg/JointState`, `std_msgs/msg/String` and armhil's own
//! `armhil_msgs/msg/Reference` and `armhil_msgs/msg/Timing`, with their `ros2msg` schema texts
//! (dependencies appended after a line of `=`, as rosbag2 stores them).

/// `ros2msg` schema of `sensor_msgs/msg/JointState`.
pub const JOINT_STATE_SCHEMA: &str = "\
std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
";

/// `ros2msg` schema of `std_msgs/msg/String`.
pub const STRING_SCHEMA: &str = "string data\n";

/// `ros2msg` schema of `armhil_msgs/msg/Reference`: the desired trajectory at the row's t and
/// the tracking error, per joint.
pub const REFERENCE_SCHEMA: &str = "\
# desired position, rad
float64[] q_des
# desired velocity, rad/s
float64[] qd_des
# desired acceleration, rad/s^2
float64[] qdd_des
# e = q_des - q, rad
float64[] error
";

/// `ros2msg` schema of `armhil_msgs/msg/Timing`: one HIL period's timing (NaN: not measured
/// this tick) and its flags.
pub const TIMING_SCHEMA: &str = "\
# state publish to torque receive, us (NaN on a miss)
float64 round_trip_us
# plant wake-up after the tick's deadline, us (NaN in lockstep)
float64 wake_lateness_us
# compute time the controller reported, us (NaN on a miss)
float64 controller_compute_us
# the plant's compute for the step that produced this state (what it prepared while it
# awaited the torque plus the step), us
float64 plant_step_us
# no torque by the deadline
bool missed
# the plant was braked over this period
bool faulted
";

/// A CDR message being written: the 4-byte encapsulation header (CDR, little endian), then
/// fields aligned to their size relative to the byte after it.
pub struct CdrWriter {
    bytes: Vec<u8>,
}

const ENCAPSULATION: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

impl CdrWriter {
    pub fn new() -> Self {
        let mut bytes = Vec::with_capacity(512);
        bytes.extend_from_slice(&ENCAPSULATION);
        CdrWriter { bytes }
    }

    fn align(&mut self, size: usize) {
        while !(self.bytes.len() - ENCAPSULATION.len()).is_multiple_of(size) {
            self.bytes.push(0);
        }
    }

    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    /// A string: its length with the terminating NUL, the bytes, the NUL.
    pub fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.bytes.extend_from_slice(s.as_bytes());
        self.bytes.push(0);
    }

    pub fn strings(&mut self, items: &[String]) {
        self.u32(items.len() as u32);
        for s in items {
            self.string(s);
        }
    }

    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    pub fn bool(&mut self, v: bool) {
        self.bytes.push(u8::from(v));
    }

    pub fn f64s(&mut self, values: &[f64]) {
        self.u32(values.len() as u32);
        if !values.is_empty() {
            self.align(8);
        }
        for v in values {
            self.bytes.extend_from_slice(&v.to_le_bytes());
        }
    }

    /// `builtin_interfaces/Time` of `t_ns` (ns since the clock's origin).
    pub fn time(&mut self, t_ns: u64) {
        self.i32((t_ns / 1_000_000_000) as i32);
        self.u32((t_ns % 1_000_000_000) as u32);
    }

    pub fn into_bytes(self) -> Vec<u8> {
        self.bytes
    }
}

impl Default for CdrWriter {
    fn default() -> Self {
        Self::new()
    }
}

/// `sensor_msgs/msg/JointState`: position rad, velocity rad/s, effort N m, stamped `t_ns`.
pub fn joint_state(
    t_ns: u64,
    frame_id: &str,
    names: &[String],
    position: &[f64],
    velocity: &[f64],
    effort: &[f64],
) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.time(t_ns);
    w.string(frame_id);
    w.strings(names);
    w.f64s(position);
    w.f64s(velocity);
    w.f64s(effort);
    w.into_bytes()
}

/// `armhil_msgs/msg/Reference` (see [`REFERENCE_SCHEMA`]).
pub fn reference(q_des: &[f64], qd_des: &[f64], qdd_des: &[f64], error: &[f64]) -> Vec<u8> {
    let mut w = CdrWriter::new();
    for values in [q_des, qd_des, qdd_des, error] {
        w.f64s(values);
    }
    w.into_bytes()
}

/// `armhil_msgs/msg/Timing` (see [`TIMING_SCHEMA`]): the four durations in µs, then the flags.
pub fn timing(durations_us: [f64; 4], missed: bool, faulted: bool) -> Vec<u8> {
    let mut w = CdrWriter::new();
    for v in durations_us {
        w.f64(v);
    }
    w.bool(missed);
    w.bool(faulted);
    w.into_bytes()
}

/// `std_msgs/msg/String`.
pub fn string_message(data: &str) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.string(data);
    w.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_state_layout_is_cdr() {
        let names = vec!["j1".to_string()];
        let bytes = joint_state(1_500_000_000, "", &names, &[1.0], &[2.0], &[3.0]);
        assert_eq!(bytes[..4], ENCAPSULATION);
        let body = &bytes[4..];
        assert_eq!(body[0..4], 1i32.to_le_bytes()); // sec
        assert_eq!(body[4..8], 500_000_000u32.to_le_bytes()); // nanosec
        assert_eq!(body[8..12], 1u32.to_le_bytes()); // frame_id "" = NUL only
        assert_eq!(body[12], 0);
        // name: count at 16 (aligned), "j1\0" length 3 at 20, bytes 24..27
        assert_eq!(body[16..20], 1u32.to_le_bytes());
        assert_eq!(body[20..24], 3u32.to_le_bytes());
        assert_eq!(&body[24..27], b"j1\0");
        // position: count at 28, doubles aligned to 8 at 32
        assert_eq!(body[28..32], 1u32.to_le_bytes());
        assert_eq!(body[32..40], 1.0f64.to_le_bytes());
        // velocity: count at 40, value at 48
        assert_eq!(body[40..44], 1u32.to_le_bytes());
        assert_eq!(body[48..56], 2.0f64.to_le_bytes());
        assert_eq!(body[64..72], 3.0f64.to_le_bytes());
        assert_eq!(body.len(), 72);
    }

    #[test]
    fn reference_and_timing_layouts_are_cdr() {
        let bytes = reference(&[1.0], &[2.0], &[3.0, 4.0], &[]);
        let body = &bytes[4..];
        // q_des: count at 0, the double aligned to 8; qd_des: count at 16, value at 24
        assert_eq!(body[0..4], 1u32.to_le_bytes());
        assert_eq!(body[8..16], 1.0f64.to_le_bytes());
        assert_eq!(body[16..20], 1u32.to_le_bytes());
        assert_eq!(body[24..32], 2.0f64.to_le_bytes());
        // qdd_des: two at 40 and 48; error: an empty sequence (its count only) at 56
        assert_eq!(body[32..36], 2u32.to_le_bytes());
        assert_eq!(body[48..56], 4.0f64.to_le_bytes());
        assert_eq!(body[56..60], 0u32.to_le_bytes());
        assert_eq!(body.len(), 60);

        let bytes = timing([1.5, f64::NAN, 3.0, 4.0], true, false);
        let body = &bytes[4..];
        assert_eq!(body[0..8], 1.5f64.to_le_bytes());
        assert!(f64::from_le_bytes(body[8..16].try_into().unwrap()).is_nan());
        assert_eq!(body[24..32], 4.0f64.to_le_bytes());
        assert_eq!(body[32..], [1, 0]);
    }
}
