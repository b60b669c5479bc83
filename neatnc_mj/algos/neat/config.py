"""NEAT configs of the evolved algorithms: the shipped neat-python INI files, checked before a run
starts, and the networks their genomes make."""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

import neat

from neatnc_mj.algos import registry as algorithms
from neatnc_mj.core.errors import NeatncError


class EvolveError(NeatncError, ValueError):
    """A bad evolution request: unknown algorithm, bad config, an out folder in use."""


ALGOS = {n: algorithms.REGISTRY[n] for n in algorithms.names("neat")}
"""The evolved algorithms (the ``neat`` family of ``neatnc_mj.algos.registry``)."""


def default_config_path(algo: str) -> Path:
    """The shipped neat-python INI of ``algo``."""
    return Path(str(resources.files("neatnc_mj") / "configs" / check_algo(algo).config))


def check_algo(algo: str) -> algorithms.Algorithm:
    """The registry entry of an evolved algorithm, or a one-line ``AlgorithmError``."""
    return algorithms.get(algo, ("neat",), "evolved algorithm")


def load_config(algo: str, path: str | Path | None = None, pop: int | None = None) -> neat.Config:
    """Load and check a neat-python config for ``algo`` (the shipped one if ``path`` is None)."""
    spec = check_algo(algo)
    p = Path(path) if path is not None else default_config_path(algo)
    if not p.is_file():
        raise EvolveError(f"config file {p} does not exist")
    try:
        cfg = neat.Config(
            neat.DefaultGenome,
            neat.DefaultReproduction,
            neat.DefaultSpeciesSet,
            neat.DefaultStagnation,
            str(p),
        )
    except Exception as e:  # neat-python raises bare Exception, RuntimeError, NameError, ...
        msg = " ".join(str(e).split()) or type(e).__name__
        raise EvolveError(f"config {p} is rejected by neat-python: {msg}") from None
    g = cfg.genome_config
    if g.num_inputs != spec.n_inputs:
        raise EvolveError(
            f"config {p} has num_inputs = {g.num_inputs}, but {algo} feeds {spec.n_inputs} "
            f"inputs ({spec.observation}); set num_inputs = {spec.n_inputs}"
        )
    if g.num_outputs != 2:
        raise EvolveError(
            f"config {p} has num_outputs = {g.num_outputs}; the robot needs 2 (angular, linear)"
        )
    if pop is not None:
        if pop < 2:
            raise EvolveError(f"--pop must be at least 2, got {pop}")
        cfg.pop_size = pop
    _check_later_errors(cfg, p)
    return cfg


MAX_HIDDEN = 200
"""The most hidden nodes a config may start genomes with."""


def _check_later_errors(cfg: neat.Config, p: Path) -> None:
    """What neat-python accepts when it reads a config but fails on (or runs forever with) only
    later, in the first generation: refused now, before a run folder is made."""
    g = cfg.genome_config
    for kind, default, options, defs in (
        ("activation", g.activation_default, g.activation_options, g.activation_defs),
        ("aggregation", g.aggregation_default, g.aggregation_options, g.aggregation_function_defs),
    ):
        names = options if isinstance(options, list) else str(options).split()
        for name in [default, *names]:
            if name != "random" and not defs.is_valid(name):
                raise EvolveError(
                    f"config {p}: unknown {kind} function {name!r} (in {kind}_default or "
                    f"{kind}_options)"
                )
    if cfg.reproduction_config.elitism < 0:
        raise EvolveError(f"config {p}: elitism must be >= 0")
    if not 0 < cfg.reproduction_config.survival_threshold <= 1:
        raise EvolveError(f"config {p}: survival_threshold must be in (0, 1]")
    if not cfg.species_set_config.compatibility_threshold > 0:
        raise EvolveError(
            f"config {p}: compatibility_threshold = "
            f"{cfg.species_set_config.compatibility_threshold} must be > 0"
        )
    if not 0 <= g.num_hidden <= MAX_HIDDEN:
        raise EvolveError(
            f"config {p}: num_hidden = {g.num_hidden} must be between 0 and {MAX_HIDDEN}"
        )


def make_net(genome: Any, config: neat.Config) -> Any:
    """The phenotype: recurrent (NEAT-NC) or feed-forward (vanilla NEAT), as the config says."""
    if config.genome_config.feed_forward:
        return neat.nn.FeedForwardNetwork.create(genome, config)
    return neat.nn.RecurrentNetwork.create(genome, config)


# ---------------------------------------------------------------- evaluation

_WORKER_CONFIGS: dict[tuple[str, str], neat.Config] = {}
