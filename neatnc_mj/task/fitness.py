"""The paper's five fitness terms, per step, in paper units (cm, steps), as small pure functions.

``Fitness`` accumulates them for a population over an episode; its named sums add up to the
fitness (``Fitness.total``), and the same per-step terms are the Gymnasium env's reward.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from neatnc_mj.physics import kernels
from neatnc_mj.physics.kernels import add_step_terms, sum_rows

CM = 100.0
"""Metres -> paper px (cm)."""
SEE_ZONE_BONUS = 10.0
SEE_ZONE_HALF_BOX = 0.05
"""Half side (m) of the agent's 10 x 10 px box tested against the see zone."""
SMOOTHNESS = 0.05
GOAL_BONUS = 5000.0
GOAL_TIME_BONUS = 5.0
COLLISION_PENALTY = -100.0
EPISODE_STEPS = 1000
TERMS = ("displacement", "see_zone", "smoothness", "goal", "collision")
FITNESSES = ("paper", "geodesic")
"""``paper``: displacement towards the goal in a straight line (the paper's); ``geodesic``: the
decrease of the distance to the goal along the maze (``neatnc_mj.world.geodesic``), all else
alike."""
_CONSTS = np.array(
    [
        CM,
        SEE_ZONE_HALF_BOX,
        SEE_ZONE_BONUS,
        SMOOTHNESS,
        GOAL_BONUS,
        GOAL_TIME_BONUS,
        EPISODE_STEPS,
        COLLISION_PENALTY,
    ],
    dtype=np.float64,
)


def distance_for(maze: Any, fitness: str) -> Callable[[np.ndarray], np.ndarray] | None:
    """The distance along ``maze`` that the ``geodesic`` fitness pays; None for the paper's."""
    if fitness not in FITNESSES:
        raise ValueError(f"fitness must be one of {', '.join(FITNESSES)}, got {fitness!r}")
    if fitness == "paper":
        return None
    from neatnc_mj.world.geodesic import field_for

    return field_for(maze)


def displacement(prev: np.ndarray, cur: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Progress towards the goal (cm): ``(P_t - P_{t-1}) . (G - P_{t-1}) / |G - P_{t-1}|``.

    Positions in metres, (..., 2); zero where the agent stands on the goal centre.
    """
    to_goal = np.asarray(goal) - prev
    norm = np.linalg.norm(to_goal, axis=-1)
    dot = np.sum((cur - prev) * to_goal, axis=-1)
    return CM * np.divide(dot, norm, out=np.zeros_like(norm), where=norm > 0)


def in_see_zone(pos: np.ndarray, zone: tuple[float, float, float, float]) -> np.ndarray:
    """Whether the agent's 10 x 10 px box around ``pos`` (m) overlaps the zone (x0, y0, x1, y1)."""
    x0, y0, x1, y1 = zone
    h = SEE_ZONE_HALF_BOX
    x, y = pos[..., 0], pos[..., 1]
    return (x + h > x0) & (x - h < x1) & (y + h > y0) & (y - h < y1)


def see_zone(pos: np.ndarray, zone: tuple[float, float, float, float]) -> np.ndarray:
    """+10 on every step the agent is inside the see zone."""
    return np.where(in_see_zone(pos, zone), SEE_ZONE_BONUS, 0.0)


def smoothness(out0: np.ndarray) -> np.ndarray:
    """-0.05 x |out0|, the raw angular output of the network."""
    return -SMOOTHNESS * np.abs(out0)


def goal(t: int | np.ndarray) -> np.ndarray:
    """+5000 + 5 x (1000 - t), once, at the step t (1-based) the goal is reached."""
    return GOAL_BONUS + GOAL_TIME_BONUS * (EPISODE_STEPS - np.asarray(t, dtype=np.float64))


def collision() -> float:
    """-100 once, at the step the agent collides; then it stops."""
    return COLLISION_PENALTY


def step_terms(
    prev: np.ndarray,
    cur: np.ndarray,
    out0: np.ndarray,
    t: int,
    collided: np.ndarray,
    arrived: np.ndarray,
    goal_pos: np.ndarray,
    zone: tuple[float, float, float, float],
    distance: Callable[[np.ndarray], np.ndarray] | None = None,
) -> dict[str, np.ndarray]:
    """The five terms of one step for agents that were running before it (arrays of n); with
    ``distance`` (the ``geodesic`` fitness) the displacement is its decrease (cm)."""
    n = len(cur)
    moved = (
        displacement(prev, cur, goal_pos)
        if distance is None
        else CM * (distance(prev) - distance(cur))
    )
    return {
        "displacement": moved,
        "see_zone": see_zone(cur, zone),
        "smoothness": smoothness(out0),
        "goal": np.where(arrived, goal(t), 0.0) * np.ones(n),
        "collision": np.where(collided, collision(), 0.0),
    }


_ONE = np.zeros(1, dtype=np.intp)
_EVERY: dict[int, np.ndarray] = {}


def batch_step_end(
    prev: np.ndarray,
    cur: np.ndarray,
    out0: np.ndarray,
    t: np.ndarray,
    collided: np.ndarray,
    arrived: np.ndarray,
    goal_pos: np.ndarray,
    zone: np.ndarray,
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
    """The vector envs' step end under the paper's fitness in one compiled call: each robot's
    step count ``t`` on by one, its five terms at that step into ``table`` (5, n; the numbers
    of ``batch_step_terms``), their sum into ``reward`` and ``returns``, ``terminated``,
    ``truncated`` and ``done``, and its observation ``src`` (n, d) as float32 into ``obs``; the
    number of robots done returned."""
    return kernels.batch_step_end(
        prev, cur, out0, t, collided, arrived, goal_pos, zone, _CONSTS, max_steps,
        table, reward, returns, terminated, truncated, done, src, obs,
    )  # fmt: skip


def _every(n: int) -> np.ndarray:
    """``arange(n)`` of agent indices, kept per ``n`` (read-only)."""
    got = _EVERY.get(n)
    if got is None:
        got = _EVERY[n] = np.arange(n)
        got.flags.writeable = False
    return got


def one_step_terms(
    prev: np.ndarray,
    cur: np.ndarray,
    out0: np.ndarray,
    t: int,
    collided: np.ndarray,
    arrived: np.ndarray,
    goal_pos: np.ndarray,
    zone: np.ndarray,
    distance: Callable[[np.ndarray], np.ndarray] | None = None,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """(5,) the terms of ``step_terms`` for one agent (``prev``, ``cur`` (1, 2+) positions,
    ``out0``, ``collided``, ``arrived`` arrays whose first entry is the agent's, ``zone`` a
    float64 array), from the compiled kernel that evolution's ``Fitness.add_step`` sums: the
    Gymnasium env's reward is evolution's fitness code. The same numbers as ``step_terms``, bit
    for bit, but for the sign of a zero term. ``out``: a (5, 1) float64 table to reuse."""
    if out is None:
        table = np.zeros((len(TERMS), 1))
    else:
        table = out
        table.fill(0.0)
    add_step_terms(table, _ONE, prev, cur, out0, t, collided, arrived, goal_pos, zone, _CONSTS)
    if distance is not None:
        table[0] = CM * (distance(prev[:, :2]) - distance(cur[:, :2]))
    return table[:, 0]


def batch_step_terms(
    prev: np.ndarray,
    cur: np.ndarray,
    out0: np.ndarray,
    t: np.ndarray,
    collided: np.ndarray,
    arrived: np.ndarray,
    goal_pos: np.ndarray,
    zone: np.ndarray,
    distance: Callable[[np.ndarray], np.ndarray] | None = None,
    total: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """``step_terms`` of n agents each at its own step ``t`` (n,) (the vector envs' robots),
    from evolution's compiled kernel as ``one_step_terms``: the same numbers bit for bit, but
    for the sign of a zero term. ``total`` (n,): set to the terms' sum, added in ``TERMS``'
    order from zero (``MazeEnv``'s reward, the same floats)."""
    n = len(cur)
    table = np.zeros((len(TERMS), n))
    every = _every(n)
    add_step_terms(table, every, prev, cur, out0, 0, collided, arrived, goal_pos, zone, _CONSTS)
    if arrived.any():  # the kernel takes one step count: the arrivals' bonus at their own
        table[3, arrived] = 0.0 + goal(t[arrived])
    if distance is not None:
        table[0] = CM * (distance(prev[:, :2]) - distance(cur[:, :2]))
    if total is not None:
        sum_rows(table, total)
    return dict(zip(TERMS, table, strict=True))


@dataclass
class Fitness:
    """Named fitness sums of ``n`` agents over one episode."""

    n: int
    distance: Callable[[np.ndarray], np.ndarray] | None = None
    """The distance along the maze (m) for the ``geodesic`` fitness; None: the paper's."""
    sums: dict[str, np.ndarray] = field(init=False)

    def __post_init__(self) -> None:
        self._table = np.zeros((len(TERMS), self.n))
        self.sums = dict(zip(TERMS, self._table, strict=True))

    def add(self, idx: np.ndarray, terms: dict[str, np.ndarray]) -> None:
        """Add one step's terms of agents ``idx``."""
        for k in TERMS:
            self.sums[k][idx] += terms[k]

    def add_step(
        self,
        idx: np.ndarray,
        prev: np.ndarray,
        cur: np.ndarray,
        out0: np.ndarray,
        t: int,
        collided: np.ndarray,
        arrived: np.ndarray,
        goal_pos: np.ndarray,
        zone: tuple[float, float, float, float] | np.ndarray,
    ) -> None:
        """``add(idx, step_terms(...))`` in one compiled loop, the same sums bit for bit; the
        arrays hold every agent (n, ...), ``idx`` picks those that ran. With a ``distance``, the
        displacement is the decrease of the distance along the maze (cm)."""
        if self.distance is not None:
            p, c, o, hit, got = prev[idx, :2], cur[idx, :2], out0[idx], collided[idx], arrived[idx]
            self.add(idx, step_terms(p, c, o, t, hit, got, goal_pos, zone, self.distance))
            return
        add_step_terms(
            self._table,
            idx,
            prev,
            cur,
            out0,
            t,
            collided,
            arrived,
            goal_pos,
            np.asarray(zone, dtype=np.float64),  # no copy for the episode's array
            _CONSTS,
        )

    @property
    def total(self) -> np.ndarray:
        """(n,) fitness: the sum of the five terms."""
        return sum(self.sums[k] for k in TERMS)
