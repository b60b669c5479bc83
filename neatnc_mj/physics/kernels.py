"""Compiled per-step kernels (numba): the same arithmetic as the numpy code they replace.

Each control step the simulator, the population's networks and the fitness do a few dozen
small array operations whatever the number of agents; here each piece is one loop in machine
code: the ``spine`` border cells (``occupancy.segments_fire``), the wheel controls, the rollout's
divergence check and touch handling, pose and speed, the touch broadphase, the goal cells
(``cells.encode_trusted``); ``popnet.PopulationNet``'s waves and the fitness terms are in
``population_kernels``, the clear model's guard in ``reach_kernels``, exported here too.

Every kernel does numpy's operations in numpy's order, so the numbers are the numpy code's bit
for bit, not just close (``tests/test_kernels.py`` replays episodes recorded by the numpy code).
The functions used agree bit for bit between the C library and what they replace (``sin``,
``cos`` and ``hypot`` with numpy's; ``tanh`` and ``exp`` with Python's ``math``, which
neat-python calls); numpy's own ``arctan2`` and ``exp`` do not (its SIMD versions round
differently), so those stay numpy calls between kernels.

Compiled on first use and cached on disk (numba's ``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from neatnc_mj.physics.population_kernels import (  # noqa: F401 (exported here too)
    PRODUCT,
    RELU,
    SIGMOID,
    SUM,
    TANH,
    add_step_terms,
    agent_terms,
    batch_step_end,
    population_step,
    sum_rows,
)
from neatnc_mj.physics.reach_kernels import out_of_reach, stayed_clear  # noqa: F401 (exported)

EPS = 1e-9
"""As ``neatnc_mj.physics.sensing.occupancy.EPS``."""


@njit(cache=True, nogil=True)
def _span(a: float, d: float, lo: np.ndarray, hi: np.ndarray, t_in: np.ndarray, t_out: np.ndarray):
    """The parameter interval of the segment ``a + t d`` inside each of the 3 strips."""
    for k in range(3):
        if d == 0.0:
            inside = a >= lo[k] and a <= hi[k]
            t_in[k] = 0.0 if inside else np.inf
            t_out[k] = 1.0 if inside else -np.inf
        else:
            t1 = (lo[k] - a) / d
            t2 = (hi[k] - a) / d
            t_in[k] = min(t1, t2)
            t_out[k] = max(t1, t2)


@njit(cache=True, nogil=True)
def segments_border(
    poses: np.ndarray, ends: np.ndarray, movers: np.ndarray, grid: np.ndarray, radius: float
) -> np.ndarray:
    """(n, 9) float 0/1 border grids of ``poses`` (n, 3) against segments ``ends`` (W, 4: x0, y0,
    x1, y1) and points ``movers`` (n, M, 2) (a broadcast view where agents share them): the cells
    a segment or point enters within ``radius`` (``grid``: ``occupancy._grid(radius)``), as
    ``occupancy.segments_fire`` decides them."""
    n, w, m = poses.shape[0], ends.shape[0], movers.shape[1]
    out = np.zeros((n, 9))
    lo = grid[:3] - EPS
    hi = grid[1:] + EPS
    reach = (radius + EPS) ** 2
    box = radius + 2 * EPS
    xin, xout = np.empty(3), np.empty(3)
    yin, yout = np.empty(3), np.empty(3)
    for i in range(n):
        px, py, th = poses[i, 0], poses[i, 1], poses[i, 2]
        c, s = math.cos(th), math.sin(th)
        for j in range(w + m):
            if j < w:
                x0, y0, x1, y1 = ends[j, 0], ends[j, 1], ends[j, 2], ends[j, 3]
            else:
                x0, y0 = movers[i, j - w, 0], movers[i, j - w, 1]
                x1, y1 = x0, y0
            # nothing farther than R along either world axis can fire: skip it
            if min(x0, x1) > px + box or max(x0, x1) < px - box:
                continue
            if min(y0, y1) > py + box or max(y0, y1) < py - box:
                continue
            dx0, dy0 = x0 - px, y0 - py
            ax, ay = dx0 * c + dy0 * s, dy0 * c - dx0 * s
            dx1, dy1 = x1 - px, y1 - py
            dx, dy = (dx1 * c + dy1 * s) - ax, (dy1 * c - dx1 * s) - ay
            _span(ax, dx, lo, hi, xin, xout)
            _span(ay, dy, lo, hi, yin, yout)
            dd = dx * dx + dy * dy
            t_near = -(ax * dx + ay * dy) / dd if dd > 0.0 else 0.0
            for r in range(3):
                for col in range(3):
                    t0 = max(max(yin[r], xin[col]), 0.0)
                    t1 = min(min(yout[r], xout[col]), 1.0)
                    if not t0 <= t1:
                        continue
                    t = min(max(t_near, t0), t1)
                    x = ax + t * dx
                    y = ay + t * dy
                    if x * x + y * y <= reach:
                        out[i, r * 3 + col] = 1.0
    return out


@njit(cache=True, nogil=True)
def wheel_controls(
    actions: np.ndarray,
    running: np.ndarray,
    omega_max: float,
    v_max: float,
    half_base: float,
    rolling: float,
    ctrl: np.ndarray,
) -> None:
    """Wheel speeds of the running agents' (angular, linear) actions into ``ctrl[:, :, :2]``
    for every substep: ``robot.commands`` then ``robot.wheel_speeds``, operation for
    operation."""
    for j in range(running.shape[0]):
        a0, a1 = actions[running[j], 0], actions[running[j], 1]
        omega = omega_max * min(max(a0, -1.0), 1.0)
        v = v_max * min(max((a1 + 1.0) * 0.5, 0.0), 1.0)
        half = omega * half_base
        wl, wr = (v - half) / rolling, (v + half) / rolling
        for s in range(ctrl.shape[1]):
            ctrl[j, s, 0] = wl
            ctrl[j, s, 1] = wr


@njit(cache=True, nogil=True)
def diverged(states: np.ndarray, start: np.ndarray, span: float) -> int:
    """The first rollout whose final time is not ``start`` time + ``span`` (MuJoCo resets a
    diverged simulation) or whose final state is not finite; -1 if none."""
    k = states.shape[1] - 1
    for j in range(states.shape[0]):
        if abs(states[j, k, 0] - (start[j, 0] + span)) > 1e-9:
            return j
        for v in states[j, k]:
            if not math.isfinite(v):
                return j
    return -1


@njit(cache=True, nogil=True)
def keep_until_touch(
    states: np.ndarray,
    sens: np.ndarray,
    hit: int,
    running: np.ndarray,
    state: np.ndarray,
    collided: np.ndarray,
) -> None:
    """Each running agent's new state: the rollout's last, or the last before the substep whose
    contact sensor fired (none if the first did); that agent has collided."""
    k = states.shape[1]
    for j in range(running.shape[0]):
        first = k
        for s in range(k):
            if sens[j, s, hit] > 0:
                first = s
                break
        if first > 0:
            state[running[j]] = states[j, first - 1]
        collided[running[j]] = first < k


@njit(cache=True, nogil=True)
def running_agents(
    actions: np.ndarray, collided: np.ndarray, arrived: np.ndarray, out: np.ndarray
) -> int:
    """The agents still running (neither collided nor arrived) into ``out``'s first entries,
    their number returned; -1 if an action is not finite."""
    for v in actions.ravel():
        if not math.isfinite(v):
            return -1
    r = 0
    for i in range(collided.shape[0]):
        if not (collided[i] or arrived[i]):
            out[r] = i
            r += 1
    return r


@njit(cache=True, nogil=True)
def settle_step(
    states: np.ndarray,
    sens: np.ndarray,
    start: np.ndarray,
    span: float,
    hit: int,
    running: np.ndarray,
    state: np.ndarray,
    collided: np.ndarray,
    pose: np.ndarray,
    prev: np.ndarray,
) -> int:
    """The rollout's end in one call: ``diverged`` (its answer returned, nothing written when
    one did), then the running agents' positions before the step into ``prev`` (r, 2) and
    ``keep_until_touch``."""
    j = diverged(states, start, span)
    if j >= 0:
        return j
    for j in range(running.shape[0]):
        prev[j, 0], prev[j, 1] = pose[running[j], 0], pose[running[j], 1]
    keep_until_touch(states, sens, hit, running, state, collided)
    return -1


@njit(cache=True, nogil=True)
def store_poses(
    idx: np.ndarray,
    poses: np.ndarray,
    angles: np.ndarray,
    speeds: np.ndarray,
    clear: np.ndarray,
    pose_out: np.ndarray,
    speed_out: np.ndarray,
    clear_out: np.ndarray,
) -> None:
    """The headings (``angles``' first n) into ``poses`` (n, 3), then agents ``idx``'s poses,
    speeds and broadphase answers into the simulator's arrays."""
    for j in range(idx.shape[0]):
        poses[j, 2] = angles[j]
        i = idx[j]
        pose_out[i, 0], pose_out[i, 1], pose_out[i, 2] = poses[j, 0], poses[j, 1], poses[j, 2]
        speed_out[i] = speeds[j]
        clear_out[i] = clear[j]


@njit(cache=True, nogil=True)
def pose_parts(state: np.ndarray, idx: np.ndarray, qpos: int, qvel: int) -> np.ndarray:
    """(5, n) of agents ``idx``: x, y, the two arguments of the heading's ``arctan2`` (as
    ``sim.headings`` computes them from the quaternion; numpy's ``arctan2`` is not the C
    library's, so the caller takes it) and the planar speed (``hypot``, the C library's in both)."""
    out = np.empty((5, idx.shape[0]))
    for j in range(idx.shape[0]):
        st = state[idx[j]]
        w, x, y, z = st[qpos + 3], st[qpos + 4], st[qpos + 5], st[qpos + 6]
        out[0, j] = st[qpos]
        out[1, j] = st[qpos + 1]
        out[2, j] = 2.0 * (w * z + x * y)
        out[3, j] = 1.0 - 2.0 * (y * y + z * z)
        out[4, j] = math.hypot(st[qvel], st[qvel + 1])
    return out


@njit(cache=True, nogil=True)
def goal_offsets(poses: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """(2, n) goal minus each agent's position (the arguments of the head direction)."""
    out = np.empty((2, poses.shape[0]))
    for i in range(poses.shape[0]):
        out[0, i] = goal[0] - poses[i, 0]
        out[1, i] = goal[1] - poses[i, 1]
    return out


@njit(cache=True, nogil=True)
def goal_cells(
    poses: np.ndarray,
    speeds: np.ndarray,
    off: np.ndarray,
    angle: np.ndarray,
    radius: float,
    v_max: float,
) -> np.ndarray:
    """(n, 21) cells without obstacles (``cells.encode_batch`` with no points), from the goal
    offsets ``off`` (2, n) and the goal's angle in the agent frame ``angle`` (n,): the place
    grid, head direction and speed, as ``cells._encode_into`` computes them."""
    n = poses.shape[0]
    out = np.zeros((n, 21))
    side = 2.0 * radius / 3.0
    for i in range(n):
        c, s = math.cos(poses[i, 2]), math.sin(poses[i, 2])
        dx, dy = off[0, i], off[1, i]
        col = np.floor((dx * c + dy * s + radius) / side)
        row = np.floor((dy * c - dx * s + radius) / side)
        col, row = min(max(col, 0.0), 2.0), min(max(row, 0.0), 2.0)
        if dx * dx + dy * dy <= radius * radius:
            out[i, 9 + int(row * 3.0 + col)] = 1.0
        out[i, 18] = math.sin(angle[i])
        out[i, 19] = math.cos(angle[i])
        out[i, 20] = min(max(speeds[i] / v_max, 0.0), 1.0)
    return out


@njit(cache=True, nogil=True)
def may_touch(
    xy: np.ndarray, walls: np.ndarray, movers: np.ndarray, radii: np.ndarray, reach: float
) -> np.ndarray:
    """(n,) whether a disc of radius ``reach`` at ``xy`` (n, 2) reaches an axis-aligned wall
    (W, 4: x0, y0, x1, y1) or a mover disc (``movers`` (n, M, 2), ``radii`` (M,)): the
    simulator's conservative broadphase before MuJoCo's own contact test."""
    n = xy.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    r2 = reach * reach
    for i in range(n):
        px, py = xy[i, 0], xy[i, 1]
        for w in range(walls.shape[0]):
            dx = max(max(walls[w, 0] - px, 0.0), px - walls[w, 2])
            dy = max(max(walls[w, 1] - py, 0.0), py - walls[w, 3])
            if dx * dx + dy * dy < r2:
                out[i] = True
                break
        if out[i]:
            continue
        for m in range(radii.shape[0]):
            if math.hypot(px - movers[i, m, 0], py - movers[i, m, 1]) - radii[m] < reach:
                out[i] = True
                break
    return out


@njit(cache=True, nogil=True)
def finish_step(
    running: np.ndarray,
    pose: np.ndarray,
    prev: np.ndarray,
    path: np.ndarray,
    collided: np.ndarray,
    arrived: np.ndarray,
    goal: np.ndarray,
    arrive_dist: float,
    width: float,
    height: float,
) -> None:
    """For the agents that ran: add the step's distance (cm) to ``path``, mark leaving the
    ``width`` x ``height`` arena as a collision and arriving within ``arrive_dist`` of the goal
    (unless collided). ``prev`` (r, 2): their positions before the step."""
    for j in range(running.shape[0]):
        i = running[j]
        x, y = pose[i, 0], pose[i, 1]
        path[i] += 100.0 * math.hypot(x - prev[j, 0], y - prev[j, 1])
        collided[i] |= (x < 0) | (x > width) | (y < 0) | (y > height)
        near = math.hypot(x - goal[0], y - goal[1]) < arrive_dist
        arrived[i] = near and not collided[i]


@njit(cache=True, nogil=True)
def sense_poses(
    state: np.ndarray,
    idx: np.ndarray,
    qpos: int,
    qvel: int,
    goal: np.ndarray,
    walls: np.ndarray,
    movers: np.ndarray,
    radii: np.ndarray,
    reach: float,
    far_radii: np.ndarray,
    far: float,
    poses: np.ndarray,
    atan_args: np.ndarray,
    speeds: np.ndarray,
    near: np.ndarray,
    clear: np.ndarray,
) -> None:
    """Agents ``idx``'s sensing before their ``arctan2`` calls, as ``pose_parts``,
    ``goal_offsets`` and ``may_touch`` compute it: x, y into ``poses`` (n, 3), ``atan_args``
    (2, 2n) the (y, x) arguments of the headings' ``arctan2`` (first n) and of the goal
    directions' (last n), ``speeds``, the broadphase's answers ``near`` (``movers`` (n, M, 2),
    a broadcast view where they share them) and ``clear``: nothing within ``far`` (movers grown
    to ``far_radii``)."""
    n = idx.shape[0]
    parts = pose_parts(state, idx, qpos, qvel)
    for j in range(n):
        poses[j, 0], poses[j, 1] = parts[0, j], parts[1, j]
        atan_args[0, j], atan_args[1, j] = parts[2, j], parts[3, j]
        speeds[j] = parts[4, j]
    off = goal_offsets(poses, goal)
    for j in range(n):
        atan_args[0, n + j], atan_args[1, n + j] = off[1, j], off[0, j]
    near[:] = may_touch(poses[:, :2], walls, movers, radii, reach)
    clear[:] = ~may_touch(poses[:, :2], walls, movers, far_radii, far)


@njit(cache=True, nogil=True)
def settle_sense(
    states: np.ndarray,
    sens: np.ndarray,
    start: np.ndarray,
    span: float,
    hit: int,
    state: np.ndarray,
    collided: np.ndarray,
    pose: np.ndarray,
    prev: np.ndarray,
    idx: np.ndarray,
    *sense: object,
) -> int:
    """The rollout's end and the sensing before ``arctan2`` in one call (the n-agent step's,
    after the rollout of agents ``idx``): ``settle_step`` (the diverged rollout's index returned,
    nothing written, when one did), then ``sense_poses`` with the arguments ``sense`` (its own
    after ``state, idx``); -1 - the number of agents the broadphase puts near a wall or mover
    that have not touched one yet (the final-state contact checks due)."""
    j = settle_step(states, sens, start, span, hit, idx, state, collided, pose, prev)
    if j >= 0:
        return j
    sense_poses(state, idx, *sense)
    near = sense[12]  # sense_poses' near
    due = 0
    for j in range(idx.shape[0]):
        if near[j] and not collided[idx[j]]:
            due += 1
    return -1 - due


@njit(cache=True, nogil=True)
def sense_cells(
    poses: np.ndarray,
    speeds: np.ndarray,
    goal: np.ndarray,
    goal_angles: np.ndarray,
    radius: float,
    v_max: float,
    spine: bool,
    ends: np.ndarray,
    movers: np.ndarray,
    grid: np.ndarray,
) -> np.ndarray:
    """(n, 21) cells, as ``cells.encode_trusted`` and (``spine``: the default model)
    ``segments_border`` compute them; ``goal_angles`` the goal directions' ``arctan2`` in the
    world frame. Without ``spine`` the border cells are left zero for the caller."""
    angle = goal_angles - poses[:, 2]
    cells = goal_cells(poses, speeds, goal_offsets(poses, goal), angle, radius, v_max)
    if spine:
        cells[:, :9] = segments_border(poses, ends, movers, grid, radius)
    return cells


@njit(cache=True, nogil=True)
def finish_sensing(
    idx: np.ndarray,
    store: bool,
    poses: np.ndarray,
    angles: np.ndarray,
    speeds: np.ndarray,
    clear: np.ndarray,
    pose_out: np.ndarray,
    speed_out: np.ndarray,
    clear_out: np.ndarray,
    spine_cells: bool,
    goal: np.ndarray,
    radius: float,
    v_max: float,
    ends: np.ndarray,
    movers: np.ndarray,
    grid: np.ndarray,
    cells_out: np.ndarray,
    run: np.ndarray,
    prev: np.ndarray,
    path: np.ndarray,
    collided: np.ndarray,
    arrived: np.ndarray,
    arrive_dist: float,
    width: float,
    height: float,
) -> None:
    """The n-agent sensing's end in one call: (``store``) ``store_poses``; (``spine_cells``)
    the ``spine`` model's ``sense_cells`` into rows ``idx`` of ``cells_out``; then
    ``finish_step`` of the agents ``run`` that stepped (empty: none, after a reset)."""
    if store:
        store_poses(idx, poses, angles, speeds, clear, pose_out, speed_out, clear_out)
    if spine_cells:
        n = idx.shape[0]
        cells = sense_cells(
            poses, speeds, goal, angles[n:], radius, v_max, True, ends, movers, grid
        )
        for j in range(n):
            cells_out[idx[j]] = cells[j]
    finish_step(run, pose_out, prev, path, collided, arrived, goal, arrive_dist, width, height)


@njit(cache=True, nogil=True)
def one_finish(
    running: np.ndarray,
    pose: np.ndarray,
    prev: np.ndarray,
    path: np.ndarray,
    collided: np.ndarray,
    arrived: np.ndarray,
    goal: np.ndarray,
    arrive_dist: float,
    width: float,
    height: float,
    dist: np.ndarray,
    radius: float,
    radar: np.ndarray,
) -> None:
    """The end of one agent's step: ``finish_step``, and (``radar`` of length 8, else empty)
    the radar readings of the cast distances ``dist`` as ``sensors.Radar.readings`` computes
    them (distance / range, 1.0 where nothing was hit within it)."""
    for k in range(radar.shape[0]):
        v = dist[k] / radius
        radar[k] = 1.0 if (v < 0) or (v > 1.0) else v
    finish_step(running, pose, prev, path, collided, arrived, goal, arrive_dist, width, height)
