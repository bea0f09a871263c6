"""A controller written from docs/wire.md alone, on the raw iceoryx2==0.10.0 wheel (no armhil
module): PD with per-joint gains scaled to the IRB 120's inertias (no gravity compensation, so
the arm sags). Usage: python3 raw_iceoryx2_controller.py PREFIX   (domain: $ARMHIL_DOMAIN)"""
import ctypes
import os
import sys
import time

import iceoryx2 as iox


class StateSample(ctypes.Structure):
    _fields_ = [("abi_version", ctypes.c_uint32), ("flags", ctypes.c_uint32), ("seq", ctypes.c_uint64),
                ("sim_time_s", ctypes.c_double), ("publish_time_ns", ctypes.c_uint64),
                ("joints", ctypes.c_uint32), ("reserved", ctypes.c_uint32),
                ("q", ctypes.c_double * 16), ("qd", ctypes.c_double * 16)]

    @staticmethod
    def type_name():  # iceoryx2 compares this name, the size and the alignment with the plant's
        return "armhil.StateSample.v2"


class TorqueSample(ctypes.Structure):
    _fields_ = [("abi_version", ctypes.c_uint32), ("flags", ctypes.c_uint32), ("seq", ctypes.c_uint64),
                ("publish_time_ns", ctypes.c_uint64), ("compute_time_ns", ctypes.c_uint64),
                ("joints", ctypes.c_uint32), ("bridge_wait_us", ctypes.c_uint32),
                ("tau", ctypes.c_double * 16)]

    @staticmethod
    def type_name():
        return "armhil.TorqueSample.v2"


prefix = sys.argv[1]
config = iox.config.default()
config.global_cfg.prefix = iox.FileName.new(os.environ.get("ARMHIL_DOMAIN") or "iox2_")
node = (iox.NodeBuilder.new().name(iox.NodeName.new(f"armhil-controller.{prefix}"))  # the plant
        .config(config).create(iox.ServiceType.Ipc))                                # checks it


def service(name):
    return node.service_builder(iox.ServiceName.new(f"armhil/{prefix}/{name}"))


def pubsub(name, payload):  # exactly the settings of wire.md's table, or the open fails
    return (service(name).publish_subscribe(payload).subscriber_max_buffer_size(4).history_size(0)
            .max_publishers(1).max_subscribers(4).max_nodes(8).open_or_create())


def event(name):
    return (service(name).event().max_notifiers(4).max_listeners(4).max_nodes(8).event_id_max_value(2)
            .notifier_dead_event(iox.EventId.new(2)).disable_notifier_created_event()
            .disable_notifier_dropped_event().open_or_create())


states = pubsub("state", StateSample).subscriber_builder().create()
torques = pubsub("torque", TorqueSample).publisher_builder().create()
state_ready = event("state_ready").listener_builder().create()
torque_ready = event("torque_ready").notifier_builder().default_event_id(iox.EventId.new(1)).create()
KP, KD = [400, 600, 300, 40, 30, 1], [40, 60, 25, 2, 1.5, 0.01]
silent_since = time.monotonic()
while time.monotonic() - silent_since < 10.0:  # this sketch gives up after 10 s of silence
    state_ready.timed_wait(iox.Duration.from_millis(100))
    newest = None
    while (sample := states.receive()) is not None:  # answer the newest state only
        newest = StateSample.from_buffer_copy(sample.payload().contents)
    if newest is None:
        continue
    silent_since = time.monotonic()
    if newest.joints != len(KP):  # these gains are the IRB 120's six
        sys.exit(f"the plant's arm has {newest.joints} joints, these gains are for {len(KP)}")
    answer = TorqueSample(abi_version=2, seq=newest.seq, publish_time_ns=time.monotonic_ns(),
                          joints=newest.joints)  # the plant's count, or it is not applied
    for i in range(newest.joints):  # a handshake state (flag 16) is answered like any other
        answer.tau[i] = -KP[i] * newest.q[i] - KD[i] * newest.qd[i]
    torques.send_copy(answer)
    torque_ready.notify()
    if newest.flags & 4:  # STOPPING: the last state of the run
        sys.exit(0)
sys.exit(3)
