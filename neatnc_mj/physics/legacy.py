"""A simulator pickled before it was split into parts (one flat ``__dict__``), made into today's.

PPO's checkpoints hold their envs, and so their simulators: one written by an older version
goes on from where it was, bit for bit (``tests/test_sim.py``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from neatnc_mj.physics.movers import Movers
from neatnc_mj.physics.sensing.senses import Senses
from neatnc_mj.physics.state import FREE_TRAVEL, REACH, Agents
from neatnc_mj.physics.stepping import Stepper
from neatnc_mj.world.mjcf import CLEAR_FLAGS, clear_spec


def _made(cls: type, fields: dict[str, Any]) -> Any:
    """An instance of ``cls`` with ``fields``, its derived parts computed (as on unpickling)."""
    obj = object.__new__(cls)
    obj.__setstate__(fields)
    return obj


def from_flat(state: dict[str, Any]) -> dict[str, Any]:
    """The ``__dict__`` of today's simulator from an older, flat one's pickled ``state``."""
    s = dict(state)
    s.setdefault("perturb", None)
    s.setdefault("_perturber", None)
    s.setdefault("one_robot_path", True)
    s.setdefault("profile", False)
    timings = {"physics_s": 0.0, "physics_agents": 0, "sensing_s": 0.0, "sensed": 0}
    s.setdefault("timings", timings)
    n, pert, border, model = s["n_agents"], s["perturb"], s["border"], s["model"]
    ag = Agents(
        state=s.pop("_state"), pose=s.pop("_pose"), speed=s.pop("_speed"), path=s.pop("_path"),
        collided=s.pop("_collided"), arrived=s.pop("_arrived"), cells=s.pop("_cells"),
        radar=s.pop("_radar"), kin_v=s.pop("_kin_v"), points=s.pop("_points"),
        clear=s.pop("_clear", np.zeros(n, dtype=bool)),
    )  # fmt: skip
    movers = _made(
        Movers,
        dict(
            table=s.pop("_mv"), nominal_speed=s.pop("_mv_speed"),
            own_speed=s.pop("_own_speed", None), phase=s.pop("_phase"), own=s.pop("_own"),
            pins=s.pop("_pins", {}), n_agents=n, substeps=s["substeps"],
            mocap_buf=s.pop("_mocap_buf"), mocap_own=s.pop("_mocap_own"),
            top_speed=pert.high("mover_speed") if pert is not None else 1.0,
            ahead=getattr(border, "ahead", 0.0),
        ),
    )  # fmt: skip
    threads, maze = s.pop("_threads"), s["maze"]
    clear = clear_spec(maze, timestep=model.opt.timestep).compile()
    clear.opt.disableflags |= CLEAR_FLAGS
    walls = np.array([[w.x0, w.y0, w.x1, w.y1] for w in maze.walls]).reshape(-1, 4)
    stepper = _made(
        Stepper,
        dict(
            model=model, clear_model=clear, maze=maze.name, walls=walls,
            counts={"clear": 0, "rerun": 0}, substeps=s["substeps"], hit=s["_hit_adr"],
            datas=threads, nthread=s.pop("_rollout"), nstate=s.pop("_nstate"),
            perturber=s["_perturber"], timings=s["timings"], ctrl=s.pop("_ctrl"),
            out_state=s.pop("_out_state"), out_sens=s.pop("_out_sens"),
        ),
    )  # fmt: skip
    observe = s["observe"]
    senses = _made(
        Senses,
        dict(
            maze_name=s["maze"].name, model=model, agents=ag, movers=movers, border=border,
            radar=s["radar"], want_cells="cells" in observe, want_radar="radar" in observe,
            sensor_radius=s["sensor_radius"], hit=s.pop("_hit_adr"), span=stepper.span,
            scratch=s.pop("_scratch"), perturber=s["_perturber"], walls=s.pop("_walls"),
            goal=s.pop("_goal"), arrive_dist=s.pop("_arrive_dist"), size=tuple(s["maze"].size),
            qvel=s.pop("_qvel"), far=REACH + FREE_TRAVEL,
        ),
    )  # fmt: skip
    keep = (
        "observe", "perturb", "maze", "n_agents", "substeps", "sensor_radius", "rng", "motion",
        "model", "border", "cells", "radar", "timings", "_state0", "_perturber", "t", "profile",
        "one_robot_path",
    )  # fmt: skip
    out = {k: s[k] for k in keep}
    out.update(_stepper=stepper, _agents=ag, _movers=movers, _senses=senses, live=ag.live())
    return out
