"""The numpy twin of every compiled kernel, and a switch that runs a whole episode on them.

``neatnc_mj.physics.kernels`` promises numpy's numbers bit for bit. The kernels whose numpy function
lives on in the package (``occupancy.points_border(compiled=False)``,
``PopulationNet._activate(compiled=False)``, ``fitness.step_terms``, ``cells.encode_batch``)
use it; the others (wheel controls, divergence check, touch handling, pose, broadphase, end of
step, and the sensing kernels made of them) have their twin here, written as the numpy code
they replaced. ``plain_path(monkeypatch)`` swaps all of them in, so a test can run the same
episode both ways in one process, with the same MuJoCo: what it compares is the kernels, not a
MuJoCo release.
"""

from __future__ import annotations

import numpy as np
import pytest

from neatnc_mj.physics import kernels
from neatnc_mj.physics.sensing import cells
from neatnc_mj.physics.sensing.border import Geometry
from neatnc_mj.physics.sensing.occupancy import Occupancy
from neatnc_mj.task import fitness as fit
from neatnc_mj.task.popnet import PopulationNet


def wheel_controls(actions, running, omega_max, v_max, half_base, rolling, ctrl) -> None:
    a = actions[running]
    omega = omega_max * np.clip(a[:, 0], -1.0, 1.0)
    v = v_max * np.clip((a[:, 1] + 1.0) * 0.5, 0.0, 1.0)
    half = omega * half_base
    ctrl[:, :, 0] = ((v - half) / rolling)[:, None]
    ctrl[:, :, 1] = ((v + half) / rolling)[:, None]


def diverged(states, start, span) -> int:
    last = states[:, -1]
    bad = (np.abs(last[:, 0] - (start[:, 0] + span)) > 1e-9) | ~np.isfinite(last).all(1)
    return int(np.argmax(bad)) if bad.any() else -1


def keep_until_touch(states, sens, hit, running, state, collided) -> None:
    fired = sens[:, :, hit] > 0
    k = states.shape[1]
    first = np.where(fired.any(1), np.argmax(fired, 1), k)
    keep = first > 0
    state[running[keep]] = states[np.flatnonzero(keep), first[keep] - 1]
    collided[running] = first < k


def pose_parts(state, idx, qpos, qvel) -> np.ndarray:
    st = state[idx]
    w, x, y, z = (st[:, qpos + i] for i in range(3, 7))
    return np.stack(
        [
            st[:, qpos],
            st[:, qpos + 1],
            2.0 * (w * z + x * y),
            1.0 - 2.0 * (y * y + z * z),
            np.hypot(st[:, qvel], st[:, qvel + 1]),
        ]
    )


def may_touch(xy, walls, movers, radii, reach) -> np.ndarray:
    px, py = xy[:, :1], xy[:, 1:2]
    dx = np.maximum(np.maximum(walls[:, 0] - px, 0.0), px - walls[:, 2])
    dy = np.maximum(np.maximum(walls[:, 1] - py, 0.0), py - walls[:, 3])
    near = (dx * dx + dy * dy < reach * reach).any(1)
    if len(radii):
        d = np.hypot(px - movers[:, :, 0], py - movers[:, :, 1]) - radii
        near |= (d < reach).any(1)
    return near


def finish_step(running, pose, prev, path, collided, arrived, goal, arrive_dist, width, height):
    x, y = pose[running, 0], pose[running, 1]
    path[running] += 100.0 * np.hypot(x - prev[:, 0], y - prev[:, 1])
    collided[running] |= (x < 0) | (x > width) | (y < 0) | (y > height)
    near = np.hypot(x - goal[0], y - goal[1]) < arrive_dist
    arrived[running] = near & ~collided[running]


def running_agents(actions, collided, arrived, out) -> int:
    if not np.isfinite(actions).all():
        return -1
    run = np.flatnonzero(~(collided | arrived))
    out[: len(run)] = run
    return len(run)


def settle_step(states, sens, start, span, hit, running, state, collided, pose, prev) -> int:
    j = kernels.diverged(states, start, span)
    if j >= 0:
        return j
    prev[:] = pose[running, :2]
    kernels.keep_until_touch(states, sens, hit, running, state, collided)
    return -1


def store_poses(idx, poses, angles, speeds, clear, pose_out, speed_out, clear_out) -> None:
    poses[:, 2] = angles[: len(idx)]
    pose_out[idx], speed_out[idx], clear_out[idx] = poses, speeds, clear


def encode_trusted(poses, speeds, goal, radius, v_max=0.30):
    empty = np.zeros((len(poses), 0, 2))
    return cells.encode_batch(poses, speeds, goal, empty, radius=radius, v_max=v_max)


def sense_poses(
    state, idx, qpos, qvel, goal, walls, movers, radii, reach, far_radii, far,
    poses, atan_args, speeds, near, clear,
) -> None:  # fmt: skip
    x, y, num, den, speed = pose_parts(state, idx, qpos, qvel)
    n = len(idx)
    poses[:, 0], poses[:, 1] = x, y
    atan_args[0, :n], atan_args[1, :n] = num, den
    atan_args[0, n:], atan_args[1, n:] = goal[1] - y, goal[0] - x
    speeds[:] = speed
    near[:] = may_touch(poses[:, :2], walls, movers, radii, reach)
    clear[:] = ~may_touch(poses[:, :2], walls, movers, far_radii, far)


def sense_cells(poses, speeds, goal, goal_angles, radius, v_max, spine, ends, movers, grid):
    assert not spine  # plain_path gives the border to the model's numpy code
    return encode_trusted(poses, speeds, goal, radius, v_max)


def settle_sense(states, sens, start, span, hit, state, collided, pose, prev, idx, *sense) -> int:
    j = kernels.settle_step(states, sens, start, span, hit, idx, state, collided, pose, prev)
    if j >= 0:
        return j
    kernels.sense_poses(state, idx, *sense)
    near = sense[12]  # sense_poses' near
    return -1 - int((near & ~collided[idx]).sum())


def finish_sensing(
    idx, store, poses, angles, speeds, clear, pose_out, speed_out, clear_out, spine_cells, goal,
    radius, v_max, ends, movers, grid, cells_out, run, prev, path, collided, arrived,
    arrive_dist, width, height,
) -> None:  # fmt: skip
    if store:
        kernels.store_poses(idx, poses, angles, speeds, clear, pose_out, speed_out, clear_out)
    if spine_cells:
        n = len(idx)
        cells_out[idx] = kernels.sense_cells(
            poses, speeds, goal, angles[n:], radius, v_max, True, ends, movers, grid
        )
    kernels.finish_step(
        run, pose_out, prev, path, collided, arrived, goal, arrive_dist, width, height
    )


def one_finish(
    running, pose, prev, path, collided, arrived, goal, arrive_dist, width, height, dist, radius,
    radar,
) -> None:  # fmt: skip
    if len(radar):
        v = dist / radius
        radar[:] = np.where((v < 0) | (v > 1.0), 1.0, v)
    finish_step(running, pose, prev, path, collided, arrived, goal, arrive_dist, width, height)


def out_of_reach(state, qpos, walls, movers, radii, reach, lever) -> bool:
    x, y = state[qpos], state[qpos + 1]
    qx, qy = state[qpos + 4], state[qpos + 5]
    up = 1.0 - 2.0 * (qx * qx + qy * qy)
    r = reach + lever * np.sqrt(max(1.0 - up * up, 0.0))
    dx = np.maximum(np.maximum(walls[:, 0] - x, 0.0), x - walls[:, 2])
    dy = np.maximum(np.maximum(walls[:, 1] - y, 0.0), y - walls[:, 3])
    near = (dx * dx + dy * dy <= r * r).any()
    near |= (np.hypot(x - movers[: len(radii), 0], y - movers[: len(radii), 1]) - radii <= r).any()
    return not near


def stayed_clear(states, start, ctrl, rows, qpos, walls, radii, reach, lever, ok) -> int:
    nm = len(radii)
    for jj, j in enumerate(rows):
        seen = np.concatenate([start[j][None], states[j, :-1]])
        movers = ctrl[j, :, 2:].reshape(len(seen), nm, 3)[:, :, :2]
        ok[jj] = all(
            out_of_reach(st, qpos, walls, mv, radii, reach, lever)
            for st, mv in zip(seen, movers, strict=True)
        )
    return int((~ok[: len(rows)]).sum())


def add_step(self, idx, prev, cur, out0, t, collided, arrived, goal_pos, zone) -> None:
    terms = fit.step_terms(
        prev[idx, :2], cur[idx, :2], out0[idx], t, collided[idx], arrived[idx], goal_pos, zone
    )
    self.add(idx, terms)


TWINS = {
    "wheel_controls": wheel_controls,
    "diverged": diverged,
    "keep_until_touch": keep_until_touch,
    "pose_parts": pose_parts,
    "may_touch": may_touch,
    "finish_step": finish_step,
    "sense_poses": sense_poses,
    "sense_cells": sense_cells,
    "one_finish": one_finish,
    "running_agents": running_agents,
    "settle_step": settle_step,
    "store_poses": store_poses,
    "settle_sense": settle_sense,
    "finish_sensing": finish_sensing,
    "out_of_reach": out_of_reach,
    "stayed_clear": stayed_clear,
}
"""The kernels the simulator calls, by name, and their numpy twins."""


def plain_path(monkeypatch: pytest.MonkeyPatch) -> None:
    """Run the simulator, cells, networks and fitness on numpy only (until the test ends)."""
    for name, twin in TWINS.items():
        monkeypatch.setattr(kernels, name, twin)
    monkeypatch.setattr(cells, "encode_trusted", encode_trusted)
    monkeypatch.setattr(Geometry, "segments", lambda self, radius: None)  # border: numpy
    monkeypatch.setattr(fit.Fitness, "add_step", add_step)
    plain_points = Occupancy.points_border
    monkeypatch.setattr(
        Occupancy,
        "points_border",
        lambda self, p, q, compiled=True: plain_points(self, p, q, False),
    )
    plain_net = PopulationNet._activate
    monkeypatch.setattr(
        PopulationNet, "_activate", lambda self, obs, compiled=True: plain_net(self, obs, False)
    )
