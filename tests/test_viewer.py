"""``neatnc view`` for real: MuJoCo's viewer under Xvfb, checked on a screenshot.

Skipped, saying why, where Xvfb (Debian package ``xvfb``) is absent. The screenshot is taken
with ffmpeg's ``x11grab`` (imageio-ffmpeg's own ffmpeg)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from neatnc_mj.algos.neat.evolve import evolve
from neatnc_mj.algos.neat.spec import RunSpec

XVFB = shutil.which("Xvfb")
pytestmark = pytest.mark.skipif(XVFB is None, reason="Xvfb is not installed (apt-get install xvfb)")
W, H = 1024, 768


@pytest.fixture(scope="module")
def display():
    r, w = os.pipe()
    proc = subprocess.Popen(
        [XVFB, "-displayfd", str(w), "-screen", "0", f"{W}x{H}x24", "-nolisten", "tcp"],
        pass_fds=(w,),
        stderr=subprocess.DEVNULL,
    )
    os.close(w)
    with os.fdopen(r) as f:
        number = f.readline().strip()
    yield f":{number}"
    proc.terminate()
    proc.wait(10)


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("view") / "run"
    evolve(RunSpec("smaze", "neat-nc", generations=1, pop=4, seed=0), out, workers=1)
    return out


def _screenshot(display: str, path: Path) -> np.ndarray:
    import imageio_ffmpeg

    ffmpeg = imageio_ffmpeg.get_ffmpeg_exe()
    cmd = [ffmpeg, "-loglevel", "error", "-y", "-f", "x11grab", "-video_size", f"{W}x{H}"]
    subprocess.run([*cmd, "-i", display, "-frames:v", "1", str(path)], check=True, timeout=30)
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def _view(display: str, *args: str) -> subprocess.Popen:
    env = {**os.environ, "DISPLAY": display}
    env.pop("MUJOCO_GL", None)  # the viewer opens its own GLFW window
    return subprocess.Popen(
        [sys.executable, "-m", "neatnc_mj", "view", *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


@pytest.mark.parametrize(
    "live",
    [pytest.param(False, marks=pytest.mark.slow), True],  # 20 s each: replay in the slow set
    ids=["replay", "live"],
)
def test_viewer_shows_the_robot_and_its_path(display: str, run: Path, tmp_path: Path, live) -> None:
    proc = _view(display, str(run), "--seconds", "20", *(["--live"] if live else []))

    def parts(img: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r, g, b = img[..., 0], img[..., 1], img[..., 2]
        robot = (b > 150) & (r < 90) & (g > 60) & (g < 160)  # the blue chassis
        path = (r > 200) & (g > 90) & (g < 170) & (b < 80)  # the orange path
        floor = (r > 180) & (g > 180) & (b > 170)
        return robot, path, floor

    try:
        # a loaded machine starts the viewer late and draws slowly: look every 1.5 s from 5 s
        # on, until 18 s of its 20
        t0 = time.monotonic()
        time.sleep(5)
        while True:
            img = _screenshot(display, tmp_path / "shot.png")
            robot, path, floor = parts(img)
            done = floor.sum() > 50_000 and robot.sum() > 30 and path.sum() > 10
            if done or time.monotonic() - t0 > 18:
                break
            time.sleep(1.5)
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()  # never leave a viewer behind, whatever happened
        proc.wait()
    assert proc.returncode == 0, err
    assert floor.sum() > 50_000, "no maze floor on the screen"
    assert robot.sum() > 30, "the robot is not on the screen"
    assert path.sum() > 10, "no path drawn"


def test_without_a_display_one_line_points_to_render(run: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    p = subprocess.run(
        [sys.executable, "-m", "neatnc_mj", "view", str(run)],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert p.returncode == 2
    assert p.stderr.count("\n") == 1 and "neatnc render" in p.stderr
