"""Perturbations: what separates one simulation from a real robot, as one spec string.

A spec is a comma-separated list of ``name=value`` or ``name=lo:hi`` (drawn uniformly per
episode: domain randomisation), or a preset name (``PRESETS``), or presets and names together
(later ones win): ``"flip=0.05,delay=1,friction=0.6:1.4"``, ``"default"``,
``"default,delay=2"``. Every draw comes from the episode's own generator (``Simulator.reset``'s
``perturb_seed``), so a perturbed run is as reproducible as a nominal one; no spec is today's
exact simulation, bit for bit, and so is a spec whose every value is nominal.

=================  ==========  ======================================================
name               nominal     what it does
=================  ==========  ======================================================
``flip``           0           each border and place cell flipped with probability p,
                               every step
``radar_noise``    0           Gaussian noise on each radar reading (sigma, fraction
                               of the range; readings kept in [0, 1])
``radar_dropout``  0           each radar reading lost (reads 1.0, nothing seen) with
                               probability p, every step
``heading_noise``  0           Gaussian noise (sigma, degrees) on the heading the goal
                               cells (place grid, head direction) are computed with
``wheel_noise``    0           Gaussian noise on each wheel's commanded speed (sigma,
                               fraction of the top wheel speed), every step
``motor``          1           motor-strength scale: the wheels' torque limit
``delay``          0           commands applied k control steps late (integer; the
                               robot waits, stopped, for the first k)
``friction``       1           scale of the floor's and wheels' sliding friction
``mass``           1           scale of the chassis' mass and inertia
``wheel_radius``   1           the wheels' true radius as a fraction of the nominal
                               one, axles moved with it (the chassis sits as before;
                               the controller's commands assume the nominal radius)
``mover_speed``    1           scale of every mover's speed
``timestep``       0.01        another physics timestep (s; one value, dividing 0.1)
=================  ==========  ======================================================
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from neatnc_mj.core.errors import NeatncError
from neatnc_mj.physics.sensing import cells as cells_mod
from neatnc_mj.world.mjcf import floor_pair_friction


class PerturbError(NeatncError, ValueError):
    """A malformed perturbation spec."""


@dataclass(frozen=True)
class Knob:
    """One kind of perturbation: its nominal value, its bounds and its group."""

    nominal: float
    low: float
    high: float
    group: str
    """``sensor``, ``actuator`` (applied each step), or ``physics`` (the episode's model)."""
    integer: bool = False
    fixed: bool = False
    """Takes one value, never a range (the timestep builds the simulator's model)."""
    unit: str = ""


KNOBS: dict[str, Knob] = {
    "flip": Knob(0.0, 0.0, 1.0, "sensor", unit="probability"),
    "radar_noise": Knob(0.0, 0.0, 1.0, "sensor", unit="fraction of the range"),
    "radar_dropout": Knob(0.0, 0.0, 1.0, "sensor", unit="probability"),
    "heading_noise": Knob(0.0, 0.0, 180.0, "sensor", unit="deg"),
    "wheel_noise": Knob(0.0, 0.0, 1.0, "actuator", unit="fraction of the top wheel speed"),
    "motor": Knob(1.0, 0.05, 10.0, "physics", unit="x torque limit"),
    "delay": Knob(0, 0, 50, "actuator", integer=True, unit="control steps"),
    "friction": Knob(1.0, 0.01, 10.0, "physics", unit="x sliding friction"),
    "mass": Knob(1.0, 0.1, 10.0, "physics", unit="x chassis mass"),
    "wheel_radius": Knob(1.0, 0.5, 1.5, "physics", unit="x wheel radius"),
    "mover_speed": Knob(1.0, 0.0, 5.0, "physics", unit="x mover speed"),
    "timestep": Knob(0.01, 1e-4, 0.1, "physics", fixed=True, unit="s"),
}
"""Every perturbation, by its spec name."""

PRESETS: dict[str, str] = {
    "default": (
        "flip=0.05,radar_noise=0.05,radar_dropout=0.05,heading_noise=5,wheel_noise=0.05,"
        "motor=0.8:1.2,delay=0:1,friction=0.7:1.3,mass=0.8:1.2,wheel_radius=0.97:1.03,"
        "mover_speed=0.8:1.2"
    ),
}
"""Named specs: ``default`` is the level ``docs/robustness.md`` reports at (a small indoor
robot's usual noise and model error; each figure from its ``neatnc robustness`` curve)."""

STOP = (0.0, -1.0)
"""The action that commands no motion (angular 0, linear at its minimum, 0 m/s)."""


@dataclass(frozen=True)
class Perturbation:
    """A parsed spec: each named knob's range (lo, hi); lo == hi for a fixed value."""

    ranges: tuple[tuple[str, float, float], ...]

    @property
    def spec(self) -> str:
        """The canonical spec string (knobs in ``KNOBS`` order)."""

        def num(x: float, integer: bool) -> str:
            return str(int(x)) if integer else f"{x:g}"

        parts = []
        for name, lo, hi in self.ranges:
            k = KNOBS[name]
            val = num(lo, k.integer) if lo == hi else f"{num(lo, k.integer)}:{num(hi, k.integer)}"
            parts.append(f"{name}={val}")
        return ",".join(parts)

    def __contains__(self, name: str) -> bool:
        return any(n == name for n, _, _ in self.ranges)

    def high(self, name: str) -> float:
        """The largest value ``name`` can take (its nominal if not in the spec)."""
        return next((hi for n, _, hi in self.ranges if n == name), KNOBS[name].nominal)

    @property
    def timestep(self) -> float | None:
        """The spec's physics timestep, or None for the simulator's own."""
        return next((lo for n, lo, _ in self.ranges if n == "timestep"), None)

    @property
    def moves_robot(self) -> bool:
        """Whether it perturbs the actuators or the physics (which the ``kinematic`` motion
        does not simulate), not only the sensors."""
        return any(KNOBS[n].group != "sensor" for n, _, _ in self.ranges if n != "timestep")

    def draw(self, rng: np.random.Generator) -> dict[str, float]:
        """One episode's values of every knob (the nominal one where the spec is silent): each
        knob in ``KNOBS`` order takes one draw from ``rng`` if the spec gives it a range."""
        out = {n: float(k.nominal) for n, k in KNOBS.items()}
        for name, lo, hi in self.ranges:
            if lo == hi:
                out[name] = lo
            elif KNOBS[name].integer:
                out[name] = float(rng.integers(int(lo), int(hi) + 1))
            else:
                out[name] = float(rng.uniform(lo, hi))
        return out


def parse_perturb(spec: str | Perturbation | None) -> Perturbation | None:
    """The perturbation a spec names (None for no spec, ``""`` or ``"none"``); a
    ``PerturbError`` naming the bad part otherwise."""
    if spec is None or isinstance(spec, Perturbation):
        return spec
    if not isinstance(spec, str):
        raise PerturbError(f"a perturbation spec is a string, got {type(spec).__name__}")
    text = spec.strip()
    if text in ("", "none", "nominal"):
        return None
    values: dict[str, tuple[float, float]] = {}
    for part in _expand(text):
        name, sep, value = part.partition("=")
        name = name.strip()
        if not sep:
            raise PerturbError(
                f"perturbation {part!r}: write name=value or name=lo:hi, or a preset "
                f"({', '.join(PRESETS)})"
            )
        if name not in KNOBS:
            raise PerturbError(
                f"unknown perturbation {name!r}: use one of {', '.join(KNOBS)} (or a preset: "
                f"{', '.join(PRESETS)})"
            )
        values[name] = _parse_value(name, value.strip())
    if not values:
        return None
    ranges = tuple((n, *values[n]) for n in KNOBS if n in values)
    return Perturbation(ranges)


def _expand(text: str) -> list[str]:
    out = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            raise PerturbError(f"perturbation spec {text!r} has an empty part (two commas?)")
        out += PRESETS[part].split(",") if part in PRESETS else [part]
    return out


def _parse_value(name: str, value: str) -> tuple[float, float]:
    k = KNOBS[name]
    lo_s, sep, hi_s = value.partition(":")
    if sep and k.fixed:
        raise PerturbError(f"{name} takes one value, not a range: got {value!r}")
    try:
        lo = float(lo_s)
        hi = float(hi_s) if sep else lo
    except ValueError:
        msg = f"{name}={value}: not a number (write {name}=X or {name}=LO:HI)"
        raise PerturbError(msg) from None
    for x in (lo, hi):
        if not math.isfinite(x) or not k.low <= x <= k.high:
            raise PerturbError(f"{name}={value}: must lie in [{k.low:g}, {k.high:g}] ({k.unit})")
        if k.integer and x != int(x):
            raise PerturbError(f"{name}={value}: must be a whole number of {k.unit}")
    if lo > hi:
        raise PerturbError(f"{name}={value}: the range's low end is above its high end")
    if name == "timestep":
        steps = 0.1 / lo
        if abs(steps - round(steps)) > 1e-9:
            raise PerturbError(f"timestep={value}: must divide the 0.1 s control step")
    return lo, hi


def level_spec(kind: str, level: float) -> str:
    """The spec of one point of a robustness curve: ``kind`` at ``level`` (a preset kind
    ``default`` scales every knob's distance from nominal by ``level``)."""
    if kind in PRESETS:
        p = parse_perturb(kind)
        parts = []
        for name, lo, hi in p.ranges:
            nom = KNOBS[name].nominal
            a, b = nom + level * (lo - nom), nom + level * (hi - nom)
            if KNOBS[name].integer:
                a, b = round(a), round(b)
            parts.append(f"{name}={a:g}" if a == b else f"{name}={a:g}:{b:g}")
        return ",".join(parts)
    if kind not in KNOBS or KNOBS[kind].fixed:
        raise PerturbError(
            f"unknown perturbation kind {kind!r} for a curve: use one of "
            f"{', '.join(n for n, k in KNOBS.items() if not k.fixed)} or {', '.join(PRESETS)}"
        )
    return f"{kind}={level:g}"


def episode_seed(rng: np.random.Generator) -> int:
    """The seed of an episode's perturbation, drawn from the generator of its reset (after the
    movers' phases; only when there is a perturbation, so nominal draws stay as they were)."""
    return int(rng.integers(2**63))


def reset_seed(n_movers: int, seed: int) -> int:
    """The perturbation seed ``MazeEnv.reset(seed=seed)`` draws: what evaluation episode
    ``seed`` meets in every algorithm's evaluation."""
    from neatnc_mj.world.maze import draw_phases

    rng = np.random.default_rng(seed)
    draw_phases(rng, n_movers)
    return episode_seed(rng)


class Perturber:
    """A simulator's perturbations at run time: each agent's episode values, physics model and
    start state, noise generator and command queue.

    ``start`` begins episodes: with one seed for all agents (evolution: every genome of a
    generation meets the same draws, as it meets the same movers, so a genome's episode does not
    depend on which others share its simulator) or one per agent (the vector envs)."""

    def __init__(
        self,
        pert: Perturbation,
        model: mujoco.MjModel,
        state0: np.ndarray,
        n: int,
        settle: Callable[[mujoco.MjModel, mujoco.MjData], np.ndarray],
        clear: mujoco.MjModel | None = None,
    ) -> None:
        self.pert = pert
        self.names = {name for name, _, _ in pert.ranges}
        self.nominal_model, self.nominal_state0 = model, state0
        self.nominal_clear = model if clear is None else clear
        """The simulator's clear model (``mjcf.clear_spec``) of the nominal physics."""
        self._settle = settle
        """settle(model, data) -> the settled start state of ``model``'s robot."""
        g = mujoco.mjtObj
        ids = {
            "floor": mujoco.mj_name2id(model, g.mjOBJ_GEOM, "floor"),
            "base": mujoco.mj_name2id(model, g.mjOBJ_BODY, "robot/base"),
        }
        ids["wheels"] = [
            mujoco.mj_name2id(model, g.mjOBJ_GEOM, f"robot/{s}_wheel") for s in ("left", "right")
        ]
        ids["wheel_bodies"] = [
            mujoco.mj_name2id(model, g.mjOBJ_BODY, f"robot/{s}_wheel") for s in ("left", "right")
        ]
        if min(ids["floor"], ids["base"], *ids["wheels"], *ids["wheel_bodies"]) < 0:
            raise RuntimeError("the world lacks the floor, the robot's base or its wheels")
        self._ids = ids
        self.values: list[dict[str, float]] = [pert.draw(np.random.default_rng(0))] * n
        self.models = [model] * n
        self.clear_models = [self.nominal_clear] * n
        """Each agent's clear model: its episode's physics with only the floor contacts."""
        self.gens: list[np.random.Generator] = [np.random.default_rng(0)] * n
        self.shared = True
        depth = int(pert.high("delay")) + 1
        self._history = np.tile(np.array(STOP), (n, depth, 1))
        """(n, max delay + 1, 2) each agent's last commands, newest first."""
        self._delay = np.zeros(n, dtype=np.intp)
        self._cache: dict[tuple, tuple[mujoco.MjModel, mujoco.MjModel, np.ndarray]] = {}
        self._levels = {name: np.zeros((n, 1)) for name in KNOBS}
        """(n, 1) each agent's episode value of every knob (``_level``'s table)."""
        sizes = {"heading_noise": 1, "flip": 18, "radar_noise": 8, "radar_dropout": 8}
        kinds = [
            k for k in ("heading_noise", "flip", "radar_noise", "radar_dropout") if k in self.names
        ]
        self._obs_plan = []
        """The sensor draws of a step, in order: (kind, Gaussian?, size, slice of the draw)."""
        at = 0
        for k in kinds:
            self._obs_plan.append(
                (k, k in ("heading_noise", "radar_noise"), sizes[k], slice(at, at + sizes[k]))
            )
            at += sizes[k]

    # ------------------------------------------------------------ episodes

    def start(self, idx: np.ndarray, seeds: list[int], shared: bool) -> np.ndarray:
        """New episodes for agents ``idx``: one seed for all (``shared``) or one each; the
        agents' start states (len(idx), nstate)."""
        self.shared = shared
        out = []
        for j, i in enumerate(idx):
            if j == 0 or not shared:
                rng = np.random.default_rng(seeds[j])
                values = self.pert.draw(rng)
                model, clear, state0 = self._physics(values)
            self.values[i], self.models[i], self.gens[i] = values, model, rng
            self.clear_models[i] = clear
            self._history[i] = STOP
            self._delay[i] = int(values["delay"])
            for name, table in self._levels.items():
                table[i, 0] = values[name]
            out.append(state0)
        return np.array(out)

    def _physics(self, v: dict[str, float]) -> tuple[mujoco.MjModel, mujoco.MjModel, np.ndarray]:
        """The model, clear model and start state of an episode's physics values (the nominal
        objects when every value is nominal: the nominal simulation, bit for bit)."""
        key = tuple(v[n] for n in ("friction", "mass", "motor", "wheel_radius"))
        if key == (1.0, 1.0, 1.0, 1.0):
            return self.nominal_model, self.nominal_clear, self.nominal_state0
        if key in self._cache:
            return self._cache[key]
        m, d = self._perturbed(self.nominal_model, v)
        mc = m
        if self.nominal_clear is not self.nominal_model:
            mc, _ = self._perturbed(self.nominal_clear, v)
            floor_pair_friction(mc)
        if len(self._cache) > 64:
            self._cache.clear()
        self._cache[key] = out = (m, mc, self._settle(m, d))
        return out

    def _perturbed(
        self, nominal: mujoco.MjModel, v: dict[str, float]
    ) -> tuple[mujoco.MjModel, mujoco.MjData]:
        """A copy of ``nominal`` with an episode's physics values, and the data that set its
        constants."""
        m = copy.deepcopy(nominal)
        ids = self._ids
        for gid in (ids["floor"], *ids["wheels"]):
            m.geom_friction[gid, 0] *= v["friction"]
        m.actuator_forcerange[:] *= v["motor"]
        s = v["wheel_radius"]
        for gid, bid in zip(ids["wheels"], ids["wheel_bodies"], strict=True):
            m.geom_size[gid, 0] *= s
            m.geom_rbound[gid] *= s
            m.geom_aabb[gid, 3:] *= s
            m.body_pos[bid, 2] *= s  # the axle at the new radius: the chassis sits as before
        if v["mass"] != 1.0:
            m.body_mass[ids["base"]] *= v["mass"]
            m.body_inertia[ids["base"]] *= v["mass"]
        d = mujoco.MjData(m)
        mujoco.mj_setConst(m, d)
        return m, d

    def models_for(self, running: np.ndarray, clear: np.ndarray) -> list[mujoco.MjModel]:
        """The running agents' models: the clear one where ``clear`` (len(running),)."""
        return [
            self.clear_models[i] if c else self.models[i]
            for i, c in zip(running.tolist(), clear.tolist(), strict=True)
        ]

    def __setstate__(self, state: dict) -> None:
        """Unpickle, filling what older versions did not keep (a PPO checkpoint's simulator)."""
        self.__dict__.update(state)
        if "clear_models" not in state:
            self.nominal_clear = self.nominal_model
            self.clear_models = list(self.models)
            self._cache = {}

    def mover_speed(self, i: int) -> float:
        return self.values[i]["mover_speed"]

    # ------------------------------------------------------------ every step

    def delayed(self, a: np.ndarray, running: np.ndarray) -> np.ndarray:
        """The actions applied this step: each running agent's command of ``delay`` steps ago."""
        if "delay" not in self.names:
            return a
        h = self._history
        h[running, 1:] = h[running, :-1]
        h[running, 0] = a[running]
        out = a.copy()
        out[running] = h[running, self._delay[running]]
        return out

    def noisy_wheels(self, ctrl: np.ndarray, running: np.ndarray, top: float) -> None:
        """Gaussian noise on the wheel-speed commands ``ctrl[:r, :, :2]`` (rad/s, held over the
        step's substeps) of the running agents; ``top``: the top wheel speed."""
        if "wheel_noise" not in self.names:
            return
        noise = self._draws(running, lambda g: g.normal(size=2))
        ctrl[:, :, :2] += (self._level(running, "wheel_noise") * top * noise)[:, None, :]

    def _draws(
        self, idx: np.ndarray, draw: Callable[[np.random.Generator], np.ndarray]
    ) -> np.ndarray:
        """(len(idx), ...) one draw per agent of ``idx`` from its generator; one for all when
        the agents share their episode."""
        if self.shared:
            x = np.asarray(draw(self.gens[idx[0]]))
            return x[None] if len(idx) == 1 else np.broadcast_to(x, (len(idx), *x.shape))
        return np.array([draw(self.gens[i]) for i in idx])

    def _level(self, idx: np.ndarray, name: str) -> np.ndarray:
        """(len(idx), 1) the episode's value of ``name`` for each agent of ``idx``."""
        return self._levels[name][idx]

    def observe(
        self,
        idx: np.ndarray,
        cells: np.ndarray | None,
        radar: np.ndarray | None,
        poses: np.ndarray,
        speeds: np.ndarray,
        goal: np.ndarray,
        radius: float,
        v_max: float,
    ) -> None:
        """Sensor noise on the agents ``idx``'s fresh cells (n, 21) and radar (n, 8) rows (in
        place): goal cells from a noisy heading, cell flips, radar noise and dropouts, drawn in
        that order, each agent's from its generator (one draw for all in a shared episode)."""
        plan = self._obs_plan
        if not plan or not len(idx):
            return

        def draw(g: np.random.Generator) -> np.ndarray:
            parts = [(g.normal if gauss else g.random)(size=size) for _, gauss, size, _ in plan]
            return parts[0] if len(parts) == 1 else np.concatenate(parts)

        x = self._draws(idx, draw)
        got = {k: x[:, part] for k, _, _, part in plan}
        if cells is not None:
            if "heading_noise" in got:
                turn = (
                    np.radians(self._level(idx, "heading_noise")[:, 0]) * got["heading_noise"][:, 0]
                )
                moved = turn != 0.0
                if moved.any():
                    p = poses[moved].copy()
                    p[:, 2] += turn[moved]
                    g = cells_mod.encode_trusted(p, speeds[moved], goal, radius, v_max)
                    cells[moved, cells_mod.PLACE] = g[:, cells_mod.PLACE]
                    cells[moved, cells_mod.HEAD] = g[:, cells_mod.HEAD]
            if "flip" in got:
                flip = got["flip"] < self._level(idx, "flip")
                cells[:, :18] = np.where(flip, 1.0 - cells[:, :18], cells[:, :18])
        if radar is not None:
            if "radar_noise" in got:
                sigma = self._level(idx, "radar_noise")
                noisy = sigma[:, 0] > 0
                radar[noisy] = np.clip(radar[noisy] + (sigma * got["radar_noise"])[noisy], 0.0, 1.0)
            if "radar_dropout" in got:
                radar[got["radar_dropout"] < self._level(idx, "radar_dropout")] = 1.0
