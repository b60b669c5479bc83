"""rl-zoo3's train, enjoy and record_video for the neatnc-mj ids, shipped with the package.

    python -m neatnc_mj.envs.zoo train --algo ppo --env NeatNC/SMaze-v0 -f logs --seed 0
    python -m neatnc_mj.envs.zoo enjoy --algo ppo --env NeatNC/SMaze-v0 -f logs -n 1000 --no-render
    python -m neatnc_mj.envs.zoo record_video --algo ppo --env NeatNC/SMaze-v0 -f logs -n 1000
    python -m neatnc_mj.envs.zoo hyperparams  # the path of the shipped PPO hyperparameters

Each tool runs as ``python -m rl_zoo3.TOOL`` with the same arguments, after this process has
imported ``neatnc_mj`` (so the ids are registered: rl-zoo3 does not know the ``neatnc_mj:``
prefix, and ``record_video`` has no ``--gym-packages``). ``train --algo ppo`` (rl-zoo3's default
algorithm) gets ``--conf-file`` with ``ppo.yml`` beside this file unless it is given one.
"""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

TOOLS = ("train", "enjoy", "record_video")
"""The rl-zoo3 modules this runs."""
HYPERPARAMS = Path(__file__).with_name("ppo.yml")
"""rl-zoo3 hyperparameters for the three paper ids: the paper's PPO with 8 envs a rollout."""
USAGE = f"usage: python -m neatnc_mj.envs.zoo {{{','.join(TOOLS)},hyperparams}} [rl-zoo3 arguments]"


def _value(args: list[str], *names: str) -> str | None:
    """The value of the last option among ``names`` in ``args`` (``--x v`` or ``--x=v``)."""
    found = None
    for i, a in enumerate(args):
        key, eq, val = a.partition("=")
        if key in names:
            found = val if eq else (args[i + 1] if i + 1 < len(args) else "")
    return found


ZOO_PPO = "ppo"
"""rl-zoo3's name of PPO (its default ``--algo``), the algorithm the shipped file is for."""


def zoo_args(tool: str, args: list[str]) -> list[str]:
    """The arguments rl-zoo3's ``tool`` is run with for ``args``: ``train`` of PPO without a
    ``--conf-file`` gets the shipped hyperparameters, everything else is passed as it is."""
    if tool not in TOOLS:
        raise ValueError(f"unknown rl-zoo3 tool {tool!r}: choose one of {', '.join(TOOLS)}")
    ppo = _value(args, "--algo") in (None, ZOO_PPO)  # rl-zoo3's default algorithm is PPO
    if tool == "train" and ppo and _value(args, "--conf-file", "-conf") is None:
        return [*args, "--conf-file", str(HYPERPARAMS)]
    return list(args)


def main(argv: list[str] | None = None) -> int:
    """Run rl-zoo3's tool ``argv[0]`` with the package's ids registered; 2 on a bad call."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(USAGE, file=sys.stdout if argv else sys.stderr)
        return 0 if argv else 2
    tool, args = argv[0], argv[1:]
    if tool == "hyperparams":
        print(HYPERPARAMS)
        return 0
    try:
        args = zoo_args(tool, args)
    except ValueError as e:
        print(f"neatnc_mj.envs.zoo: {e}\n{USAGE}", file=sys.stderr)
        return 2
    try:
        import rl_zoo3  # noqa: F401
    except ImportError:
        print("neatnc_mj.envs.zoo: rl-zoo3 is not installed (pip install rl-zoo3)", file=sys.stderr)
        return 2
    import neatnc_mj  # noqa: F401  (registers the ids)

    sys.argv = [f"rl_zoo3.{tool}", *args]
    runpy.run_module(f"rl_zoo3.{tool}", run_name="__main__", alter_sys=True)
    return 0
