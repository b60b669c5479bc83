"""Steps a population of robots through one maze: commands in, physics, movers, sensing, state out.

Every agent is its own rollout of one shared single-robot model, so agents never see or touch
each other; all share the movers' trajectory (one set of phases per episode, drawn from the
simulator's generator), unless ``reset_agents`` gives agents their own phases and episodes
(many independent envs in one simulator, for RL). The substeps of a control step run in C
through ``mujoco.rollout`` (threaded when ``threads > 1``); the chassis contact sensor is read at
every substep, and an agent that touches a wall or mover is stopped at the state where the touch
was detected.
An agent that has collided or arrived is frozen and costs no physics.
"""

from __future__ import annotations

import math
import time
from collections import namedtuple
from dataclasses import dataclass, fields
from typing import Any

import mujoco
import numpy as np
from mujoco import rollout

from neatnc_mj.core.errors import NeatncError
from neatnc_mj.physics import kernels
from neatnc_mj.physics.perturb import Perturbation, Perturber, episode_seed, parse_perturb
from neatnc_mj.physics.sensing import cells as cells_mod
from neatnc_mj.physics.sensing.border import (
    DEFAULT_CELLS,
    BorderModel,
    navigation_cells,
    parse_cells,
)
from neatnc_mj.physics.sensing.rays import Radar
from neatnc_mj.world.maze import Maze, draw_phases, mover_centres
from neatnc_mj.world.mjcf import CONTROL_DT, MOVER_HEIGHT, ROBOT_PREFIX, TIMESTEP, build_model
from neatnc_mj.world.robot import (
    OMEGA_MAX,
    RADAR_RANGE,
    RADIUS,
    ROLLING_RADIUS,
    SENSOR_HEIGHT,
    V_MAX,
    WHEEL_BASE,
    commands,
)


class SimulationError(NeatncError, RuntimeError):
    """MuJoCo's integration diverged; the run is reported, never silently reset."""


@dataclass(frozen=True)
class State:
    """The state of every agent after a control step (arrays are copies, safe to keep)."""

    t: int
    """Control steps taken since reset."""
    pose: np.ndarray
    """(n, 3) x, y (m) and heading (rad, counter-clockwise from +x)."""
    speed: np.ndarray
    """(n,) planar speed of the robot's centre (m/s)."""
    path_length: np.ndarray
    """(n,) distance driven so far (cm, paper units)."""
    collided: np.ndarray
    """(n,) bool: touched a wall or mover, or left the arena."""
    arrived: np.ndarray
    """(n,) bool: centre within goal radius + body radius of the goal."""
    cells: np.ndarray
    """(n, 21) navigation cells (see ``neatnc_mj.physics.sensing.cells``)."""
    radar: np.ndarray
    """(n, 8) rangefinder distance / range, ray k at heading + k x 45 deg, 1.0 for nothing."""
    movers: np.ndarray
    """(n_movers, 2) mover centres (m); (n, n_movers, 2) once agents have their own phases."""

    @property
    def done(self) -> np.ndarray:
        """(n,) bool: the agent has stopped (collided or arrived)."""
        return self.collided | self.arrived


Live = namedtuple("Live", [f.name for f in fields(State) if f.name not in ("t", "movers")])
Live.__doc__ = """A simulator's own per-agent arrays (``Simulator.live``): the fields of ``State``
that every step updates in place, to read between steps, not to keep or write."""


MOTIONS = ("physics", "kinematic")
"""How the robot moves: MuJoCo physics (wheels, motors, contacts), or the paper's 2D kinematics
written into the robot's pose (a study factor: everything else, sensing included, unchanged)."""
_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
STATE_SPEC = _STATE
"""The MuJoCo state spec of ``Simulator.physics_state`` (``mj_setState`` takes it back)."""
TOUCH_SLACK = 0.005
"""Slack (m) of the broadphase that decides which agents get a final-state contact check."""
_REACH = RADIUS + TOUCH_SLACK
_DATA_VIEWS = (
    "_views", "_scratch_views", "_warnings", "_v_ctrl", "_v_warm", "_v_sens", "_v_mocap",
    "_pose1",
)  # fmt: skip
_CONTROL = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_MOCAP_POS
Rolled = tuple[np.ndarray, np.ndarray, np.ndarray]
"""What a step's rollout gave: its states and sensordata (r, substeps, ...), its start states."""
FREE_TRAVEL = 0.1
"""Farther (m) than the robot drives in one control step (at most 3 cm at full speed): a robot
this far beyond its broadphase reach from every wall and mover cannot touch one in the step."""


SETTLE_S = 1.0
"""Simulated time (s) the robot is left to settle on the floor before its reset state is taken."""


def settled_state(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """The full physics state of ``model``'s robot at rest on the floor at its start pose, time 0.

    The model's reset state has the wheels just touching the floor; MuJoCo's soft contacts sink
    them 0.3 mm under the robot's weight, and a robot started from there would slip as it sinks.
    The movers are moved out of the way while the robot settles."""
    mujoco.mj_resetData(model, data)
    data.mocap_pos[:, 2] = -10.0
    mujoco.mj_step(model, data, nstep=round(SETTLE_S / model.opt.timestep))
    data.qvel[:] = 0.0
    data.time = 0.0
    state = np.zeros(mujoco.mj_stateSize(model, _STATE))
    mujoco.mj_getState(model, data, state, _STATE)
    mujoco.mj_resetData(model, data)
    return state


def headings(quats: np.ndarray) -> np.ndarray:
    """Yaw (rad) of unit quaternions (..., 4) in (w, x, y, z) order."""
    w, x, y, z = np.moveaxis(quats, -1, 0)
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


class Simulator:
    """``n_agents`` robots in ``maze``, stepped at 10 Hz (one paper step = 0.1 s)."""

    def __init__(
        self,
        maze: Maze,
        n_agents: int = 1,
        seed: int | np.random.Generator | None = None,
        *,
        cells: str | BorderModel = DEFAULT_CELLS,
        sensor_radius: float = 1.0,
        radar_range: float = RADAR_RANGE,
        timestep: float = TIMESTEP,
        threads: int = 1,
        observe: tuple[str, ...] = ("cells", "radar"),
        motion: str = "physics",
        profile: bool = False,
        perturb: str | Perturbation | None = None,
    ) -> None:
        if n_agents < 1:
            raise ValueError(f"n_agents must be >= 1, got {n_agents}")
        if threads < 1:
            raise ValueError(f"threads must be >= 1, got {threads}")
        unknown = set(observe) - {"cells", "radar"}
        if unknown or not observe:
            raise ValueError(f"observe must name 'cells' and/or 'radar', got {observe!r}")
        self.observe = tuple(observe)
        self._want_cells = "cells" in observe
        self._want_radar = "radar" in observe
        self.perturb = parse_perturb(perturb)
        """The perturbations (``neatnc_mj.physics.perturb``), or None: the nominal simulation."""
        pert = self.perturb
        if pert is not None and pert.timestep is not None:
            timestep = pert.timestep
        if pert is not None and motion != "physics" and pert.moves_robot:
            raise ValueError(
                f"perturbations of the actuators and physics ({pert.spec}) need motion='physics'"
            )
        k = CONTROL_DT / timestep
        if not (timestep > 0 and abs(k - round(k)) < 1e-9):
            raise ValueError(f"timestep must divide the 0.1 s control step, got {timestep}")
        self.maze = maze
        self.n_agents = n_agents
        self.substeps = round(k)
        self.sensor_radius = sensor_radius
        self.rng = np.random.default_rng(seed)
        if not radar_range > 0:
            raise ValueError(f"radar_range must be > 0 (m), got {radar_range}")
        if motion not in MOTIONS:
            raise ValueError(f"motion must be one of {', '.join(MOTIONS)}, got {motion!r}")
        self.motion = motion
        self.model = m = build_model(maze, timestep=timestep)
        self.border = parse_cells(cells) if isinstance(cells, str) else cells
        self.cells = self.border.spec()
        """The canonical name of the border-cell model (``neatnc_mj.physics.sensing.border``)."""
        self.border.bind(m, sensor_radius)
        self.radar = Radar(m, radar_range)
        if m.nsensor != 1:
            raise RuntimeError("the robot must have one sensor, the chassis contact sensor")
        self._hit_adr = int(m.sensor_adr[m.sensor(ROBOT_PREFIX + "hit").id])
        self._scratch = mujoco.MjData(m)
        self._threads = [mujoco.MjData(m) for _ in range(threads)]
        self._rollout = rollout.Rollout(nthread=threads if threads > 1 else 0)
        self._nstate = mujoco.mj_stateSize(m, _STATE)
        self._state0 = settled_state(m, self._scratch)
        """The state every episode starts from: the robot at rest on the floor."""
        self._perturber = None
        if pert is not None:
            self._perturber = Perturber(pert, m, self._state0, n_agents, settled_state)
        self._qpos = 1  # state layout: time, qpos, qvel, ...
        self._qvel = 1 + m.nq
        self._mv = np.array(
            [[v.cx, v.cy, v.radius, v.range_x, v.range_y, v.speed] for v in maze.movers]
        ).reshape(-1, 6)
        self._mv_speed = self._mv[:, 5].copy()
        """The movers' nominal speeds (a perturbation scales ``_mv``'s per episode)."""
        self._own_speed: np.ndarray | None = None
        """(n, n_movers) each agent's mover speeds, once perturbed agents have their own."""
        self._walls = np.array([[w.x0, w.y0, w.x1, w.y1] for w in maze.walls]).reshape(-1, 4)
        self._goal = np.asarray(maze.goal, dtype=np.float64)
        self._arrive_dist = maze.goal_radius + RADIUS
        self._phase = np.zeros(len(maze.movers))
        self._own: np.ndarray | None = None
        """(n, n_movers) phases of each agent, once ``reset_agents`` gave them their own."""
        n = n_agents
        self._state = np.zeros((n, self._nstate))
        self._pose = np.zeros((n, 3))
        self._speed = np.zeros(n)
        self._path = np.zeros(n)
        self._collided = np.zeros(n, dtype=bool)
        self._arrived = np.zeros(n, dtype=bool)
        self._cells = np.zeros((n, cells_mod.N_CELLS))
        self._radar = np.ones((n, 8))
        self.live = Live(
            pose=self._pose, speed=self._speed, path_length=self._path, collided=self._collided,
            arrived=self._arrived, cells=self._cells, radar=self._radar,
        )  # fmt: skip
        self._kin_v = np.zeros(n)
        """(n,) speed (m/s) of the ``kinematic`` motion's first-order lag."""
        fan = getattr(self.border, "fan", None)
        self._points = np.full((n, fan.n_rays if fan else 0, 2), np.nan)
        """(n, K, 2) the ray fan's hit points (the ``rays`` model), NaN for no hit."""
        k, nm = self.substeps, len(maze.movers)
        self._frac = np.arange(1, k + 1) / k
        self._mocap_buf = np.full((k, nm, 3), MOVER_HEIGHT / 2)
        self._mocap_own: np.ndarray | None = None
        self._ctrl = np.zeros((n, k, 2 + 3 * nm))
        self._out_state = np.zeros((n, k, self._nstate))
        self._out_sens = np.zeros((n, k, m.nsensordata))
        self.t = 0
        self.profile = profile
        """Time the steps' physics and sensing into ``timings`` (for benchmarks)."""
        self.timings = {"physics_s": 0.0, "physics_agents": 0, "sensing_s": 0.0, "sensed": 0}
        """With ``profile``: seconds in the steps' physics (``rollout`` or the one-robot path's
        ``mj_step`` calls) and sensing, and the agent-steps each covered."""
        self.one_robot_path = True
        """Step a one-robot simulator in Python's own loop of ``mj_step1``/``mj_step2`` (the
        Gymnasium env's case: no ``rollout`` call, no n-agent bookkeeping); the same numbers bit
        for bit as the general path, which ``False`` forces (tests)."""
        self._derive()

    def _derive(self) -> None:
        """Buffers of the one-robot path (made again on unpickling an older simulator)."""
        self._idx1 = np.zeros(1, dtype=np.intp)
        self._no_hit = np.zeros(1, dtype=bool)
        self._vec1 = np.zeros((8, 3))
        self._dist1 = np.empty(8)
        self.__dict__.setdefault("one_robot_path", True)
        self.__dict__.setdefault("profile", False)
        self.__dict__.setdefault(
            "timings", {"physics_s": 0.0, "physics_agents": 0, "sensing_s": 0.0, "sensed": 0}
        )
        mv = self._mv
        pert = self.__dict__.setdefault("perturb", None)
        self.__dict__.setdefault("_perturber", None)
        top = pert.high("mover_speed") if pert is not None else 1.0
        travel = np.abs(mv[:, 5] * top) * np.maximum(np.abs(mv[:, 3]), np.abs(mv[:, 4]))
        self._reach_r = mv[:, 2] + travel
        """(n_movers,) mover radii grown by the farthest a mover glides in one control step."""
        self._far = RADIUS + TOUCH_SLACK + FREE_TRAVEL
        self._span = self.substeps * self.model.opt.timestep
        self._one_path = self.n_agents == 1 and self.motion == "physics"
        self._synced = False
        """Whether the one-robot path's MjData holds the robot's state (its next step need not
        set it); anything else that writes the state clears it."""
        self._clear = np.zeros(self.n_agents, dtype=bool)
        """Whether each agent is farther than it drives in a step from every wall and mover, as
        its last sensing measured it: its next step alone (the one-robot path, a lone running
        agent) then needs no touch test per substep."""
        self.__dict__.setdefault("_pins", {})
        self._atan_args = np.zeros((2, 2))
        self._one_speed, self._one_angle = np.zeros(1), np.zeros(1)
        self._one_near, self._one_clear = np.zeros(1, dtype=bool), np.zeros(1, dtype=bool)
        self._pose1 = self._pose[:1]
        self._mv_r = self._mv[:, 2].copy()
        """(n_movers,) the movers' radii."""
        self._size = tuple(self.maze.size)
        self._mover_xy: tuple[np.ndarray | None, np.ndarray | None] = (None, None)
        """The shared phases last given to ``mover_positions`` and their centres."""
        self._fan = getattr(self.border, "fan", None) if self._want_cells else None
        """The ``rays`` model's ray fan, whose cells only the n-agent sensing computes."""
        self._spine = self.border.segments(self.sensor_radius)
        """The ``spine`` model's segments and grid (compiled with the goal cells), or None."""
        self._no_spine = (np.zeros((0, 4)), np.zeros(4))
        self._no_idx, self._no_prev = np.zeros(0, dtype=np.intp), np.zeros((0, 2))
        self._no_radar = np.zeros(0)
        k, nm = self.substeps, len(self._mv)
        self._glide_ph, self._glide_s = np.empty((k, nm)), np.empty((k, nm))
        self._mocap_flat = self._mocap_buf.reshape(k, -1)
        """``_mocap_buf`` as the substeps' rows of the rollout's mocap controls (a view)."""
        self._sense_bufs: dict[int, tuple[np.ndarray, ...]] = {}
        """The n-agent sensing's output buffers, by the number of agents sensed."""
        self._empty_movers: dict[int, np.ndarray] = {}
        self._prev_buf = np.empty((self.n_agents, 2))
        """The general path's positions before a step (the first rows: the agents that ran)."""
        self._each: tuple[np.ndarray | None, int, np.ndarray | None] = (None, 0, None)
        """The shared movers' centres last repeated for every sensed agent, and the copy."""
        ahead = getattr(self.border, "ahead", 0.0) if len(self._mv) else 0.0
        self._ahead = np.arange(1.0, round(ahead / CONTROL_DT) + 1)
        """The coming control steps whose mover positions the cells see too (``spine:ahead``)."""
        self._casts = tuple(
            c for c in (self.radar if self._want_radar else None, self._fan) if c is not None
        )
        """What the n-agent sensing casts rays for: the radar, the ``rays`` model's fan."""
        d = self._threads[0]
        self._v_ctrl, self._v_warm = d.ctrl, d.qacc_warmstart
        self._v_sens, self._v_mocap = d.sensordata, d.mocap_pos
        w = mujoco.mjtWarning
        self._warnings = [
            d.warning[int(k)] for k in (w.mjWARN_BADQPOS, w.mjWARN_BADQVEL, w.mjWARN_BADQACC)
        ]
        """MuJoCo's counts of the resets it made for bad positions, velocities, accelerations
        (``rollout`` stops at one; the one-robot path reports it as ``rollout``'s caller does)."""
        self._bad = sum(x.number for x in self._warnings)
        d.mocap_pos[:, 2] = MOVER_HEIGHT / 2
        sd = self._scratch
        self._scratch_views = {"mocap_pos": sd.mocap_pos, "sensordata": sd.sensordata}

    def close(self) -> None:
        """Stop the rollout threads."""
        self._rollout.close()

    def __getstate__(self) -> dict:
        """Everything but the rollout runner (its threads are made again on unpickling): a
        pickled simulator goes on exactly where it was (PPO's exact resume)."""
        state = self.__dict__.copy()
        state["_rollout"] = len(self._threads) if len(self._threads) > 1 else 0
        for key in _DATA_VIEWS:  # views into the MjData (or the pose), made again
            state.pop(key, None)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._rollout = rollout.Rollout(nthread=state["_rollout"])
        self._derive()

    def __enter__(self) -> Simulator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------ movers

    def advance_movers(self) -> None:
        """Move every mover's phase on by one control step (its ``speed``)."""
        self._phase = self._phase + self._mv[:, 5]
        if self._own is not None:
            self._own += self._mv[:, 5] if self._own_speed is None else self._own_speed

    @property
    def goal(self) -> np.ndarray:
        """The goal's centre (x, y) in metres."""
        return self._goal

    def mover_positions(self, phase: np.ndarray | None = None) -> np.ndarray:
        """Mover centres (..., n_movers, 2) at ``phase`` (default: the current shared phases);
        a pinned mover (``pin_mover``) is where it was pinned, whatever the phase."""
        if phase is None or phase is self._phase:
            return self._shared_centres().copy()
        return self._centres(np.asarray(phase))

    def _centres(self, p: np.ndarray) -> np.ndarray:
        """The movers' centres (..., n_movers, 2) at phases ``p``, pins applied."""
        mv = self._mv
        out = np.empty((*p.shape, 2))
        if len(mv):
            out[..., 0], out[..., 1] = mover_centres(mv[:, 0], mv[:, 1], mv[:, 3], mv[:, 4], p)
        for k, xy in self._pins.items():
            out[..., k, :] = xy
        return out

    def _shared_centres(self) -> np.ndarray:
        """The current shared phases' centres, computed once until the phases move on (or a
        pin changes): read, never written."""
        if self._mover_xy[0] is not self._phase:
            self._mover_xy = (self._phase, self._centres(self._phase))
        return self._mover_xy[1]

    def _glide(self) -> None:
        """The shared movers' centres at each substep of the coming step into ``_mocap_buf``:
        ``mover_positions(phase + frac * speed)``, the same operations into kept buffers."""
        mv, ph, buf = self._mv, self._glide_ph, self._mocap_buf
        np.add(
            self._phase[None, :], np.multiply(self._frac[:, None], mv[None, :, 5], out=ph), out=ph
        )
        if self._pins:
            buf[:, :, :2] = self._centres(ph)
            return
        out = (buf[:, :, 0], buf[:, :, 1], self._glide_s)
        mover_centres(mv[:, 0], mv[:, 1], mv[:, 3], mv[:, 4], ph, out=out)

    def _no_movers(self, n: int) -> np.ndarray:
        """An empty (n, 0, 2) of mover centres for a maze without movers: read, never written."""
        out = self._empty_movers.get(n)
        if out is None:
            out = self._empty_movers[n] = np.empty((n, 0, 2))
        return out

    def _every_agent(self, movers: np.ndarray, n: int) -> np.ndarray:
        """The shared ``movers`` (M, 2) as every one of ``n`` agents' (n, M, 2), a C-contiguous
        copy as the agents' own are (so the sensing kernels compile once for both), kept while
        the centres stay the same: read, never written."""
        last, ln, each = self._each
        if last is not movers or ln != n:
            each = np.repeat(movers[None], n, axis=0)
            self._each = (movers, n, each)
        return each

    def _seen_movers(self, movers: np.ndarray, idx: np.ndarray | None = None) -> np.ndarray:
        """The mover points the border cells see: ``movers``, the centres now ((nm, 2) shared,
        or (n, nm, 2) for agents ``idx`` with their own phases), followed by each mover's
        centre at each of the ``ahead`` model's coming control steps (its law at the phase
        ``j`` steps on; a pinned mover stays pinned)."""
        j = self._ahead
        if not len(j):
            return movers
        if idx is None:
            ph = self._phase[None, :] + j[:, None] * self._mv[None, :, 5]
            return np.concatenate([movers, self.mover_positions(ph).reshape(-1, 2)])
        sp = self._mv[:, 5] if self._own_speed is None else self._own_speed[idx]
        ph = self._own[idx][:, None, :] + j[None, :, None] * np.asarray(sp).reshape(
            -1, 1, sp.shape[-1]
        )
        return np.concatenate([movers, self.mover_positions(ph).reshape(len(idx), -1, 2)], 1)

    def pin_mover(self, k: int, xy: np.ndarray | None) -> None:
        """Hold mover ``k`` at ``xy`` (m) for physics and sensing from the next step on, instead
        of its law (the live viewer's dragged movers); ``None`` lets it follow its law again."""
        if not 0 <= k < len(self._mv):
            raise ValueError(f"mover {k} does not exist: the maze has {len(self._mv)}")
        if xy is None:
            self._pins.pop(k, None)
        else:
            self._pins[k] = np.array(xy, dtype=np.float64).reshape(2)
        self._mover_xy = (None, None)
        self._clear[:] = False  # the far test assumed the movers' law

    def _timed(self, what: str, t0: float, agents: int) -> None:
        self.timings[f"{what}_s"] += time.perf_counter() - t0
        self.timings["physics_agents" if what == "physics" else "sensed"] += agents

    def physics_state(self) -> np.ndarray:
        """(n, nstate) copy of every agent's full MuJoCo state (``STATE_SPEC``)."""
        return self._state.copy()

    def show(self) -> mujoco.MjData:
        """``data`` holding the robot's current state, the movers where they are and the
        positions of everything computed: what the live viewer draws (the next step goes on
        from the same state, bit for bit)."""
        d = self.data
        if not self._synced:
            mujoco.mj_setState(self.model, d, self._state[0], _STATE)
            self._synced = True
        if len(self._mv):
            self._v_mocap[:, :2] = self.mover_positions()
        mujoco.mj_kinematics(self.model, d)
        return d

    @property
    def data(self) -> mujoco.MjData:
        """The one-robot simulator's MjData: after every step it holds the robot's state (the
        live viewer shows it and its perturbations act on it)."""
        if self.n_agents != 1:
            raise ValueError("data is the one-robot simulator's; this one has several agents")
        return self._threads[0]

    # ------------------------------------------------------------ episode

    def reset(
        self,
        seed: int | None = None,
        phases: np.ndarray | None = None,
        perturb_seed: int | None = None,
    ) -> State:
        """Put every robot on the start pose, set the movers' phases (drawn from the generator,
        reseeded by ``seed``, unless ``phases`` are given), and sense. A perturbed simulator
        draws the episode's perturbations from ``perturb_seed`` (default: a seed drawn from the
        generator after the phases), the same for every agent."""
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        nm = len(self.maze.movers)
        if phases is None:
            self._phase = draw_phases(self.rng, nm)
        else:
            self._phase = np.array(phases, dtype=np.float64).reshape(-1)
            if self._phase.shape != (nm,):
                raise ValueError(f"phases must hold {nm} values (one per mover), got {phases!r}")
        self._own = None
        self._own_speed = None
        self._kin_v[:] = 0.0
        if self._perturber is None:
            self._state[:] = self._state0
        else:
            ps = episode_seed(self.rng) if perturb_seed is None else int(perturb_seed)
            self._state[:] = self._perturber.start(np.arange(self.n_agents), [ps], shared=True)
            self._mv[:, 5] = self._mv_speed * self._perturber.mover_speed(0)
        self._synced = False
        self.t = 0
        self._path[:] = 0.0
        self._collided[:] = False
        self._arrived[:] = False
        self._sense(np.arange(self.n_agents))
        return self.state()

    def step(self, actions: np.ndarray) -> State:
        """Advance one control step with (n_agents, 2) actions (angular, linear) in [-1, 1]."""
        self.advance(actions)
        return self.state()

    def advance(self, actions: np.ndarray) -> None:
        """``step`` without the copy of the state it returns: the Gymnasium env reads what it
        needs from ``live`` (the simulator's own arrays) and calls ``state()`` when asked."""
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.n_agents, 2):
            raise ValueError(f"actions must have shape ({self.n_agents}, 2), got {a.shape}")
        if self._one_path and self._own is None and self.one_robot_path:
            self._step_one(a)
            return
        running = np.empty(self.n_agents, dtype=np.intp)
        r = kernels.running_agents(a, self._collided, self._arrived, running)
        if r < 0:
            raise ValueError("actions must be finite numbers (got NaN or inf)")
        self._synced = False  # the rollout runs in the one-robot path's data
        k, nm = self.substeps, len(self._phase)
        running = running[:r]
        if self.motion == "kinematic":
            self._step_kinematic(a, running)
            return
        if r == 1 and self._own is None and self._perturber is None and self.one_robot_path:
            self._step_lone(a, running)
            return
        if r:
            ctrl = self._ctrl[:r]
            # movers glide along their formula during the step and end exactly on it
            if nm and self._own is None:
                self._glide()
                ctrl[:, :, 2:] = self._mocap_flat
            elif nm:
                sp = self._mv[:, 5] if self._own_speed is None else self._own_speed[running, None]
                ph = self._own[running, None, :] + self._frac[None, :, None] * sp
                buf = self._mocap_own[:r]
                buf[..., :2] = self.mover_positions(ph)
                ctrl[:, :, 2:] = buf.reshape(r, k, -1)
            pt = self._perturber
            if pt is not None:
                a = pt.delayed(a, running)
            kernels.wheel_controls(
                a, running, OMEGA_MAX, V_MAX, WHEEL_BASE / 2.0, ROLLING_RADIUS, ctrl
            )
            if pt is not None:
                pt.noisy_wheels(ctrl, running, V_MAX / ROLLING_RADIUS)
            states, sens = self._out_state[:r], self._out_sens[:r]
            start = self._state[running]
            t0 = time.perf_counter() if self.profile else 0.0
            self._rollout.rollout(
                [self.model] * r if pt is None else pt.models_for(running),
                self._threads,
                start,
                ctrl,
                control_spec=_CONTROL,
                skip_checks=True,
                nstep=k,
                state=states,
                sensordata=sens,
            )
            if self.profile:
                self._timed("physics", t0, r)
        if nm:
            self.advance_movers()
        self.t += 1
        if not r:
            return
        self._finish_step(running, self._prev_buf[:r], (states, sens, start))

    def _settle(self, running: np.ndarray, prev: np.ndarray, rolled: Rolled) -> None:
        """The rollout's end alone (``kernels.settle_step``), where the sensing that follows
        is not the n-agent one that settles in its first kernel."""
        states, sens, start = rolled
        h, st, hit, pose = self._hit_adr, self._state, self._collided, self._pose
        span = self._span
        if kernels.settle_step(states, sens, start, span, h, running, st, hit, pose, prev) >= 0:
            self._diverged(running, rolled)

    def _diverged(self, running: np.ndarray, rolled: Rolled) -> None:
        """Raise for the agents whose rollout MuJoCo reset (its time is not the step's end)."""
        states, _, start = rolled
        bad = running[~np.isclose(states[:, -1, 0], start[:, 0] + self._span, atol=1e-9)]
        raise SimulationError(
            f"MuJoCo diverged (and reset) for agent(s) {bad.tolist()} at control step "
            f"{self.t} in maze {self.maze.name!r}; try a smaller timestep"
        )

    def _step_one(self, a: np.ndarray) -> None:
        """``step`` of a one-robot simulator, operation for operation as the general path:
        where a wall or mover is within reach, the substeps run in a loop of ``mj_step1``
        (which measures the contact sensor at the state before the substep, as ``rollout``
        records it) and ``mj_step2``, stopping at the state where the sensor fires; elsewhere
        in one ``mj_step`` call. (The general path also simulates the rest of a touched step,
        unused, and would report a divergence in it; this one does not simulate it.)"""
        a0, a1 = a[0].tolist()
        if not (math.isfinite(a0) and math.isfinite(a1)):
            raise ValueError("actions must be finite numbers (got NaN or inf)")
        nm = len(self._phase)
        if self._collided[0] or self._arrived[0]:
            if nm:
                self.advance_movers()
            self.t += 1
            return
        m = self.model
        pt = self._perturber
        if pt is not None:
            a0, a1 = pt.delayed(a, self._idx1)[0].tolist()
            m = pt.models[0]
        prev = self._pose[:1, :2].copy()
        self._physics_lone(0, a0, a1, m, bool(self._clear[0]), self._synced)  # sets _collided
        self._synced = True
        if self._fan is not None:  # the ray fan's cells: the general path's sensing
            self._finish_step(self._idx1, prev)
            return
        t0 = time.perf_counter() if self.profile else 0.0
        self._sense_one(0, prev)
        if pt is not None:
            self._perturb_senses(self._idx1)
        if self.profile:
            self._timed("sensing", t0, 1)

    def _physics_lone(
        self, i: int, a0: float, a1: float, m: mujoco.MjModel, clear: bool, synced: bool
    ) -> int:
        """Agent ``i``'s physics of one control step in the first MjData, as ``rollout``
        computes it (``_step_one``'s, for any one running agent): the substeps in one
        ``mj_step`` call when ``clear``, else in a loop of ``mj_step1``/``mj_step2`` that stops
        at the state where the contact sensor fires; the movers moved on, its state and
        ``_collided`` set; the substep it touched at, or -1."""
        k, nm = self.substeps, len(self._phase)
        d = self._threads[0]
        # robot.commands, then robot.wheel_speeds, as ``kernels.wheel_controls`` computes them
        omega = OMEGA_MAX * min(max(a0, -1.0), 1.0)
        speed = V_MAX * min(max((a1 + 1.0) * 0.5, 0.0), 1.0)
        half = omega * (WHEEL_BASE / 2.0)
        start = self._state[i]
        t_end = start[0] + self._span
        if not synced:  # else the data holds this state since the last step's end
            mujoco.mj_setState(m, d, start, _STATE)
        self._v_warm.fill(0.0)  # as ``rollout`` starts every call (no initial warmstart)
        ctrl = self._v_ctrl
        ctrl[0] = (speed - half) / ROLLING_RADIUS
        ctrl[1] = (speed + half) / ROLLING_RADIUS
        pt = self._perturber
        if pt is not None:
            ctrl = ctrl[None, None, :]  # as the general path's (agents, substeps, 2)
            pt.noisy_wheels(ctrl, self._idx1, V_MAX / ROLLING_RADIUS)
        touched = -1
        t0 = time.perf_counter() if self.profile else 0.0
        if clear:
            # nothing within reach during the step (the sensing measured it at this pose and
            # these movers): no contact, so the movers' glide cannot change the robot's
            # numbers; the substeps in one call
            if nm:
                self._v_mocap[:, :2] = self._shared_centres()
            mujoco.mj_step(m, d, nstep=k)
        else:
            if nm:
                self._glide()
            sensed, hit, mocap = self._v_sens, self._hit_adr, self._v_mocap
            for j in range(k):
                if nm:
                    mocap[:] = self._mocap_buf[j]
                mujoco.mj_step1(m, d)
                if sensed[hit] > 0:
                    touched = j
                    break
                mujoco.mj_step2(m, d)
        if self.profile:
            self._timed("physics", t0, 1)
        if nm:
            self.advance_movers()
        self.t += 1
        if touched != 0:
            mujoco.mj_getState(m, d, start, _STATE)
        bad = self._warnings[0].number + self._warnings[1].number + self._warnings[2].number
        if bad != self._bad or (
            touched < 0 and not (abs(d.time - t_end) <= 1e-9 and math.isfinite(sum(start.tolist())))
        ):
            self._bad = bad
            raise SimulationError(
                f"MuJoCo diverged (and reset) for agent(s) [{i}] at control step "
                f"{self.t} in maze {self.maze.name!r}; try a smaller timestep"
            )
        self._collided[i] = touched >= 0
        return touched

    def _step_lone(self, a: np.ndarray, running: np.ndarray) -> None:
        """``step`` of an n-agent simulator with one agent left running (a chunk's tail in
        evolution): its physics as the one-robot path's (equal to ``rollout``'s, without the
        call's fixed cost), the rest as the general path."""
        i = int(running[0])
        a0, a1 = a[i].tolist()
        prev = self._pose[running, :2]  # a copy (an index array)
        self._physics_lone(i, a0, a1, self.model, bool(self._clear[i]), False)
        self._synced = False  # the first MjData holds agent i's state, not agent 0's
        self._finish_step(running, prev)

    def _step_kinematic(self, a: np.ndarray, running: np.ndarray) -> None:
        """The paper's 2D kinematics instead of physics (``motion="kinematic"``, for the
        fidelity study): heading += 0.12 clip(out0); v <- 0.9 v + 0.1 target; a move of v along
        the new heading per 0.1 s step; the pose is written into the robot's state, and a
        chassis contact in the final state is a collision."""
        if len(self._phase):
            self.advance_movers()
        self.t += 1
        if not len(running):
            return
        prev = self._pose[running, :2]  # a copy (an index array)
        target, _ = commands(a[running])
        th = self._pose[running, 2] + OMEGA_MAX * CONTROL_DT * np.clip(a[running, 0], -1.0, 1.0)
        v = self._kin_v[running] = 0.9 * self._kin_v[running] + 0.1 * target
        c, s = np.cos(th), np.sin(th)
        st = self._state[running]
        q, qv = self._qpos, self._qvel
        st[:, 0] += CONTROL_DT
        st[:, q] += c * v * CONTROL_DT
        st[:, q + 1] += s * v * CONTROL_DT
        st[:, q + 3 : q + 7] = np.column_stack([np.cos(th / 2), 0 * th, 0 * th, np.sin(th / 2)])
        st[:, qv : qv + self.model.nv] = 0.0
        st[:, qv], st[:, qv + 1] = c * v, s * v
        self._state[running] = st
        self._synced = False
        self._finish_step(running, prev)

    def _finish_step(
        self, running: np.ndarray, prev: np.ndarray, rolled: Rolled | None = None
    ) -> None:
        """Keep each rollout's state until its touch (``rolled``: the rollout's states,
        sensordata and start states, if the step ran one), sense the agents that ran, add their
        path, and mark leaving the arena and arriving (``prev``: their positions before the
        step, written here when ``rolled``)."""
        t0 = time.perf_counter() if self.profile else 0.0
        self._sense(running, prev, rolled)
        if self.profile:
            self._timed("sensing", t0, len(running))

    def reset_agents(
        self, idx: np.ndarray, phases: np.ndarray, perturb_seeds: np.ndarray | None = None
    ) -> State:
        """Start a new episode for agents ``idx`` only, each with its own mover ``phases``
        (len(idx), n_movers); the others go on. From then on every agent has its own movers.
        A perturbed simulator draws each agent's perturbations from its ``perturb_seeds``
        entry (default: seeds drawn from the generator)."""
        idx = np.asarray(idx, dtype=np.intp).reshape(-1)
        nm = len(self.maze.movers)
        ph = np.array(phases, dtype=np.float64).reshape(len(idx), nm)
        if self._own is None:
            self._own = np.tile(self._phase, (self.n_agents, 1))
            self._mocap_own = np.full((self.n_agents, self.substeps, nm, 3), MOVER_HEIGHT / 2)
        self._own[idx] = ph
        self._kin_v[idx] = 0.0
        pt = self._perturber
        if pt is None:
            self._state[idx] = self._state0
        else:
            if perturb_seeds is None:
                seeds = [episode_seed(self.rng) for _ in idx]
            else:
                seeds = [int(x) for x in np.asarray(perturb_seeds).reshape(len(idx))]
            self._state[idx] = pt.start(idx, seeds, shared=False)
            if self._own_speed is None:
                self._own_speed = np.tile(self._mv[:, 5], (self.n_agents, 1))
            for i in idx:
                self._own_speed[i] = self._mv_speed * pt.mover_speed(i)
        self._synced = False
        self._path[idx] = 0.0
        self._collided[idx] = False
        self._arrived[idx] = False
        self._sense(idx)
        return self.state()

    _AGENT_ARRAYS = (
        "_state", "_pose", "_speed", "_path", "_collided", "_arrived", "_cells", "_radar",
        "_kin_v", "_points", "_clear",
    )  # fmt: skip
    """Everything a simulator holds per agent (with ``_own``'s rows once agents have their
    own movers): what ``export_agents`` copies."""

    def export_agents(self, idx: np.ndarray) -> dict[str, Any]:
        """Agents ``idx`` mid-episode, as plain arrays: a simulator of ``len(idx)`` agents of
        the same maze and options goes on with them bit for bit (``import_agents``), as this
        one would have (evolution hands a slower worker's running agents to an idle one)."""
        if self._perturber is not None or self._pins:
            raise ValueError("a perturbed simulator or one with pinned movers cannot export agents")
        idx = np.asarray(idx, dtype=np.intp)
        out: dict[str, Any] = {k: getattr(self, k)[idx].copy() for k in self._AGENT_ARRAYS}
        out.update(t=self.t, phase=self._phase.copy())
        out["own"] = None if self._own is None else self._own[idx].copy()
        return out

    def import_agents(self, agents: dict[str, Any]) -> State:
        """Go on with agents another simulator exported (``export_agents``): this simulator's
        agents become them, its time and movers theirs."""
        if self._perturber is not None or self._pins:
            raise ValueError("a perturbed simulator or one with pinned movers cannot import agents")
        n = len(agents["_state"])
        if n != self.n_agents:
            raise ValueError(f"{n} exported agents for a simulator of {self.n_agents}")
        for k in self._AGENT_ARRAYS:
            getattr(self, k)[:] = agents[k]
        self.t = int(agents["t"])
        self._phase = np.array(agents["phase"], dtype=np.float64)
        own = agents["own"]
        self._own = None if own is None else np.array(own, dtype=np.float64)
        if own is not None and self._mocap_own is None:
            nm = len(self._phase)
            self._mocap_own = np.full((n, self.substeps, nm, 3), MOVER_HEIGHT / 2)
        self._mover_xy = (None, None)
        self._synced = False
        return self.state()

    def place(self, i: int, x: float, y: float, heading: float) -> State:
        """Put agent ``i`` at ``(x, y)`` facing ``heading`` (rad) and sense again (for tests).

        Only the planar position and the orientation (set to a pure yaw) are written; height,
        velocities and time are kept, the movers stay at the current ``_phase``, and a pose that
        touches a wall or mover sets ``collided``.
        """
        q = self._qpos
        self._state[i, q : q + 2] = x, y
        self._synced = False
        self._state[i, q + 3 : q + 7] = np.cos(heading / 2), 0.0, 0.0, np.sin(heading / 2)
        self._sense(np.array([i]))
        return self.state()

    def _sense(
        self, idx: np.ndarray, prev: np.ndarray | None = None, rolled: Rolled | None = None
    ) -> None:
        """Pose, speed, final-state contact check (for those not touched yet), radar and cells
        for agents ``idx``; with ``prev``, the end of their step (``_finish_step``); then the
        sensor perturbations, if any."""
        self._sense_exact(idx, prev, rolled)
        if self._perturber is not None:
            self._perturb_senses(idx)

    def _perturb_senses(self, idx: np.ndarray) -> None:
        """The sensor perturbations on agents ``idx``'s fresh cells and radar."""
        pt = self._perturber
        cells = self._cells[idx] if self._want_cells else None
        radar = self._radar[idx] if self._want_radar else None
        pt.observe(
            idx, cells, radar, self._pose[idx], self._speed[idx], self._goal,
            self.sensor_radius, V_MAX,
        )  # fmt: skip
        if cells is not None:
            self._cells[idx] = cells
        if radar is not None:
            self._radar[idx] = radar

    def _sense_exact(self, idx: np.ndarray, prev: np.ndarray | None, rolled: Rolled | None) -> None:
        """What the sensors measure, unperturbed (and the step's end: ``_sense``): the rollout
        settled and the poses found in one kernel, numpy's ``arctan2``, the contact checks and
        ray casts MuJoCo makes, then the cells and the step's bookkeeping in one kernel."""
        fan = self._fan
        if len(idx) == 1 and self._own is None and fan is None:
            if rolled is not None:
                self._settle(idx, prev, rolled)
            i = int(idx[0])
            self._sense_one(i, prev)
            return
        n, own = len(idx), self._own is not None
        if own and not len(self._mv):
            movers = each = self._no_movers(n)
        elif own:
            movers = each = self.mover_positions(self._own[idx])
        else:
            movers = self._shared_centres()
            each = self._every_agent(movers, n)
        bufs = self._sense_bufs.get(n)
        if bufs is None:
            bufs = self._sense_bufs[n] = (
                np.empty((n, 3)), np.empty((2, 2 * n)), np.empty(n),
                np.empty(n, dtype=bool), np.empty(n, dtype=bool),
            )  # fmt: skip
        poses, atan_args, speed, near, clear = bufs
        sense = (
            self._qpos, self._qvel, self._goal, self._walls, each, self._mv_r, _REACH,
            self._reach_r, self._far, poses, atan_args, speed, near, clear,
        )  # fmt: skip
        if rolled is None:
            kernels.sense_poses(self._state, idx, *sense)
            due = near.any()
        else:
            states, sens, start = rolled
            st, hit, pose = self._state, self._collided, self._pose
            j = kernels.settle_sense(
                states, sens, start, self._span, self._hit_adr, st, hit, pose, prev, idx, *sense
            )
            if j >= 0:
                self._diverged(idx, rolled)
            due = j < -1
        angles = np.arctan2(atan_args[0], atan_args[1])  # numpy's: headings, goal directions
        casts, spine = self._casts, self._spine
        # the cells in the last kernel: the ``spine`` model's, from the poses alone
        fused = self._want_cells and fan is None and spine is not None
        stored = bool(casts) or (self._want_cells and not fused)
        if stored:  # the headings are in ``poses`` before the rays are aimed or cells computed
            kernels.store_poses(
                idx, poses, angles, speed, clear, self._pose, self._speed, self._clear
            )
        m, d, hit = self.model, self._scratch, self._hit_adr
        if len(self._mv) and (casts or due):
            self._scratch_views["mocap_pos"][:, 2] = MOVER_HEIGHT / 2
        for j in np.flatnonzero(near & ~self._collided[idx]) if due else ():
            # a touch that began in the step's last substep shows only in the final state
            if len(self._mv):
                d.mocap_pos[:, :2] = movers[j] if own else movers
            mujoco.mj_setState(m, d, self._state[idx[j]], _STATE)
            mujoco.mj_kinematics(m, d)
            mujoco.mj_collision(m, d)
            mujoco.mj_sensorPos(m, d)  # the contact sensor
            if d.sensordata[hit] > 0:
                self._collided[idx[j]] = True
        if casts:
            # the rays see walls and movers only, never the robot: only the movers need placing
            rays = [(c, *c.prepare(poses)) for c in casts]
            apart = own and len(self._mv)  # each agent's own movers placed before its casts
            if len(self._mv) and not own:
                d.mocap_pos[:, :2] = movers
            if not apart:
                mujoco.mj_kinematics(m, d)
            for j in range(len(idx)):
                if apart:
                    d.mocap_pos[:, :2] = movers[j]
                    mujoco.mj_kinematics(m, d)
                for c, vec, pnt, dist in rays:
                    c.cast_one(d, pnt[j], vec[j], dist[j])
            if self._want_radar:
                self._radar[idx] = self.radar.readings(rays[0][3])
        if self._want_cells and fan is not None:
            _, vec, _, dist = rays[-1]
            points = self._points[idx] = fan.points(poses, vec, dist)
            self._cells[idx] = navigation_cells(
                self.border, poses, speed, self._goal, movers, self.sensor_radius, points
            )
        ends, grid = spine if spine is not None else self._no_spine
        if self._want_cells and fan is None:
            if len(self._ahead):  # the movers' coming way too
                movers = self._seen_movers(movers, idx if own else None)
                each = movers if own else self._every_agent(movers, n)
            if not fused:
                cells = kernels.sense_cells(
                    poses, speed, self._goal, angles[n:], self.sensor_radius, V_MAX,
                    False, ends, each, grid,
                )  # fmt: skip
                cells[:, cells_mod.BORDER] = self.border.border(poses, movers)
                self._cells[idx] = cells
        run, before = (idx, prev) if prev is not None else (self._no_idx, self._no_prev)
        w, h = self._size
        kernels.finish_sensing(
            idx, not stored, poses, angles, speed, clear, self._pose, self._speed, self._clear,
            fused, self._goal, self.sensor_radius, V_MAX, ends, each, grid, self._cells,
            run, before, self._path, self._collided, self._arrived, self._arrive_dist, w, h,
        )  # fmt: skip

    def _sense_one(self, i: int, prev: np.ndarray | None = None) -> None:
        """``_sense`` of one agent with the shared movers and no ray fan, operation for
        operation, in three compiled calls and one ``arctan2`` (the Gymnasium env's every step);
        with ``prev`` (its position before the step) ``_finish_step``'s bookkeeping too."""
        nm = len(self._mv)
        movers = self._shared_centres()[None] if nm else self._no_movers(1)
        args, speeds = self._atan_args, self._one_speed
        if i == 0:
            idx, poses = self._idx1, self._pose1
        else:
            idx, poses = np.array([i]), self._pose[i : i + 1]
        pose = poses[0]
        kernels.sense_poses(
            self._state, idx, self._qpos, self._qvel, self._goal, self._walls, movers,
            self._mv_r, _REACH, self._reach_r, self._far,
            poses, args, speeds, self._one_near, self._one_clear,
        )  # fmt: skip
        pose[2], goal_angle = np.arctan2(args[0], args[1]).tolist()  # numpy's, as ``_sense``
        near = bool(self._one_near[0])
        self._clear[i] = self._one_clear[0]
        self._speed[i] = speeds[0]
        m, d, v = self.model, self._scratch, self._scratch_views
        if nm:
            v["mocap_pos"][:, 2] = MOVER_HEIGHT / 2
            v["mocap_pos"][:, :2] = movers[0]
        if near and not self._collided[i]:  # a touch the step found needs no second check
            mujoco.mj_setState(m, d, self._state[i], _STATE)
            mujoco.mj_kinematics(m, d)
            mujoco.mj_collision(m, d)
            mujoco.mj_sensorPos(m, d)  # the contact sensor
            if v["sensordata"][self._hit_adr] > 0:
                self._collided[i] = True
        if self._want_radar:
            mujoco.mj_kinematics(m, d)
            vec, dist = self._vec1, self._dist1
            a = self.radar.fan.angles + pose[2]
            vec[:, 0] = np.cos(a)
            vec[:, 1] = np.sin(a)
            pnt = np.array([pose[0], pose[1], SENSOR_HEIGHT])
            self.radar.cast_one(d, pnt, vec, dist)
        if self._want_cells:
            spine = self._spine
            ends, grid = spine if spine is not None else self._no_spine
            self._one_angle[0] = goal_angle
            if len(self._ahead):  # the movers' coming way too
                movers = self._seen_movers(movers[0])[None]
            cells = kernels.sense_cells(
                poses, speeds, self._goal, self._one_angle, self.sensor_radius, V_MAX,
                spine is not None, ends, movers, grid,
            )[0]  # fmt: skip
            if spine is None:
                cells[cells_mod.BORDER] = self.border.border(poses, movers)[0]
            self._cells[i] = cells
        run = self._no_idx if prev is None else idx
        w, h = self._size
        kernels.one_finish(
            run,
            self._pose,
            self._no_prev if prev is None else prev,
            self._path,
            self._collided,
            self._arrived,
            self._goal,
            self._arrive_dist,
            w,
            h,
            self._dist1,
            self.radar.radius,
            self._radar[i] if self._want_radar else self._no_radar,
        )

    def state(self) -> State:
        """A copy of the current state of every agent."""
        s = object.__new__(State)  # a frozen dataclass's fields, set without its __init__
        s.__dict__.update(
            t=self.t,
            pose=self._pose.copy(),
            speed=self._speed.copy(),
            path_length=self._path.copy(),
            collided=self._collided.copy(),
            arrived=self._arrived.copy(),
            cells=self._cells.copy(),
            radar=self._radar.copy(),
            movers=self.mover_positions(self._own),
        )
        return s
