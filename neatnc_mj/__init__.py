"""NEAT-NC in MuJoCo: navigation-cell neuroevolution for a differential-drive robot.

The package is built in floors, one folder each (``FLOORS``); ``tests/test_house.py`` holds them
to their rules and ``scripts/module_table.py`` lists them in the README.
"""

import os as _os
import sys as _sys

FLOORS = ("core", "world", "physics", "task", "viz", "envs", "runs", "algos", "studies", "cli")
"""The package's floors, lowest first: a module imports only its own floor and those below it."""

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
