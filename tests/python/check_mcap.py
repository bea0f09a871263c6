"""Reads RUN_DIR/run.mcap with the `mcap`, `mcap-ros2-support` and `mcap-protobuf-support`
packages and checks it
against RUN_DIR/trajectory.csv: schemas and encodings, one message per CSV row on every
per-tick topic, log times = simulated time, and every value equal to the CSV's (parsed back to
the same double). Prints one JSON line with what it counted; exits 1 with the first mismatch.

With LAYOUT (a Foxglove layout file), also checks that every topic and message path the
layout shows exists in this recording (first message of each topic).

Usage: check_mcap.py RUN_DIR (hil|sim) [LAYOUT]"""
import csv
import json
import math
import sys
from pathlib import Path

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoders
from mcap_ros2.decoder import DecoderFactory as Ros2Decoders

run_dir, kind = Path(sys.argv[1]), sys.argv[2]


def fail(message):
    print(f"check_mcap: {message}", file=sys.stderr)
    sys.exit(1)


def same(a, b, what):
    """Equal doubles (NaN matches NaN)."""
    if not (a == b or (math.isnan(a) and math.isnan(b))):
        fail(f"{what}: mcap {b!r} != csv {a!r}")


with open(run_dir / "trajectory.csv") as f:
    lines = [l for l in f if not l.startswith("#")]
rows = list(csv.DictReader(lines))
header = list(rows[0].keys())
dof = sum(1 for h in header if h.startswith("qd") and h[2:].isdigit())
with_reference = "q1_des" in header

expected = {
    "/joint_states": ("cdr", "sensor_msgs/msg/JointState", "ros2msg"),
    "/tf": ("protobuf", "foxglove.FrameTransforms", "protobuf"),
    "/armhil/scene": ("protobuf", "foxglove.SceneUpdate", "protobuf"),
    "/robot_description": ("cdr", "std_msgs/msg/String", "ros2msg"),
}
if with_reference:
    expected["/armhil/reference"] = ("cdr", "armhil_msgs/msg/Reference", "ros2msg")
if kind == "hil":
    expected["/armhil/timing"] = ("cdr", "armhil_msgs/msg/Timing", "ros2msg")
per_tick = [t for t in expected if t not in ("/armhil/scene", "/robot_description")]

FACTORIES = [Ros2Decoders(), ProtobufDecoders()]
DECODERS = {}


def decode(schema, channel, message):
    """The message decoded by its schema."""
    if channel.id not in DECODERS:
        found = (f.decoder_for(channel.message_encoding, schema) for f in FACTORIES)
        DECODERS[channel.id] = next((d for d in found if d is not None), None)
        if DECODERS[channel.id] is None:
            fail(f"no decoder for {channel.topic} ({channel.message_encoding}, {schema.name})")
    return DECODERS[channel.id](message.data)


with open(run_dir / "run.mcap", "rb") as f:
    reader = make_reader(f)
    summary = reader.get_summary()
    counts = {}
    for cid, channel in summary.channels.items():
        schema = summary.schemas[channel.schema_id]
        got = (channel.message_encoding, schema.name, schema.encoding)
        if channel.topic in expected and got != expected[channel.topic]:
            fail(f"{channel.topic}: {got} != {expected[channel.topic]}")
        counts[channel.topic] = summary.statistics.channel_message_counts.get(cid, 0)
    for topic in expected:
        if topic not in counts:
            fail(f"no channel {topic}; has {sorted(counts)}")
    for topic in per_tick:
        if counts[topic] != len(rows):
            fail(f"{topic}: {counts[topic]} messages, trajectory.csv has {len(rows)} rows")
    for topic in ("/armhil/scene", "/robot_description"):
        if counts[topic] != 1:
            fail(f"{topic}: {counts[topic]} messages (one expected)")
    attachments = [a.name for a in reader.iter_attachments()]
    if "armhil_model.urdf" not in attachments:
        fail(f"no URDF attachment: {attachments}")

    index = {topic: 0 for topic in per_tick}
    first = {}
    names = None
    events = []
    for schema, channel, message in reader.iter_messages(log_time_order=True):
        topic = channel.topic
        decoded = decode(schema, channel, message)
        if topic == "/armhil/events":
            events.append((message.log_time, decoded.level, decoded.message))
            continue
        if topic in ("/armhil/reference", "/armhil/timing") and topic not in first:
            first[topic] = {k: getattr(decoded, k) for k in decoded.__slots__}
        if topic not in index:
            continue
        row = rows[index[topic]]
        index[topic] += 1
        t_ns = round(float(row["t"]) * 1e9)
        if message.log_time != t_ns:
            fail(f"{topic} message {index[topic]}: log time {message.log_time} != t {t_ns}")
        col = lambda name: float(row[name])
        if topic == "/joint_states":
            if decoded.header.stamp.sec * 10**9 + decoded.header.stamp.nanosec != t_ns:
                fail(f"joint state stamp {decoded.header.stamp} at t {row['t']}")
            names = names or list(decoded.name)
            if len(decoded.name) != dof:
                fail(f"{len(decoded.name)} joint names for {dof} joints")
            for i in range(dof):
                same(col(f"q{i+1}"), decoded.position[i], f"t={row['t']} q{i+1}")
                same(col(f"qd{i+1}"), decoded.velocity[i], f"t={row['t']} qd{i+1}")
                same(col(f"tau{i+1}"), decoded.effort[i], f"t={row['t']} tau{i+1}")
        elif topic == "/tf":
            frames = [(x.parent_frame_id, x.child_frame_id) for x in decoded.transforms]
            chain = ["base"] + [f"link{i+1}" for i in range(dof)] + ["tool"]
            if frames != list(zip(chain, chain[1:])):
                fail(f"tf tree {frames}")
            for x in decoded.transforms:
                r = x.rotation
                if abs(r.x**2 + r.y**2 + r.z**2 + r.w**2 - 1.0) > 1e-9:
                    fail(f"not a unit quaternion: {r}")
        elif topic == "/armhil/reference":
            m = decoded
            for name, values in (("q_des", m.q_des), ("qd_des", m.qd_des),
                                 ("qdd_des", m.qdd_des), ("error", m.error)):
                if len(values) != dof:
                    fail(f"t={row['t']}: {len(values)} entries of {name} for {dof} joints")
            for i in range(dof):
                same(col(f"q{i+1}_des"), m.q_des[i], f"t={row['t']} q{i+1}_des")
                same(col(f"qd{i+1}_des"), m.qd_des[i], f"t={row['t']} qd{i+1}_des")
                same(col(f"qdd{i+1}_des"), m.qdd_des[i], f"t={row['t']} qdd{i+1}_des")
                same(col(f"e{i+1}"), m.error[i], f"t={row['t']} e{i+1}")
        elif topic == "/armhil/timing":
            m = decoded
            same(col("rtt_us"), m.round_trip_us, f"t={row['t']} rtt_us")
            if int(row["missed"]) != int(m.missed) or int(row["faulted"]) != int(m.faulted):
                fail(f"t={row['t']}: flags missed {m.missed} faulted {m.faulted} vs csv "
                     f"missed {row['missed']} faulted {row['faulted']}")

if len(sys.argv) > 3:
    import re
    layout = json.loads(Path(sys.argv[3]).read_text())
    fields = {"/joint_states": {"position": dof, "velocity": dof, "effort": dof}}
    for topic, m in first.items():
        fields[topic] = {k: (len(v) if isinstance(v, (list, tuple)) else None)
                         for k, v in m.items()}
    shown = 0
    for panel_id, config in layout["configById"].items():
        for path in config.get("paths", []):
            m = re.fullmatch(r"(/[\w/]+)\.(\w+)(?:\[(\d+)\])?", path["value"])
            if m is None:
                fail(f"layout {panel_id}: cannot read path {path['value']!r}")
            topic, field, i = m.group(1), m.group(2), m.group(3)
            if field not in fields.get(topic, {}):
                fail(f"layout {panel_id}: {topic}.{field} is not in the recording")
            if i is not None and int(i) >= (fields[topic][field] or 0):
                fail(f"layout {panel_id}: {path['value']} is past the {fields[topic][field]} entries")
            shown += 1
        for topic in list(config.get("topics", {})) + [config.get("topicToRender")]:
            if topic is not None and topic not in counts:
                fail(f"layout {panel_id}: topic {topic} is not in the recording")
    if shown < 10:
        fail(f"the layout shows only {shown} paths")

missed = sum(int(r.get("missed", 0)) for r in rows)
misses_logged = sum(1 for e in events if "deadline missed" in e[2])
if kind == "hil" and misses_logged != missed:
    fail(f"{misses_logged} miss events, trajectory.csv has {missed} missed rows")
print(json.dumps({
    "rows": len(rows), "dof": dof, "counts": counts, "names": names, "missed": missed,
    "events": [e[2] for e in events if "deadline missed" not in e[2]],
}))
