"""A lever tried as a study script, not an option: a cost for lingering by the mover.

``neatnc`` with every episode's fitness (evolution's, so also the winner's pick) charged ``P``
in its collision term for each control step a robot's centre spends within ``D`` m of a mover's;
evaluation (``neatnc evaluate``) scores arrivals as always. The section 6 runs, seeds 0-4:

    for s in 0 1 2 3 4; do
      d=runs/gen/neat-nc-geo-wary2-0.6-s$s
      python docs/generalization/scripts/mover_cost.py 2 0.6 evolve --algo neat-nc \\
        --fitness geodesic --train-mazes random:30@0:movers=1 --mazes-per-generation 3 \\
        --generations 10 --pop 50 --seed $s --workers 1 --out $d --quiet
      neatnc evaluate $d --mazes random:100@1000:movers=1 --phases 1 --out $d/eval-held.json
      neatnc evaluate $d --mazes random:100@1000 --phases 1 --out $d/eval-held-nomovers.json
    done
"""

import sys

import numpy as np

from neatnc_mj.task import episode


def charge(cost: float, reach: float):  # noqa: ANN201
    """A step hook (``episode.STEP_HOOKS``) that charges ``cost`` in the collision term for each
    step a robot that ran it ends within ``reach`` of a mover."""

    def hook(ep: episode.Episode, ran: np.ndarray) -> None:
        mv = ep.state.movers
        if len(ran) and mv.size:
            pos = ep.state.pose[ran, :2]
            m = mv[None] if mv.ndim == 2 else mv[ran]
            d = np.sqrt(((pos[:, None, :] - m) ** 2).sum(-1)).min(axis=1)
            ep.total.sums["collision"][ran] -= cost * (d < reach)

    return hook


if __name__ == "__main__":
    cost, reach = float(sys.argv[1]), float(sys.argv[2])
    episode.STEP_HOOKS.append(charge(cost, reach))
    from neatnc_mj.cli.main import main

    sys.exit(main(sys.argv[3:]))
