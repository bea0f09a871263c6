"""armhil for Python: write a controller for a running armhil-plant (a thin layer over
libarmhil.so; see python/README.md for where it is found).

    from armhil import Client
    with Client("default") as c:
        while (s := c.wait_state()) is not None:  # None: the plant is gone
            c.send_torque(s.seq, my_law(s.sim_time_s, s.positions(), s.velocities()))
            if s.flags & FLAG_STOPPING:
                break
"""

from .client import ArmhilError, Client
from .model import Model
from .wire import (
    ABI_VERSION,
    FLAG_FAULTED,
    FLAG_LOCKSTEP,
    FLAG_RUNNING,
    FLAG_STOPPING,
    MAX_JOINTS,
    StateSample,
    TorqueSample,
)

__all__ = [
    "ABI_VERSION",
    "ArmhilError",
    "Client",
    "FLAG_FAULTED",
    "FLAG_LOCKSTEP",
    "FLAG_RUNNING",
    "FLAG_STOPPING",
    "MAX_JOINTS",
    "Model",
    "StateSample",
    "TorqueSample",
]
