"""The armhil wire, ABI v2 (src/wire/mod.rs, docs/wire.md): ctypes mirrors of the samples,
laid out as include/armhil.h's armhil_state and armhil_torque."""

import ctypes

ABI_VERSION = 2
# The arrays' size; a sample's `joints` says how many entries count (the plant's arm).
MAX_JOINTS = 16

FLAG_RUNNING = 1
FLAG_FAULTED = 2
FLAG_STOPPING = 4
FLAG_LOCKSTEP = 8
FLAG_HANDSHAKE = 16


class StateSample(ctypes.Structure):
    """armhil.StateSample.v2 (296 bytes): the plant's state at the start of period `seq`."""

    _fields_ = [
        ("abi_version", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),
        ("seq", ctypes.c_uint64),
        ("sim_time_s", ctypes.c_double),
        ("publish_time_ns", ctypes.c_uint64),
        ("joints", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
        ("q", ctypes.c_double * MAX_JOINTS),
        ("qd", ctypes.c_double * MAX_JOINTS),
    ]

    @staticmethod
    def type_name() -> str:
        return "armhil.StateSample.v2"

    def positions(self) -> list:
        """The `joints` measured positions, rad."""
        return list(self.q)[: min(self.joints, MAX_JOINTS)]

    def velocities(self) -> list:
        """The `joints` measured velocities, rad/s."""
        return list(self.qd)[: min(self.joints, MAX_JOINTS)]


class TorqueSample(ctypes.Structure):
    """armhil.TorqueSample.v2 (168 bytes): the answer to the state with the same `seq`."""

    _fields_ = [
        ("abi_version", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),
        ("seq", ctypes.c_uint64),
        ("publish_time_ns", ctypes.c_uint64),
        ("compute_time_ns", ctypes.c_uint64),
        ("joints", ctypes.c_uint32),
        ("bridge_wait_us", ctypes.c_uint32),
        ("tau", ctypes.c_double * MAX_JOINTS),
    ]

    @staticmethod
    def type_name() -> str:
        return "armhil.TorqueSample.v2"


assert ctypes.sizeof(StateSample) == 296 and ctypes.sizeof(TorqueSample) == 168
