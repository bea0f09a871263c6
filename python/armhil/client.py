"""A controller's side of the wire: a thin ctypes layer over libarmhil.so (include/armhil.h),
so that Python runs the very handshake, seq, timeout and liveness code of the C library and
the Rust API. No iceoryx2 wheel is needed."""

import ctypes
import time

from . import _library, wire

OK = 0
TIMEOUT = 1
E_INVALID_ARGUMENT = -1
E_INCOMPATIBLE = -2
E_CONNECT = -3
E_SECOND_CONTROLLER = -4
E_SEND = -5
E_PLANT_GONE = -7

# Longest single wait inside libarmhil, s: a Ctrl-C (KeyboardInterrupt) is seen at least this
# often while wait_state() waits.
WAIT_SLICE_S = 0.1


class ArmhilError(RuntimeError):
    """Setting up or using the wire failed; the message says what and where, `code` is the
    ARMHIL_E_* code of include/armhil.h."""

    def __init__(self, message: str, code: int = E_INVALID_ARGUMENT):
        super().__init__(message)
        self.code = code


class Client:
    """Connects to the plant on `prefix` (iceoryx2 `domain`; None: $ARMHIL_DOMAIN, else
    iceoryx2's default) as its controller. The plant may start before or after. `library`:
    the path of libarmhil.so (default: see armhil._library.candidates).

    `wait_state()` returns each new state (handshakes are answered inside libarmhil); answer
    it with `send_torque(state.seq, tau)` before the plant's deadline (500 us by default)."""

    def __init__(self, prefix: str, domain: str = None, library=None):
        self.prefix = prefix
        self._lib = _library.load(library)
        self._handle = ctypes.c_void_p()
        rc = self._lib.armhil_connect(
            None if domain is None else domain.encode(), prefix.encode(), ctypes.byref(self._handle)
        )
        if rc != OK:
            self._handle = ctypes.c_void_p()
            raise self._error(rc)
        self._joints = 0
        self._tau = (ctypes.c_double * wire.MAX_JOINTS)()

    def _error(self, rc: int) -> ArmhilError:
        return ArmhilError(_library.last_error(self._lib) or f"libarmhil returned {rc}", rc)

    def wait_state(self, timeout_s: float = None):
        """The newest state after the last one returned (a wire.StateSample).

        Returns None when the plant is gone: a plant published on this prefix and its process
        died or left (checked after 100 ms of silence). While the plant has not started yet,
        or is alive, it waits; with `timeout_s` it raises TimeoutError after that long. A
        state with FLAG_STOPPING is the last of the run: answer it, then stop."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        state = wire.StateSample()
        while True:
            wait = WAIT_SLICE_S if deadline is None else min(max(deadline - time.monotonic(), 0.0), WAIT_SLICE_S)
            rc = self._lib.armhil_wait_state(self._handle, int(wait * 1e6), ctypes.byref(state))
            if rc == OK:
                self._joints = state.joints
                return state
            if rc == E_PLANT_GONE:
                return None
            if rc != TIMEOUT:
                raise self._error(rc)
            if deadline is not None and time.monotonic() >= deadline:
                raise TimeoutError(f"no state from the plant on prefix {self.prefix!r} within {timeout_s} s")

    def send_torque(self, seq: int, tau, compute_time_ns: int = 0):
        """Answers state `seq` with `tau`: one torque per joint of the plant's arm (`joints`
        of the states wait_state() returns), N m."""
        if self._joints == 0:
            raise ArmhilError("no state received yet: the joint count comes with the first state")
        if len(tau) != self._joints:
            raise ArmhilError(
                f"tau has {len(tau)} values but the plant's arm has {self._joints} joints (one torque per joint)"
            )
        for i, value in enumerate(tau):
            self._tau[i] = value
        rc = self._lib.armhil_send_torque(self._handle, seq, self._tau, compute_time_ns)
        if rc != OK:
            raise self._error(rc)

    def plant_alive(self) -> bool:
        """True if the plant's process is alive (slow: not every period)."""
        return self._lib.armhil_plant_alive(self._handle) == 1

    def close(self):
        """Disconnects (also on garbage collection; a second call does nothing)."""
        if getattr(self, "_handle", None):
            self._lib.armhil_disconnect(self._handle)
            self._handle = ctypes.c_void_p()

    __del__ = close

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
