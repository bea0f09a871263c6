"""A controller's side of the wire in pure Python, on the iceoryx2==0.10.0 wheel."""

import ctypes
import os
import time

import iceoryx2 as iox

from . import wire


def _variant(error):
    """The enum variant of an iceoryx2 error: the Python binding raises one exception class per
    Rust error enum, with the variant (``Debug`` form) as its only argument."""
    return error.args[0] if error.args else None


class ArmhilError(RuntimeError):
    """Setting up or using the wire failed; the message says what and where."""


def _config(domain: str):
    config = iox.config.default()
    config.global_cfg.prefix = iox.FileName.new(domain)
    return config


# Silence after which wait_state() asks whether a plant it has seen is still alive (the node
# list costs 0.2 to 2.5 ms: not every period), s.
PLANT_CHECK_AFTER_S = 0.1


class Client:
    """Connects to the plant on `prefix` (iceoryx2 `domain`; None: $ARMHIL_DOMAIN, else
    iceoryx2's default) as its controller. The plant may start before or after.

    `wait_state()` returns each new state (handshakes are answered here); answer it with
    `send_torque(state.seq, tau)` before the plant's deadline (500 us by default)."""

    def __init__(self, prefix: str, domain: str = None):
        iox.set_log_level_from_env_or(iox.LogLevel.Error)
        self.prefix = prefix
        self.domain = domain or os.environ.get("ARMHIL_DOMAIN") or wire.DEFAULT_DOMAIN
        self._config = _config(self.domain)
        names = wire.service_names(prefix)
        try:
            self._node = (
                iox.NodeBuilder.new()
                .name(iox.NodeName.new(wire.controller_node_name(prefix)))
                .config(self._config)
                .signal_handling_mode(iox.SignalHandlingMode.Disabled)
                .create(iox.ServiceType.Ipc)
            )
            self._node.try_cleanup_dead_nodes()
        except Exception as e:  # iceoryx2 raises its own exception types
            raise ArmhilError(f"cannot create iceoryx2 node: {e!r}") from e
        state = self._pubsub(names["state"], wire.StateSample, wire.MAX_STATE_PUBLISHERS)
        torque = self._pubsub(names["torque"], wire.TorqueSample, wire.MAX_TORQUE_PUBLISHERS)
        state_ready = self._event(names["state_ready"])
        torque_ready = self._event(names["torque_ready"])
        try:
            self._torque_publisher = torque.publisher_builder().create()
        except iox.PublisherCreateError as e:
            if _variant(e) == "ExceedsMaxSupportedPublishers":
                raise ArmhilError(f"another controller is already connected on prefix {prefix!r}") from e
            raise ArmhilError(f"cannot create the torque publisher on {names['torque']}: {e!r}") from e
        except Exception as e:  # iceoryx2 raises its own exception types
            raise ArmhilError(f"cannot create the torque publisher on {names['torque']}: {e!r}") from e
        self._torque_notifier = (
            torque_ready.notifier_builder().default_event_id(iox.EventId.new(wire.EVENT_SAMPLE_READY)).create()
        )
        self._state_subscriber = state.subscriber_builder().create()
        self._state_listener = state_ready.listener_builder().create()
        self._last_seq = None
        self._plant_seen = False
        self._last_state_time = time.monotonic()
        self._last_check_time = self._last_state_time

    def _pubsub(self, name, payload, max_publishers):
        try:
            return (
                self._node.service_builder(iox.ServiceName.new(name))
                .publish_subscribe(payload)
                .subscriber_max_buffer_size(wire.SUBSCRIBER_BUFFER)
                .history_size(wire.HISTORY)
                .max_publishers(max_publishers)
                .max_subscribers(wire.MAX_SUBSCRIBERS)
                .max_nodes(wire.MAX_NODES)
                .open_or_create()
            )
        except iox.PublishSubscribeOpenOrCreateError as e:
            if _variant(e) == "PublishSubscribeOpenError(IncompatibleTypes)":
                raise ArmhilError(
                    f"service {name} exists with an incompatible payload (expected {payload.type_name()}, "
                    f"{ctypes.sizeof(payload)} bytes): is a peer of another armhil wire version using this "
                    f"prefix? ({e!r})"
                ) from e
            raise ArmhilError(f"cannot open or create service {name}: {e!r}") from e
        except Exception as e:  # iceoryx2 raises its own exception types
            raise ArmhilError(f"cannot open or create service {name}: {e!r}") from e

    def _event(self, name):
        try:
            return (
                self._node.service_builder(iox.ServiceName.new(name))
                .event()
                .max_notifiers(wire.MAX_EVENT_PORTS)
                .max_listeners(wire.MAX_EVENT_PORTS)
                .max_nodes(wire.MAX_NODES)
                .event_id_max_value(wire.EVENT_PEER_DEAD)
                .notifier_dead_event(iox.EventId.new(wire.EVENT_PEER_DEAD))
                .disable_notifier_created_event()
                .disable_notifier_dropped_event()
                .open_or_create()
            )
        except Exception as e:
            raise ArmhilError(f"cannot open or create service {name}: {e!r}") from e

    def _publish(self, sample: wire.TorqueSample):
        sample.publish_time_ns = time.monotonic_ns()
        self._torque_publisher.send_copy(sample)
        self._torque_notifier.notify()

    def wait_state(self, timeout_s: float = None):
        """The newest state after the last one returned.

        Returns None when the plant is gone: a plant published on this prefix and its process
        died or left (checked after 100 ms of silence). While the plant has not started yet,
        or is alive, it waits; with `timeout_s` it raises TimeoutError after that long. A
        state with FLAG_STOPPING is the last of the run: answer it, then stop."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while True:
            newest = None
            handshake = None
            while True:
                sample = self._state_subscriber.receive()
                if sample is None:
                    break
                s = wire.StateSample.from_buffer_copy(sample.payload().contents)
                self._plant_seen = True
                if s.flags & wire.FLAG_HANDSHAKE:
                    handshake = (s.seq, s.joints)
                elif (self._last_seq is None or s.seq > self._last_seq) and (newest is None or s.seq > newest.seq):
                    newest = s
            if handshake is not None:
                seq, joints = handshake
                self._publish(wire.TorqueSample(abi_version=wire.ABI_VERSION, seq=seq, joints=joints))
            if newest is not None:
                if newest.abi_version != wire.ABI_VERSION:
                    raise ArmhilError(
                        f"the plant speaks wire ABI {newest.abi_version} but this module speaks {wire.ABI_VERSION}"
                    )
                self._last_seq = newest.seq
                self._last_state_time = time.monotonic()
                return newest
            if self._plant_gone():
                return None
            now = time.monotonic()
            if deadline is not None and now >= deadline:
                raise TimeoutError(f"no state from the plant on prefix {self.prefix!r} within {timeout_s} s")
            wait = PLANT_CHECK_AFTER_S if deadline is None else min(deadline - now, PLANT_CHECK_AFTER_S)
            self._state_listener.timed_wait(iox.Duration.from_secs_f64(wait))

    def _plant_gone(self) -> bool:
        now = time.monotonic()
        if (
            not self._plant_seen
            or now - self._last_state_time < PLANT_CHECK_AFTER_S
            or now - self._last_check_time < PLANT_CHECK_AFTER_S
        ):
            return False
        self._last_check_time = now
        if self.plant_alive():
            return False
        self._node.try_cleanup_dead_nodes()
        return True

    def send_torque(self, seq: int, tau, compute_time_ns: int = 0):
        """Answers state `seq` with `tau`, one torque per joint of the plant's arm (its
        `joints`), N m."""
        if not 1 <= len(tau) <= wire.MAX_JOINTS:
            raise ArmhilError(f"tau has {len(tau)} values; a torque carries 1 to {wire.MAX_JOINTS}")
        sample = wire.TorqueSample(
            abi_version=wire.ABI_VERSION, seq=seq, compute_time_ns=compute_time_ns, joints=len(tau)
        )
        for i, value in enumerate(tau):
            sample.tau[i] = float(value)
        self._publish(sample)

    def plant_alive(self) -> bool:
        """True if the plant's process is alive (slow: not every period)."""
        name = wire.plant_node_name(self.prefix)
        for state in iox.Node.list(iox.ServiceType.Ipc, self._config):
            view = state[0] if type(state).__name__ in ("Alive", "Dead") else None
            details = view.details if view is not None else None
            if details is not None and details.name.as_str() == name and type(state).__name__ == "Alive":
                return True
        return False

    def close(self):
        for attr in ("_state_listener", "_state_subscriber", "_torque_notifier", "_torque_publisher"):
            port = getattr(self, attr, None)
            if port is not None:
                port.delete()
        self._node = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
