"""Finds and loads libarmhil.so (the C API of include/armhil.h) once per process, with every
function's argument and result types declared."""

import ctypes
import os
from pathlib import Path

_LIBRARY_NAME = "libarmhil.so"
_loaded = {}


def candidates():
    """Where libarmhil.so is looked for, in order: $ARMHIL_LIB (the file itself), the
    target/release of the checkout this module lives in (`PYTHONPATH=python`), then
    target/release in the current folder or any folder above it (after `pip install ./python`,
    run from the repository)."""
    env = os.environ.get("ARMHIL_LIB")
    if env:
        return [Path(env)]
    found = [Path(__file__).resolve().parents[2] / "target" / "release" / _LIBRARY_NAME]
    here = Path.cwd().resolve()
    found += [folder / "target" / "release" / _LIBRARY_NAME for folder in (here, *here.parents)]
    return found


def _declare(lib):
    c_client, c_model = ctypes.c_void_p, ctypes.c_void_p
    p_double = ctypes.POINTER(ctypes.c_double)
    signatures = {
        "armhil_last_error": ([], ctypes.c_char_p),
        "armhil_abi_version": ([], ctypes.c_uint32),
        "armhil_connect": ([ctypes.c_char_p, ctypes.c_char_p, ctypes.POINTER(c_client)], ctypes.c_int),
        "armhil_wait_state": ([c_client, ctypes.c_uint64, ctypes.c_void_p], ctypes.c_int),
        "armhil_send_torque": ([c_client, ctypes.c_uint64, p_double, ctypes.c_uint64], ctypes.c_int),
        "armhil_plant_alive": ([c_client], ctypes.c_int),
        "armhil_disconnect": ([c_client], None),
        "armhil_model_load": ([ctypes.c_char_p, ctypes.POINTER(c_model)], ctypes.c_int),
        "armhil_model_dof": ([c_model], ctypes.c_int),
        "armhil_model_inverse_dynamics": ([c_model, p_double, p_double, p_double, p_double], ctypes.c_int),
        "armhil_model_gravity": ([c_model, p_double, p_double], ctypes.c_int),
        "armhil_model_free": ([c_model], None),
    }
    for name, (args, result) in signatures.items():
        function = getattr(lib, name)
        function.argtypes = args
        function.restype = result
    return lib


def load(path=None):
    """libarmhil.so from `path`, or the first of `candidates()` that exists."""
    if path is None:
        tried = candidates()
        path = next((p for p in tried if p.is_file()), None)
        if path is None:
            listed = "\n  ".join(str(p) for p in tried[:3]) + ("\n  ..." if len(tried) > 3 else "")
            raise OSError(
                f"armhil: {_LIBRARY_NAME} not found; looked at\n  {listed}\n"
                "build it with `cargo build --release` in the armhil repository, or set ARMHIL_LIB "
                "to its path"
            )
    key = str(Path(path).resolve())
    if key not in _loaded:
        _loaded[key] = _declare(ctypes.CDLL(key))
    return _loaded[key]


def last_error(lib) -> str:
    message = lib.armhil_last_error()
    return message.decode(errors="replace") if message else ""
