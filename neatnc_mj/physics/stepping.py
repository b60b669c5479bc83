"""The physics of one control step: the running agents' substeps in MuJoCo, or the paper's
kinematics.

The substeps of every running agent run in C through ``mujoco.rollout`` (threaded when
``threads > 1``), which records the state and the chassis contact sensor at every substep; one
running agent (the Gymnasium env's robot, a chunk's last) runs in Python's own loop of
``mj_step1``/``mj_step2`` that stops where the sensor fires, or in one ``mj_step`` call when it
is clear of everything, the same numbers bit for bit.

The clear model: an agent that is clear of every wall and mover (the free-travel test of its
last sensing, ``Agents.clear``, and slower than ``CLEAR_SPEED``) steps in a second compiled
world whose only collisions are the robot's floor contacts (``mjcf.clear_spec``), which skips
the walls and movers in MuJoCo's collision pass. Where no wall or mover comes within contact
reach the two worlds give the same numbers bit for bit; a rollout on the clear model is
checked against that at every substep it ran (``kernels.stayed_clear``), and one that came
within reach runs again on the full model, so a step's numbers never depend on the guess. The
clear model computes no sensors either: its only one, the chassis contact sensor, reads
nothing wherever it is used.
"""

from __future__ import annotations

import math
import time
from typing import Any

import mujoco
import numpy as np
from mujoco import rollout

from neatnc_mj.physics import kernels
from neatnc_mj.physics.movers import Movers
from neatnc_mj.physics.perturb import Perturber
from neatnc_mj.physics.state import (
    CLEAR_SPEED,
    CONTROL_SPEC,
    QPOS,
    STATE_SPEC,
    TOUCH_SLACK,
    Agents,
    Rolled,
    diverged,
)
from neatnc_mj.world.maze import Maze
from neatnc_mj.world.mjcf import CONTROL_DT, GROUP_OBSTACLE, MOVER_HEIGHT, ROBOT_PREFIX
from neatnc_mj.world.robot import OMEGA_MAX, ROLLING_RADIUS, V_MAX, WHEEL_BASE, commands

_VIEWS = ("_v_ctrl", "_v_warm", "_v_sens", "_v_mocap", "_warnings")


def chassis_reach(model: mujoco.MjModel) -> tuple[float, float]:
    """How far from the robot's centre axis its chassis can touch a wall or mover: the reach
    (m) of the level chassis (its radius, MuJoCo's contact margins and ``TOUCH_SLACK``), and the
    lever: a chassis tilted by ``a`` reaches ``lever * sin(a)`` farther (the height of its top)."""
    g = model.geom(ROBOT_PREFIX + "chassis")
    obstacles = model.geom_group == GROUP_OBSTACLE
    margin = float(g.margin[0]) + float(model.geom_margin[obstacles].max(initial=0.0))
    reach = float(g.size[0]) + math.hypot(*g.pos[:2]) + margin + TOUCH_SLACK
    return reach, abs(float(g.pos[2])) + float(g.size[1])


class Stepper:
    """Steps agents of ``maze`` in its compiled ``model`` and ``clear_model`` (``n_agents`` at
    most at once, ``substeps`` a control step) on ``threads`` threads; ``timings``: the
    simulator's profile."""

    def __init__(
        self,
        model: mujoco.MjModel,
        clear_model: mujoco.MjModel,
        maze: Maze,
        n_agents: int,
        substeps: int,
        threads: int,
        timings: dict[str, float],
    ) -> None:
        self.model = model
        self.clear_model = clear_model
        """The same world with nothing but the robot's floor contacts in the collision pass and
        no sensors (``mjcf.CLEAR_FLAGS``: its rollouts' contact sensor is set to what it would
        read, nothing)."""
        self.maze = maze.name
        self.walls = np.array([[w.x0, w.y0, w.x1, w.y1] for w in maze.walls]).reshape(-1, 4)
        self.counts = {"clear": 0, "rerun": 0}
        """Agent-steps run on the clear model, and those of them that came within reach of a
        wall or mover and ran again on the full model."""
        self.substeps = substeps
        n_movers = len(maze.movers)
        if model.nsensor != 1:
            raise RuntimeError("the robot must have one sensor, the chassis contact sensor")
        self.hit = int(model.sensor_adr[model.sensor(ROBOT_PREFIX + "hit").id])
        """Where the chassis contact sensor is in ``sensordata``."""
        self.datas = [mujoco.MjData(model) for _ in range(threads)]
        """One MjData per rollout thread; the first is the one-robot path's (and the viewer's)."""
        self.nthread = threads if threads > 1 else 0
        self.runner = rollout.Rollout(nthread=self.nthread)
        self.nstate = mujoco.mj_stateSize(model, STATE_SPEC)
        self.perturber: Perturber | None = None
        self.timings = timings
        k = substeps
        self.ctrl = np.zeros((n_agents, k, 2 + 3 * n_movers))
        self.out_state = np.zeros((n_agents, k, self.nstate))
        self.out_sens = np.zeros((n_agents, k, model.nsensordata))
        self._derive()

    def _derive(self) -> None:
        """Views into the first MjData and constants (made again on unpickling)."""
        self.span = self.substeps * self.model.opt.timestep
        """Simulated seconds of a control step."""
        self.reach, self.lever = chassis_reach(self.model)
        self._ok = np.empty(len(self.ctrl), dtype=bool)
        self._idx1 = np.zeros(1, dtype=np.intp)
        d = self.datas[0]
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

    def close(self) -> None:
        """Stop the rollout threads."""
        self.runner.close()

    def __getstate__(self) -> dict[str, Any]:
        """Everything but the rollout runner and the views (made again on unpickling)."""
        state = self.__dict__.copy()
        state.pop("runner")
        for key in _VIEWS:
            state.pop(key, None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self.runner = rollout.Rollout(nthread=self.nthread)
        self._derive()

    def _timed(self, t0: float, agents: int) -> None:
        self.timings["physics_s"] += time.perf_counter() - t0
        self.timings["physics_agents"] += agents

    def rollout(
        self, a: np.ndarray, running: np.ndarray, agents: Agents, movers: Movers, profile: bool
    ) -> Rolled:
        """The running agents' substeps of one control step with actions ``a`` (n, 2), in one
        ``rollout`` call: its states, sensordata and start states."""
        r, nm = len(running), movers.count
        ctrl = self.ctrl[:r]
        # movers glide along their formula during the step and end exactly on it
        if nm and movers.own is None:
            movers.glide()
            ctrl[:, :, 2:] = movers.mocap_flat
        elif nm:
            ctrl[:, :, 2:] = movers.glide_own(running)
        pt = self.perturber
        if pt is not None:
            a = pt.delayed(a, running)
        kernels.wheel_controls(a, running, OMEGA_MAX, V_MAX, WHEEL_BASE / 2.0, ROLLING_RADIUS, ctrl)
        if pt is not None:
            pt.noisy_wheels(ctrl, running, V_MAX / ROLLING_RADIUS)
        states, sens = self.out_state[:r], self.out_sens[:r]
        start = agents.state[running]
        clear = agents.clear[running] & (agents.speed[running] < CLEAR_SPEED)
        t0 = time.perf_counter() if profile else 0.0
        self._roll(self._models(running, clear), start, ctrl, states, sens)
        rows = np.flatnonzero(clear)
        if len(rows):
            self._recheck(rows, running, start, ctrl, states, sens, movers)
        if profile:
            self._timed(t0, r)
        return states, sens, start

    def _models(self, running: np.ndarray, clear: np.ndarray) -> list[mujoco.MjModel]:
        """The running agents' models: the clear model where ``clear``."""
        pt = self.perturber
        if pt is not None:
            return pt.models_for(running, clear)
        m, mc = self.model, self.clear_model
        return [mc if c else m for c in clear.tolist()]

    def _roll(
        self,
        models: list[mujoco.MjModel],
        start: np.ndarray,
        ctrl: np.ndarray,
        states: np.ndarray,
        sens: np.ndarray,
    ) -> None:
        """One ``rollout`` call: agents from ``start`` under ``ctrl`` into ``states``, ``sens``."""
        self.runner.rollout(
            models,
            self.datas,
            start,
            ctrl,
            control_spec=CONTROL_SPEC,
            skip_checks=True,
            nstep=self.substeps,
            state=states,
            sensordata=sens,
        )

    def _recheck(
        self,
        rows: np.ndarray,
        running: np.ndarray,
        start: np.ndarray,
        ctrl: np.ndarray,
        states: np.ndarray,
        sens: np.ndarray,
        movers: Movers,
    ) -> None:
        """Run again on the full model the rollouts ``rows`` ran on the clear model where the
        chassis came within reach of a wall or mover at a substep (``kernels.stayed_clear``)."""
        ok = self._ok[: len(rows)]
        bad = kernels.stayed_clear(
            states, start, ctrl, rows, QPOS, self.walls, movers.radii, self.reach, self.lever, ok
        )
        self.counts["clear"] += len(rows)
        sens[rows, :, self.hit] = 0.0  # the contact sensor: not computed, no contact
        if not bad:
            return
        redo = rows[~ok]
        self.counts["rerun"] += len(redo)
        again = (np.empty((len(redo), *states.shape[1:])), np.empty((len(redo), *sens.shape[1:])))
        full = self._models(running[redo], np.zeros(len(redo), dtype=bool))
        self._roll(full, start[redo], ctrl[redo], *again)
        states[redo], sens[redo] = again

    def lone(
        self,
        i: int,
        a0: float,
        a1: float,
        synced: bool,
        agents: Agents,
        movers: Movers,
        t: int,
        profile: bool,
    ) -> int:
        """Agent ``i``'s physics of control step ``t`` in the first MjData, as ``rollout``
        computes it: where it is clear, the substeps in one ``mj_step`` call on the clear model
        (and again on the full model should it end within reach of a wall or mover), else in a
        loop of ``mj_step1``/``mj_step2`` that stops at the state where the contact sensor
        fires; its state and ``collided`` set (``synced``: the data holds its state already);
        the substep it touched at, or -1."""
        k, nm = self.substeps, movers.count
        d = self.datas[0]
        pt = self.perturber
        m, mc = (self.model, self.clear_model) if pt is None else (pt.models[i], pt.clear_models[i])
        clear = bool(agents.clear[i]) and agents.speed[i] < CLEAR_SPEED
        # robot.commands, then robot.wheel_speeds, as ``kernels.wheel_controls`` computes them
        omega = OMEGA_MAX * min(max(a0, -1.0), 1.0)
        speed = V_MAX * min(max((a1 + 1.0) * 0.5, 0.0), 1.0)
        half = omega * (WHEEL_BASE / 2.0)
        start = agents.state[i]
        t_end = start[0] + self.span
        if not synced:  # else the data holds this state since the last step's end
            mujoco.mj_setState(m, d, start, STATE_SPEC)
        self._v_warm.fill(0.0)  # as ``rollout`` starts every call (no initial warmstart)
        ctrl = self._v_ctrl
        ctrl[0] = (speed - half) / ROLLING_RADIUS
        ctrl[1] = (speed + half) / ROLLING_RADIUS
        if pt is not None:
            ctrl = ctrl[None, None, :]  # as the general path's (agents, substeps, 2)
            pt.noisy_wheels(ctrl, self._idx1, V_MAX / ROLLING_RADIUS)
        touched = -1
        t0 = time.perf_counter() if profile else 0.0
        if clear:
            # nothing within reach during the step (the sensing measured it at this pose and
            # these movers): no contact, so the movers' glide cannot change the robot's
            # numbers; the substeps in one call, in the world without walls and movers
            if nm:
                self._v_mocap[:, :2] = movers.shared()
            mujoco.mj_step(mc, d, nstep=k)
            self.counts["clear"] += 1
            walls, now = self.walls, movers.shared()
            if not kernels.out_of_reach(
                d.qpos, 0, walls, now, movers.reach, self.reach, self.lever
            ):
                self.counts["rerun"] += 1  # within reach at its end: the full model's loop
                mujoco.mj_setState(m, d, start, STATE_SPEC)
                self._v_warm.fill(0.0)
                clear = False
        if not clear:
            if nm:
                movers.glide()
            sensed, hit, mocap, buf = self._v_sens, self.hit, self._v_mocap, movers.mocap_buf
            for j in range(k):
                if nm:
                    mocap[:] = buf[j]
                mujoco.mj_step1(m, d)
                if sensed[hit] > 0:
                    touched = j
                    break
                mujoco.mj_step2(m, d)
        if profile:
            self._timed(t0, 1)
        if touched != 0:
            mujoco.mj_getState(m, d, start, STATE_SPEC)
        bad = self._warnings[0].number + self._warnings[1].number + self._warnings[2].number
        if bad != self._bad or (
            touched < 0 and not (abs(d.time - t_end) <= 1e-9 and math.isfinite(sum(start.tolist())))
        ):
            self._bad = bad
            raise diverged([i], t, self.maze)
        agents.collided[i] = touched >= 0
        return touched

    def kinematic(self, a: np.ndarray, running: np.ndarray, agents: Agents, pose: np.ndarray):
        """The paper's 2D kinematics instead of physics (``motion="kinematic"``) for the running
        agents at ``pose`` (r, 3): heading += 0.12 clip(out0); v <- 0.9 v + 0.1 target; a move
        of v along the new heading per 0.1 s step, written into their states."""
        target, _ = commands(a[running])
        th = pose[:, 2] + OMEGA_MAX * CONTROL_DT * np.clip(a[running, 0], -1.0, 1.0)
        v = agents.kin_v[running] = 0.9 * agents.kin_v[running] + 0.1 * target
        c, s = np.cos(th), np.sin(th)
        st = agents.state[running]
        q, qv = QPOS, QPOS + self.model.nq
        st[:, 0] += CONTROL_DT
        st[:, q] += c * v * CONTROL_DT
        st[:, q + 1] += s * v * CONTROL_DT
        st[:, q + 3 : q + 7] = np.column_stack([np.cos(th / 2), 0 * th, 0 * th, np.sin(th / 2)])
        st[:, qv : qv + self.model.nv] = 0.0
        st[:, qv], st[:, qv + 1] = c * v, s * v
        agents.state[running] = st
