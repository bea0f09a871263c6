"""The robot model of libarmhil.so (ctypes), for model-based controllers in Python."""

import ctypes
import os
from pathlib import Path

from . import wire

_Vec = ctypes.c_double * wire.JOINTS


def _library_path() -> str:
    env = os.environ.get("ARMHIL_LIB")
    if env:
        return env
    here = Path(__file__).resolve().parents[2]
    return str(here / "target" / "release" / "libarmhil.so")


class Model:
    """A 6-joint robot model; `path=None` loads the built-in IRB 120 (configs/irb120.toml)."""

    def __init__(self, path=None, library=None):
        self._lib = ctypes.CDLL(library or _library_path())
        self._lib.armhil_last_error.restype = ctypes.c_char_p
        self._handle = ctypes.c_void_p()
        arg = None if path is None else str(path).encode()
        rc = self._lib.armhil_model_load(arg, ctypes.byref(self._handle))
        if rc != 0:
            raise RuntimeError(f"armhil model: {self._lib.armhil_last_error().decode()}")

    def inverse_dynamics(self, q, qd, qdd):
        """tau = M(q) qdd + C(q, qd) qd + g(q), N m."""
        tau = _Vec()
        self._lib.armhil_model_inverse_dynamics(self._handle, _Vec(*q), _Vec(*qd), _Vec(*qdd), tau)
        return list(tau)

    def gravity(self, q):
        """g(q), N m."""
        tau = _Vec()
        self._lib.armhil_model_gravity(self._handle, _Vec(*q), tau)
        return list(tau)

    def __del__(self):
        if getattr(self, "_handle", None):
            self._lib.armhil_model_free(self._handle)
            self._handle = None
