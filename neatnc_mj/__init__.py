"""NEAT-NC in MuJoCo: navigation-cell neuroevolution for a differential-drive robot."""

import os as _os
import sys as _sys

# Headless rendering: MuJoCo picks its OpenGL backend when it is first imported, so choose EGL
# here, before any module of the package imports mujoco, unless a display or a choice exists.
if _sys.platform.startswith("linux") and not {"DISPLAY", "MUJOCO_GL"} & set(_os.environ):
    _os.environ.setdefault("MUJOCO_GL", "egl")

try:
    from importlib.metadata import PackageNotFoundError as _NotFound
    from importlib.metadata import version as _version

    __version__ = _version("neatnc-mj")
except _NotFound:  # a source tree that is not installed
    __version__ = "0.0.0+unknown"

from neatnc_mj.envs.registration import register_envs as _register_envs  # noqa: E402

_register_envs()
