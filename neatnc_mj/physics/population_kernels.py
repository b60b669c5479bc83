"""Compiled kernels of the population (numba): its networks' waves and the fitness terms.

As ``neatnc_mj.physics.kernels``: numpy's operations in numpy's order, the numbers of the numpy
code they replace bit for bit (``popnet.PopulationNet._activate(compiled=False)``,
``fitness.step_terms``; ``tests/test_kernels.py``). ``kernels`` exports them too.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

RELU, TANH, SIGMOID = 0, 1, 2
"""Activation codes of ``population_step``."""
SUM, PRODUCT = 0, 1
"""Aggregation codes of ``population_step``."""


@njit(cache=True, nogil=True)
def population_step(
    source: np.ndarray,
    wave_nodes: np.ndarray,
    slots: np.ndarray,
    bias: np.ndarray,
    response: np.ndarray,
    act: np.ndarray,
    wave_groups: np.ndarray,
    group_agg: np.ndarray,
    group_rows: np.ndarray,
    group_members: np.ndarray,
    members: np.ndarray,
    group_links: np.ndarray,
    src: np.ndarray,
    weight: np.ndarray,
) -> None:
    """One step of ``popnet.PopulationNet``'s waves on ``source`` (in place), as its numpy
    ``_Wave.evaluate`` computes them: each group's (rows, members) link table (row 0 the start
    value) reduced row by row, ``bias + response * s``, then neat-python's activation.

    Wave ``w`` holds nodes ``wave_nodes[w]:wave_nodes[w + 1]`` and groups
    ``wave_groups[w]:wave_groups[w + 1]``; group ``g`` has ``group_rows[g]`` rows over the
    members ``members[group_members[g]:group_members[g + 1]]`` (node indices in the wave), its
    link table row-major at ``src``/``weight[group_links[g]:]``."""
    s = np.empty(slots.shape[0])
    for wv in range(wave_nodes.shape[0] - 1):
        n0, n1 = wave_nodes[wv], wave_nodes[wv + 1]
        for g in range(wave_groups[wv], wave_groups[wv + 1]):
            m0, m1 = group_members[g], group_members[g + 1]
            m, base = m1 - m0, group_links[g]
            for c in range(m):
                acc = source[src[base + c]] * weight[base + c]
                for r in range(1, group_rows[g]):
                    t = source[src[base + r * m + c]] * weight[base + r * m + c]
                    acc = acc + t if group_agg[g] == SUM else acc * t
                s[n0 + members[m0 + c]] = acc
        for j in range(n0, n1):
            z = bias[j] + response[j] * s[j]
            if act[j] == RELU:
                s[j] = z if z > 0.0 else 0.0
            else:
                zk = z * (2.5 if act[j] == TANH else 5.0)
                zk = zk if zk < 60.0 else 60.0
                zk = zk if zk > -60.0 else -60.0
                s[j] = math.tanh(zk) if act[j] == TANH else 1.0 / (1.0 + math.exp(-zk))
        for j in range(n0, n1):
            source[slots[j]] = s[j]


@njit(cache=True, nogil=True)
def add_step_terms(
    sums: np.ndarray,
    idx: np.ndarray,
    prev: np.ndarray,
    cur: np.ndarray,
    out0: np.ndarray,
    t: int,
    collided: np.ndarray,
    arrived: np.ndarray,
    goal: np.ndarray,
    zone: np.ndarray,
    consts: np.ndarray,
) -> None:
    """Add one step's five terms (``fitness.step_terms``, in its ``TERMS`` order) of agents
    ``idx`` to ``sums`` (5, n); ``prev``, ``cur`` (n, 2+) positions (m), ``out0`` (n,),
    ``collided``, ``arrived`` (n,) of every agent; ``consts``: cm per m, the see-zone half box
    and bonus, the smoothness factor, the goal bonus, time bonus and episode steps, the
    collision penalty. numpy's sums of two add from 0.0: so do these."""
    for j in range(idx.shape[0]):
        i = idx[j]
        px, py, cx, cy = prev[i, 0], prev[i, 1], cur[i, 0], cur[i, 1]
        d, z, sm, g, x = agent_terms(
            px, py, cx, cy, out0[i], t, collided[i], arrived[i], goal, zone, consts
        )
        sums[0, i] += d
        sums[1, i] += z
        sums[2, i] += sm
        sums[3, i] += g
        sums[4, i] += x


@njit(cache=True, nogil=True)
def agent_terms(
    px: float,
    py: float,
    cx: float,
    cy: float,
    out0: float,
    t: float,
    collided: bool,
    arrived: bool,
    goal: np.ndarray,
    zone: np.ndarray,
    consts: np.ndarray,
) -> tuple[float, float, float, float, float]:
    """One agent's five terms of one step (``fitness.step_terms``, in ``TERMS`` order) from
    ``(px, py)`` to ``(cx, cy)`` at step ``t``; ``consts`` as ``add_step_terms``'."""
    cm, h, zone_bonus, smooth, goal_bonus, time_bonus, steps, crash = consts
    gx, gy = goal[0] - px, goal[1] - py
    norm = math.sqrt((0.0 + gx * gx) + gy * gy)
    dot = (0.0 + (cx - px) * gx) + (cy - py) * gy
    inside = (cx + h > zone[0]) and (cx - h < zone[2]) and (cy + h > zone[1]) and (cy - h < zone[3])
    return (
        cm * (dot / norm if norm > 0 else 0.0),
        zone_bonus if inside else 0.0,
        -smooth * abs(out0),
        (goal_bonus + time_bonus * (steps - float(t))) if arrived else 0.0,
        crash if collided else 0.0,
    )


@njit(cache=True, nogil=True)
def batch_step_end(
    prev: np.ndarray,
    cur: np.ndarray,
    out0: np.ndarray,
    t: np.ndarray,
    collided: np.ndarray,
    arrived: np.ndarray,
    goal: np.ndarray,
    zone: np.ndarray,
    consts: np.ndarray,
    max_steps: int,
    table: np.ndarray,
    reward: np.ndarray,
    returns: np.ndarray,
    terminated: np.ndarray,
    truncated: np.ndarray,
    done: np.ndarray,
    src: np.ndarray,
    obs: np.ndarray,
) -> int:
    """The end of a step of n robots each in its own episode (the vector envs'): ``t`` (n,)
    counted on, the five terms of each at its own step into ``table`` (5, n), their sum in
    ``TERMS`` order from zero into ``reward`` (the floats of ``np.add``-ing the rows in turn),
    added to ``returns``; ``terminated`` (collided or arrived), ``truncated`` (``max_steps``
    reached, not terminated) and ``done`` (either); the observations ``src`` (n, d) as float32
    into ``obs`` (numpy's ``astype``'s rounding); the number of robots done returned."""
    ended = 0
    for i in range(t.shape[0]):
        t[i] += 1
        px, py, cx, cy = prev[i, 0], prev[i, 1], cur[i, 0], cur[i, 1]
        terms = agent_terms(
            px, py, cx, cy, out0[i], t[i], collided[i], arrived[i], goal, zone, consts
        )
        r = 0.0
        for k in range(5):
            table[k, i] = 0.0 + terms[k]
            r += table[k, i]
        reward[i] = r
        returns[i] += r
        terminated[i] = collided[i] or arrived[i]
        truncated[i] = t[i] >= max_steps and not terminated[i]
        done[i] = terminated[i] or truncated[i]
        ended += done[i]
        for k in range(src.shape[1]):
            obs[i, k] = np.float32(src[i, k])
    return ended


@njit(cache=True, nogil=True)
def sum_rows(table: np.ndarray, out: np.ndarray) -> None:
    """``out`` (n,) = the rows of ``table`` (k, n) added one by one from zero, in their order
    (the floats of ``np.add``-ing them in turn)."""
    for j in range(table.shape[1]):
        r = 0.0
        for k in range(table.shape[0]):
            r += table[k, j]
        out[j] = r
