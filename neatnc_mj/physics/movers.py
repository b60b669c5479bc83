"""A simulator's movers: their laws, the episode's shared phases, each agent's own phases once
``reset_agents`` gave them, and pins (the live viewer's dragged movers).

A mover's centre is its law (``maze.mover_centres``) at its phase; the phase moves on by the
mover's speed every control step, and within a step the movers glide along their law substep by
substep (the rollout's mocap controls), ending exactly on it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from neatnc_mj.world.maze import Maze, mover_centres
from neatnc_mj.world.mjcf import CONTROL_DT, MOVER_HEIGHT

_VIEWS = ("mocap_flat",)


class Movers:
    """The movers of ``maze`` for ``n_agents`` agents stepped in ``substeps`` substeps;
    ``top_speed``: the highest factor a perturbation scales their speed by, ``ahead``: seconds of
    their coming way the border cells see (``spine:ahead``)."""

    def __init__(
        self, maze: Maze, n_agents: int, substeps: int, top_speed: float = 1.0, ahead: float = 0.0
    ) -> None:
        self.table = np.array(
            [[v.cx, v.cy, v.radius, v.range_x, v.range_y, v.speed] for v in maze.movers]
        ).reshape(-1, 6)
        """(n_movers, 6) centre x, y, radius, range x, y and speed (rad per control step); a
        perturbation scales the speeds of the shared episode."""
        self.nominal_speed = self.table[:, 5].copy()
        """The movers' nominal speeds."""
        self.own_speed: np.ndarray | None = None
        """(n, n_movers) each agent's mover speeds, once perturbed agents have their own."""
        self.phase = np.zeros(len(maze.movers))
        """The shared phases (a new array whenever they change)."""
        self.own: np.ndarray | None = None
        """(n, n_movers) phases of each agent, once ``give_own`` gave them their own."""
        self.pins: dict[int, np.ndarray] = {}
        self.n_agents, self.substeps = n_agents, substeps
        self.mocap_buf = np.full((substeps, len(maze.movers), 3), MOVER_HEIGHT / 2)
        """The shared movers' mocap positions at each substep of the coming step (``glide``)."""
        self.mocap_own: np.ndarray | None = None
        self.top_speed, self.ahead = top_speed, ahead
        self._derive()

    def _derive(self) -> None:
        """What is computed from the rest (made again on unpickling)."""
        mv, k = self.table, self.substeps
        travel = np.abs(mv[:, 5] * self.top_speed) * np.maximum(np.abs(mv[:, 3]), np.abs(mv[:, 4]))
        self.reach = mv[:, 2] + travel
        """(n_movers,) mover radii grown by the farthest a mover glides in one control step."""
        self.radii = mv[:, 2].copy()
        """(n_movers,) the movers' radii."""
        self.frac = np.arange(1, k + 1) / k
        self._xy: tuple[np.ndarray | None, np.ndarray | None] = (None, None)
        """The shared phases last given to ``positions`` and their centres."""
        self._glide_ph, self._glide_s = np.empty((k, len(mv))), np.empty((k, len(mv)))
        self.mocap_flat = self.mocap_buf.reshape(k, -1)
        """``mocap_buf`` as the substeps' rows of the rollout's mocap controls (a view)."""
        self._empty: dict[int, np.ndarray] = {}
        self._each: tuple[np.ndarray | None, int, np.ndarray | None] = (None, 0, None)
        """The shared movers' centres last repeated for every sensed agent, and the copy."""
        ahead = self.ahead if len(mv) else 0.0
        self.coming = np.arange(1.0, round(ahead / CONTROL_DT) + 1)
        """The coming control steps whose mover positions the cells see too (``spine:ahead``)."""

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        for key in _VIEWS:
            state.pop(key, None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._derive()

    @property
    def count(self) -> int:
        return len(self.table)

    # ------------------------------------------------------------ episodes

    def reset(self, phase: np.ndarray, speed_scale: float | None = None) -> None:
        """A new shared episode at ``phase`` (its movers' speeds scaled by ``speed_scale``)."""
        self.phase = phase
        self.own = None
        self.own_speed = None
        if speed_scale is not None:
            self.table[:, 5] = self.nominal_speed * speed_scale

    def give_own(self, idx: np.ndarray, phases: np.ndarray) -> None:
        """Agents ``idx`` start their own episodes at ``phases`` (from then on every agent has
        its own movers)."""
        if self.own is None:
            self.own = np.tile(self.phase, (self.n_agents, 1))
            nm = self.count
            self.mocap_own = np.full((self.n_agents, self.substeps, nm, 3), MOVER_HEIGHT / 2)
        self.own[idx] = phases

    def scale_own_speed(self, i: int, scale: float) -> None:
        """Agent ``i``'s movers run at ``scale`` times their nominal speeds."""
        if self.own_speed is None:
            self.own_speed = np.tile(self.table[:, 5], (self.n_agents, 1))
        self.own_speed[i] = self.nominal_speed * scale

    def set_own(self, own: np.ndarray | None, n: int) -> None:
        """Every agent's own phases (``import_agents``), or None: the shared ones."""
        self.own = None if own is None else np.array(own, dtype=np.float64)
        if own is not None and self.mocap_own is None:
            self.mocap_own = np.full((n, self.substeps, self.count, 3), MOVER_HEIGHT / 2)
        self._xy = (None, None)

    def advance(self) -> None:
        """Move every mover's phase on by one control step (its ``speed``)."""
        self.phase = self.phase + self.table[:, 5]
        if self.own is not None:
            self.own += self.table[:, 5] if self.own_speed is None else self.own_speed

    # ------------------------------------------------------------ where they are

    def positions(self, phase: np.ndarray | None = None) -> np.ndarray:
        """Mover centres (..., n_movers, 2) at ``phase`` (default: the current shared phases);
        a pinned mover (``pin``) is where it was pinned, whatever the phase."""
        if phase is None or phase is self.phase:
            return self.shared().copy()
        return self.centres(np.asarray(phase))

    def centres(self, p: np.ndarray) -> np.ndarray:
        """The movers' centres (..., n_movers, 2) at phases ``p``, pins applied."""
        mv = self.table
        out = np.empty((*p.shape, 2))
        if len(mv):
            out[..., 0], out[..., 1] = mover_centres(mv[:, 0], mv[:, 1], mv[:, 3], mv[:, 4], p)
        for k, xy in self.pins.items():
            out[..., k, :] = xy
        return out

    def shared(self) -> np.ndarray:
        """The current shared phases' centres, computed once until the phases move on (or a
        pin changes): read, never written."""
        if self._xy[0] is not self.phase:
            self._xy = (self.phase, self.centres(self.phase))
        return self._xy[1]

    def glide(self) -> None:
        """The shared movers' centres at each substep of the coming step into ``mocap_buf``:
        ``positions(phase + frac * speed)``, the same operations into kept buffers."""
        mv, ph, buf = self.table, self._glide_ph, self.mocap_buf
        np.add(self.phase[None, :], np.multiply(self.frac[:, None], mv[None, :, 5], out=ph), out=ph)
        if self.pins:
            buf[:, :, :2] = self.centres(ph)
            return
        out = (buf[:, :, 0], buf[:, :, 1], self._glide_s)
        mover_centres(mv[:, 0], mv[:, 1], mv[:, 3], mv[:, 4], ph, out=out)

    def glide_own(self, running: np.ndarray) -> np.ndarray:
        """(r, substeps, 3 n_movers) the running agents' own movers at each substep of the
        coming step (the rollout's mocap controls)."""
        r, k = len(running), self.substeps
        sp = self.table[:, 5] if self.own_speed is None else self.own_speed[running, None]
        ph = self.own[running, None, :] + self.frac[None, :, None] * sp
        buf = self.mocap_own[:r]
        buf[..., :2] = self.positions(ph)
        return buf.reshape(r, k, -1)

    def none(self, n: int) -> np.ndarray:
        """An empty (n, 0, 2) of mover centres for a maze without movers: read, never written."""
        out = self._empty.get(n)
        if out is None:
            out = self._empty[n] = np.empty((n, 0, 2))
        return out

    def every_agent(self, movers: np.ndarray, n: int) -> np.ndarray:
        """The shared ``movers`` (M, 2) as every one of ``n`` agents' (n, M, 2), a C-contiguous
        copy as the agents' own are (so the sensing kernels compile once for both), kept while
        the centres stay the same: read, never written."""
        last, ln, each = self._each
        if last is not movers or ln != n:
            each = np.repeat(movers[None], n, axis=0)
            self._each = (movers, n, each)
        return each

    def seen(self, movers: np.ndarray, idx: np.ndarray | None = None) -> np.ndarray:
        """The mover points the border cells see: ``movers``, the centres now ((nm, 2) shared,
        or (n, nm, 2) for agents ``idx`` with their own phases), followed by each mover's
        centre at each of the ``ahead`` model's coming control steps (its law at the phase
        ``j`` steps on; a pinned mover stays pinned)."""
        j = self.coming
        if not len(j):
            return movers
        if idx is None:
            ph = self.phase[None, :] + j[:, None] * self.table[None, :, 5]
            return np.concatenate([movers, self.positions(ph).reshape(-1, 2)])
        sp = self.table[:, 5] if self.own_speed is None else self.own_speed[idx]
        ph = self.own[idx][:, None, :] + j[None, :, None] * np.asarray(sp).reshape(
            -1, 1, sp.shape[-1]
        )
        return np.concatenate([movers, self.positions(ph).reshape(len(idx), -1, 2)], 1)

    def pin(self, k: int, xy: np.ndarray | None) -> None:
        """Hold mover ``k`` at ``xy`` (m) instead of its law; ``None`` lets it follow it again."""
        if not 0 <= k < self.count:
            raise ValueError(f"mover {k} does not exist: the maze has {self.count}")
        if xy is None:
            self.pins.pop(k, None)
        else:
            self.pins[k] = np.array(xy, dtype=np.float64).reshape(2)
        self._xy = (None, None)
