"""The differential-drive robot: its figures and the network-output -> wheel-speed mapping."""

from __future__ import annotations

from pathlib import Path

import numpy as np

RADIUS = 0.10
"""Body radius (m), the paper's 10 px."""
WHEEL_RADIUS = 0.033
"""Wheel radius (m), TurtleBot3-like (``robot.xml``)."""
ROLLING_RADIUS = 0.03285
"""Effective rolling radius r (m) of a wheel resting on the floor: the sphere sinks 0.30 mm into
MuJoCo's soft floor and the contact point lies half way into it, so a wheel turning at w drives
at w x 0.03285 m (measured on the settled robot: ``tests/test_world.py``). The wheel-speed mapping
uses it, so a command of v drives at v."""
WHEEL_BASE = 0.13
"""Distance b between the wheel contact points (m): the wheels at y = +-0.065 m (``robot.xml``),
inside the 0.10 m body radius."""
V_MAX = 0.30
"""Top linear speed (m/s): the paper's 3 px per 0.1 s step."""
OMEGA_MAX = 1.2
"""Top yaw rate (rad/s): the paper's 0.12 rad per step."""
SENSOR_HEIGHT = 0.13
"""Height (m) of the rangefinder sites and of the ray fan, above the wheels."""
RADAR_RANGE = 1.0
"""Range (m) that normalises a radar reading."""
N_RADAR = 8


def asset_dir() -> Path:
    """The folder holding the MJCF assets, in a source checkout or an installed wheel."""
    pkg = Path(__file__).resolve().parent.parent
    for cand in (pkg / "assets" / "mjcf", pkg.parent / "assets" / "mjcf"):
        if (cand / "robot.xml").is_file():
            return cand
    raise FileNotFoundError(
        "neatnc_mj: cannot find assets/mjcf/robot.xml; reinstall the package (pip install .)"
    )


def robot_xml_path() -> Path:
    """Path of the hand-written robot MJCF."""
    return asset_dir() / "robot.xml"


def commands(actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Network outputs (n, 2) in [-1, 1] (angular, linear) -> (v m/s, omega rad/s).

    ``omega = OMEGA_MAX * clip(out0, -1, 1)``; ``v = V_MAX * clip((out1 + 1) / 2, 0, 1)``: no
    reverse, as in the paper.
    """
    a = np.asarray(actions, dtype=np.float64)
    omega = OMEGA_MAX * np.clip(a[..., 0], -1.0, 1.0)
    v = V_MAX * np.clip((a[..., 1] + 1.0) * 0.5, 0.0, 1.0)
    return v, omega


def wheel_speeds(v: np.ndarray, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(v, omega) -> left and right wheel angular speeds (rad/s)."""
    half = omega * (WHEEL_BASE / 2.0)
    return (v - half) / ROLLING_RADIUS, (v + half) / ROLLING_RADIUS
