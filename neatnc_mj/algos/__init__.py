"""The algorithms: a registry and one driver per family (NEAT, PPO, classical controllers).

Callers ask ``get(name)`` and its ``driver``; nobody branches on a family's name."""

from neatnc_mj.algos.loading import controller_info, load_run
from neatnc_mj.algos.registry import AlgorithmError, get, label, names, register, unregister

__all__ = [
    "AlgorithmError", "controller_info", "get", "label", "load_run", "names", "register",
    "unregister",
]  # fmt: skip
