"""Sensing models of the border cells: what "an obstacle occupies a cell" means for the robot.

One option, ``cells``, names the model everywhere (``Simulator``, the Gymnasium env,
``neatnc evolve --cells``, ``neatnc experiment --cells``, ``train-ppo --cells``, a run's record):

* ``spine`` (the default): exact occupancy of the obstacles' spines: a wall's centre line (its
  box eroded by half its thickness) and a mover's centre. The paper's code sees walls this way
  (its points lie on the centre lines) without its 20 cm sampling. See ``docs/fidelity.md``.
* ``geometry``: exact occupancy of the true shapes, the paper's words: a cell fires when a wall
  box or a mover disc intersects the cell's square within R. No sampling, no occlusion.
* ``paper``: the authors' points: every wall a row of points 20 cm apart on its centre line, every
  mover one point at its centre, each point within R counted whether hidden or not.
* ``rays``: a fan of ``mj_multiRay`` rays from the robot's centre: what a lidar-like robot sees
  (only the faces in its line of sight).

Options separate the factors (``MODEL:key=value,...``): ``geometry:walls=spine,movers=shape``
(walls seen from their centre line, movers by their whole disc), ``paper:spacing=0.02`` (denser
points), ``rays:n=72``, ``spine:mover_value=0.5`` (a cell that only a mover occupies reads 0.5
instead of 1, so a network can tell the mover from a wall), ``spine:ahead=1`` (each mover is
also seen where it will be over the next second: a cue to its motion; both study factors of
issue 24). Every
model reads the obstacles from the compiled MuJoCo model (wall box geoms, mover cylinders on mocap
bodies) and the movers' current positions.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import ClassVar

import mujoco
import numpy as np

from neatnc_mj.core.errors import NeatncError
from neatnc_mj.physics.sensing import cells as cells_mod
from neatnc_mj.physics.sensing.occupancy import Occupancy
from neatnc_mj.physics.sensing.rays import N_RAYS, RayFan
from neatnc_mj.world.mjcf import GROUP_OBSTACLE

DEFAULT_CELLS = "spine"
"""The border-cell model of every run that does not name one."""
SHAPES = ("shape", "spine")


class SensingError(NeatncError, ValueError):
    """A run's sensing options are bad: its message names the option (``--cells``, ...)."""


def obstacles(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """The static boxes (B, 5: x, y, hx, hy, yaw) and the mover radii (M,) of a world, read from
    its geoms (group 1: box geoms on the world body; cylinders on mocap bodies, in mocap order)."""
    boxes, radii = [], {}
    for g in range(model.ngeom):
        if model.geom_group[g] != GROUP_OBSTACLE:
            continue
        body, kind = model.geom_bodyid[g], model.geom_type[g]
        if body == 0 and kind == mujoco.mjtGeom.mjGEOM_BOX:
            w, _, _, z = model.geom_quat[g]
            yaw = 2.0 * np.arctan2(z, w)
            boxes.append([*model.geom_pos[g, :2], *model.geom_size[g, :2], yaw])
        elif model.body_mocapid[body] >= 0 and kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            radii[int(model.body_mocapid[body])] = float(model.geom_size[g, 0])
        else:
            raise ValueError(f"border cells: unsupported obstacle geom {model.geom(g).name!r}")
    return np.array(boxes).reshape(-1, 5), np.array([radii[i] for i in sorted(radii)])


def spine(boxes: np.ndarray) -> np.ndarray:
    """Boxes eroded by half their thickness: a wall's centre line (a box of zero width)."""
    out = np.array(boxes, dtype=np.float64).reshape(-1, 5)
    e = out[:, 2:4].min(1, keepdims=True)
    out[:, 2:4] -= e
    return out


def spine_points(boxes: np.ndarray, spacing: float) -> np.ndarray:
    """(K, 2) points ``spacing`` apart along each box's centre line, from one end: the paper's
    obstacle points (its 20 x 20 px wall squares' centres) when ``spacing`` is 0.2 m."""
    pts = []
    for x, y, hx, hy, yaw in spine(boxes):
        half = max(hx, hy)
        s = np.arange(int(np.floor(2 * half / spacing + 1e-9)) + 1) * spacing - half
        a = yaw if hx >= hy else yaw + np.pi / 2
        pts.append(np.stack([x + s * np.cos(a), y + s * np.sin(a)], -1))
    return np.concatenate(pts) if pts else np.zeros((0, 2))


class BorderModel:
    """A border-cell model: ``border(poses, movers, cast)`` -> (n, 9) grids of 0/1."""

    name: ClassVar[str]
    casts_rays: ClassVar[bool] = False
    """Whether the model casts rays in MuJoCo (then the simulator calls ``cast`` per agent)."""

    def bind(self, model: mujoco.MjModel, radius: float) -> None:
        """Read what the model needs from the compiled world."""
        raise NotImplementedError

    def border(self, poses: np.ndarray, movers: np.ndarray) -> np.ndarray:
        """(n, 9) border grids of ``poses`` (n, 3) with ``movers`` (M, 2) or (n, M, 2) centres."""
        raise NotImplementedError

    def segments(self, radius: float) -> tuple[np.ndarray, np.ndarray] | None:
        """The walls as segments and the cell grid for ``kernels.segments_border`` where the
        model is exactly that test at ``radius`` (the ``spine`` model); None otherwise."""
        return None

    def spec(self) -> str:
        """The canonical name: a preset's name, or ``model:key=value,...`` (non-defaults)."""
        opts = {f.name: getattr(self, f.name) for f in fields(self)}  # type: ignore[arg-type]
        for name, (cls, preset) in PRESETS.items():
            if cls is type(self) and {**_defaults(cls), **preset} == opts:
                return name
        diff = {k: v for k, v in opts.items() if _defaults(type(self))[k] != v}
        return self.name + (":" + ",".join(f"{k}={v}" for k, v in diff.items()) if diff else "")


@dataclass
class Rays(BorderModel):
    """A fan of ``n`` horizontal rays; the border cells of the hit points (line of sight)."""

    n: int = N_RAYS
    name: ClassVar[str] = "rays"
    casts_rays: ClassVar[bool] = True

    def bind(self, model: mujoco.MjModel, radius: float) -> None:
        self.fan = RayFan(model, self.n, radius)
        self.radius = radius

    def border_from_points(self, poses: np.ndarray, points: np.ndarray) -> np.ndarray:
        return _points_border(poses, points, self.radius)


@dataclass
class Geometry(BorderModel):
    """Exact occupancy of walls and movers as their true shapes (``shape``) or spines."""

    walls: str = "shape"
    movers: str = "shape"
    mover_value: float = 1.0
    """What a cell that only movers occupy reads (a wall's cell reads 1); below 1 needs the
    spines of both (``spine:mover_value=V``)."""
    ahead: float = 0.0
    """Seconds of the movers' coming way the cells show beside where they are: each mover is
    also seen where its law puts it at each of the next ``ahead / 0.1 s`` control steps (a cue
    to its motion in the same nine cells; needs ``movers=spine``: ``spine:ahead=S``)."""
    reach: str = "fixed"
    """``fixed``: the cells span the sensor radius R (the paper's); ``auto``: each agent's cells
    span ``auto_reach`` of its distance to the nearest wall (``spine:reach=auto``, issue 39: in
    wide halls the cells reach the walls, in narrow corridors they resolve them)."""
    name: ClassVar[str] = "geometry"

    def bind(self, model: mujoco.MjModel, radius: float) -> None:
        boxes, self._radii = obstacles(model)
        self._occ = Occupancy(spine(boxes) if self.walls == "spine" else boxes, radius)
        if self.movers == "spine":
            self._radii = np.zeros_like(self._radii)
        self._derive()

    def _derive(self) -> None:
        self._points = self._occ.segments and not self._radii.any()
        """Segments and points only (the ``spine`` model): the compiled test."""

    def __setstate__(self, state: dict) -> None:
        """Unpickle, filling what older versions did not keep (a PPO checkpoint's simulator)."""
        self.__dict__.update(state)
        self._derive()

    def segments(self, radius: float) -> tuple[np.ndarray, np.ndarray] | None:
        if not self._points or radius != self._occ.radius or self.mover_value != 1.0:
            return None
        if self.reach != "fixed":
            return None
        return self._occ._ends, self._occ._grid

    def border(self, poses: np.ndarray, movers: np.ndarray) -> np.ndarray:
        if self.reach == "auto":
            from neatnc_mj.physics.sensing.reach import auto_border

            return auto_border(self, poses, movers)
        if self._points and self.mover_value != 1.0:
            return self._occ.points_border_apart(poses, movers, self.mover_value)
        if self._points:
            return self._occ.points_border(poses, movers)
        discs = np.concatenate(
            [movers, np.broadcast_to(self._radii, movers.shape[:-1])[..., None]], -1
        )
        return self._occ.border(poses, discs)


@dataclass
class Points(BorderModel):
    """The authors' points: wall centre lines sampled ``spacing`` apart, mover centres."""

    spacing: float = 0.2
    name: ClassVar[str] = "paper"

    def bind(self, model: mujoco.MjModel, radius: float) -> None:
        self._walls = spine_points(obstacles(model)[0], self.spacing)
        self.radius = radius

    def border(self, poses: np.ndarray, movers: np.ndarray) -> np.ndarray:
        n = len(poses)
        walls = np.broadcast_to(self._walls, (n, *self._walls.shape))
        mv = movers if movers.ndim == 3 else np.broadcast_to(movers, (n, *movers.shape))
        return _points_border(poses, np.concatenate([walls, mv], 1), self.radius)


def navigation_cells(
    model: BorderModel,
    poses: np.ndarray,
    speeds: np.ndarray,
    goal: np.ndarray,
    movers: np.ndarray,
    radius: float,
    points: np.ndarray | None = None,
) -> np.ndarray:
    """(n, 21) cells: place grid, head direction and speed from ``cells.encode_batch``, the
    border grid from ``model`` (from the fan's hit ``points`` for ``rays``)."""
    out = cells_mod.encode_trusted(poses, speeds, goal, radius)
    if points is not None:
        out[:, cells_mod.BORDER] = model.border_from_points(poses, points)  # type: ignore[attr-defined]
    else:
        out[:, cells_mod.BORDER] = model.border(poses, movers)
    return out


def _points_border(poses: np.ndarray, points: np.ndarray, radius: float) -> np.ndarray:
    speeds = np.zeros(len(poses))
    return cells_mod.encode_batch(poses, speeds, poses[0, :2], points, radius=radius)[
        :, cells_mod.BORDER
    ]


MODELS: dict[str, type[BorderModel]] = {m.name: m for m in (Rays, Geometry, Points)}
PRESETS: dict[str, tuple[type[BorderModel], dict[str, object]]] = {
    "spine": (Geometry, {"walls": "spine", "movers": "spine"}),
    "geometry": (Geometry, {}),
    "paper": (Points, {}),
    "rays": (Rays, {}),
}


def _defaults(cls: type[BorderModel]) -> dict[str, object]:
    return {f.name: f.default for f in fields(cls)}  # type: ignore[arg-type]


def _usage() -> str:
    return (
        "choose spine, geometry, paper or rays, with options as MODEL:key=value "
        "(geometry:walls=shape|spine,movers=shape|spine; spine:mover_value=V,ahead=S,"
        "reach=fixed|auto; "
        "paper:spacing=M; "
        "rays:n=N)"
    )


def parse_cells(text: str) -> BorderModel:
    """The model a ``cells`` option names (ValueError with a one-line reason otherwise)."""
    name, _, rest = str(text).strip().partition(":")
    if name in PRESETS:
        cls, opts = PRESETS[name]
        opts = dict(opts)
    elif name in MODELS:
        cls, opts = MODELS[name], {}
    else:
        raise ValueError(f"unknown cells model {text!r}: {_usage()}")
    defaults = _defaults(cls)
    for part in filter(None, rest.split(",")):
        key, eq, value = part.partition("=")
        if not eq or key not in defaults:
            raise ValueError(f"bad option {part!r} in cells {text!r}: {_usage()}")
        kind = type(defaults[key])
        try:
            opts[key] = kind(value)
        except ValueError:
            raise ValueError(
                f"bad value {value!r} for {key} in cells {text!r}: {_usage()}"
            ) from None
    model = cls(**opts)
    for key in ("walls", "movers"):
        if getattr(model, key, "shape") not in SHAPES:
            raise ValueError(f"{key} must be shape or spine in cells {text!r}")
    value = getattr(model, "mover_value", 1.0)
    if not 0.0 < value <= 1.0:
        raise ValueError(f"mover_value must be in (0, 1] in cells {text!r}")
    if value != 1.0 and (model.walls, model.movers) != ("spine", "spine"):  # type: ignore[attr-defined]
        raise ValueError(
            f"mover_value needs the spines of walls and movers (spine:mover_value=V), got {text!r}"
        )
    ahead = getattr(model, "ahead", 0.0)
    if not 0.0 <= ahead <= 10.0 or abs(ahead * 10 - round(ahead * 10)) > 1e-9:
        raise ValueError(f"ahead must be 0 to 10 s in steps of 0.1 s in cells {text!r}")
    if ahead and model.movers != "spine":  # type: ignore[attr-defined]
        raise ValueError(f"ahead needs the movers' spines (spine:ahead=S), got {text!r}")
    if getattr(model, "reach", "fixed") not in ("fixed", "auto"):
        raise ValueError(f"reach must be fixed or auto in cells {text!r}")
    spines = (getattr(model, "walls", ""), getattr(model, "movers", "")) == ("spine", "spine")
    if getattr(model, "reach", "fixed") == "auto" and not spines:
        raise ValueError(f"reach=auto needs the spines of walls and movers, got {text!r}")
    if getattr(model, "n", 1) < 1 or not getattr(model, "spacing", 1.0) > 0:
        raise ValueError(f"rays:n must be >= 1 and paper:spacing > 0 in cells {text!r}")
    return model


def canonical_cells(text: str) -> str:
    """The canonical spelling of a ``cells`` option (checked)."""
    return parse_cells(text).spec()


def check_sensing(cells: str, radar_range: float) -> str:
    """Check a run's sensing options; the canonical ``cells`` (SensingError naming the option)."""
    try:
        canonical = canonical_cells(cells)
    except ValueError as e:
        raise SensingError(f"--cells: {e}") from None
    if not radar_range > 0:
        raise SensingError(f"--radar-range must be > 0 (m), got {radar_range}")
    return canonical
