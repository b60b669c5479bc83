"""Compiled kernels of the clear model's guard (numba): is a robot's chassis out of contact
reach of every wall and mover, and did a rollout on the clear model keep it so at every substep.

``kernels`` exports them too (``tests/plain_path.py`` has their numpy twins).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def out_of_reach(
    state: np.ndarray,
    qpos: int,
    walls: np.ndarray,
    movers: np.ndarray,
    radii: np.ndarray,
    reach: float,
    lever: float,
) -> bool:
    """Whether the chassis of the robot in ``state`` is out of contact reach of every wall
    (W, 4: x0, y0, x1, y1) and mover (``movers`` (M, 2+): centres first, ``radii`` (M,)): its
    centre farther than ``reach + lever * sin(tilt)`` from each (a tilted chassis reaches out
    by at most its top's height times the sine of its tilt)."""
    x, y = state[qpos], state[qpos + 1]
    qx, qy = state[qpos + 4], state[qpos + 5]
    up = 1.0 - 2.0 * (qx * qx + qy * qy)  # the body's z axis, its world z component
    r = reach + lever * math.sqrt(max(1.0 - up * up, 0.0))
    r2 = r * r
    for w in range(walls.shape[0]):
        dx = max(max(walls[w, 0] - x, 0.0), x - walls[w, 2])
        dy = max(max(walls[w, 1] - y, 0.0), y - walls[w, 3])
        if dx * dx + dy * dy <= r2:
            return False
    for m in range(radii.shape[0]):
        if math.hypot(x - movers[m, 0], y - movers[m, 1]) - radii[m] <= r:
            return False
    return True


@njit(cache=True, nogil=True)
def stayed_clear(
    states: np.ndarray,
    start: np.ndarray,
    ctrl: np.ndarray,
    rows: np.ndarray,
    qpos: int,
    walls: np.ndarray,
    radii: np.ndarray,
    reach: float,
    lever: float,
    ok: np.ndarray,
) -> int:
    """Whether each rollout of ``rows`` (run on the clear model) kept the chassis out of reach
    (``out_of_reach``) at every state a substep's collision pass saw: its start, then each
    substep's end but the last, with the movers where that substep's controls put them
    (``ctrl`` (r, substeps, 2 + 3 M)); into ``ok`` (len(rows),), how many did not returned.
    The obstacles farther from the start than the robot and the movers went in the step, plus
    the chassis's reach, are not looked at again substep by substep (the same answers)."""
    k, nm = states.shape[1], radii.shape[0]
    movers = np.empty((nm, 2))
    bad = 0
    for jj in range(rows.shape[0]):
        j = rows[jj]
        x0, y0 = start[j, qpos], start[j, qpos + 1]
        went, tilt = 0.0, 0.0  # the farthest the robot went from its start, its largest tilt
        for s in range(k):
            st = start[j] if s == 0 else states[j, s - 1]
            went = max(went, math.hypot(st[qpos] - x0, st[qpos + 1] - y0))
            qx, qy = st[qpos + 4], st[qpos + 5]
            up = 1.0 - 2.0 * (qx * qx + qy * qy)
            tilt = max(tilt, math.sqrt(max(1.0 - up * up, 0.0)))
        far = reach + lever * tilt + went + 1e-9
        near = False
        for w in range(walls.shape[0]):
            dx = max(max(walls[w, 0] - x0, 0.0), x0 - walls[w, 2])
            dy = max(max(walls[w, 1] - y0, 0.0), y0 - walls[w, 3])
            if dx * dx + dy * dy <= far * far:
                near = True
                break
        for m in range(nm):
            if near:
                break
            mx, my = ctrl[j, 0, 2 + 3 * m], ctrl[j, 0, 3 + 3 * m]
            glide = 0.0
            for s in range(1, k):
                glide = max(
                    glide, math.hypot(ctrl[j, s, 2 + 3 * m] - mx, ctrl[j, s, 3 + 3 * m] - my)
                )
            near = math.hypot(x0 - mx, y0 - my) - radii[m] <= far + glide
        ok[jj] = True
        if not near:
            continue
        for s in range(k):
            for m in range(nm):
                movers[m, 0], movers[m, 1] = ctrl[j, s, 2 + 3 * m], ctrl[j, s, 3 + 3 * m]
            st = start[j] if s == 0 else states[j, s - 1]
            if not out_of_reach(st, qpos, walls, movers, radii, reach, lever):
                ok[jj] = False
                bad += 1
                break
    return bad
