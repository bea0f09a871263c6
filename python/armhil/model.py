"""The robot model of libarmhil.so (ctypes), for model-based controllers in Python."""

import ctypes

from . import _library


class Model:
    """A robot model of any joint count (`dof`): `path` is a robot description (TOML or URDF);
    None loads the built-in IRB 120 (configs/irb120.toml). `library`: the path of
    libarmhil.so (default: see armhil._library.candidates)."""

    def __init__(self, path=None, library=None):
        self._lib = _library.load(library)
        self._handle = ctypes.c_void_p()
        arg = None if path is None else str(path).encode()
        rc = self._lib.armhil_model_load(arg, ctypes.byref(self._handle))
        self._check(rc)
        self.dof = self._lib.armhil_model_dof(self._handle)
        self._vec = ctypes.c_double * self.dof

    def _vector(self, values):
        if len(values) != self.dof:
            raise ValueError(f"expected {self.dof} values (one per joint), got {len(values)}")
        return self._vec(*values)

    def inverse_dynamics(self, q, qd, qdd):
        """tau = M(q) qdd + C(q, qd) qd + g(q), N m."""
        tau = self._vec()
        self._check(
            self._lib.armhil_model_inverse_dynamics(
                self._handle, self._vector(q), self._vector(qd), self._vector(qdd), tau
            )
        )
        return list(tau)

    def gravity(self, q):
        """g(q), N m."""
        tau = self._vec()
        self._check(self._lib.armhil_model_gravity(self._handle, self._vector(q), tau))
        return list(tau)

    def _check(self, rc):
        if rc != 0:
            raise RuntimeError(f"armhil model: {_library.last_error(self._lib)}")

    def __del__(self):
        if getattr(self, "_handle", None):
            self._lib.armhil_model_free(self._handle)
            self._handle = None
