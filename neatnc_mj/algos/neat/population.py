"""The final generation of an evolution run, re-simulated: every genome's path, checked
against the fitness it was given."""

from __future__ import annotations

import warnings

import numpy as np

from neatnc_mj.algos.driver import FITNESS_TOL
from neatnc_mj.runs.folder import RunFolder, RunFolderError, RunInfo
from neatnc_mj.task.episode import Trace, with_perturb_seed
from neatnc_mj.task.spec import TaskSpec


def final_population_traces(info: RunInfo, trust: bool = False) -> list[Trace]:
    """Traces of the final generation's population, re-simulated with that generation's movers.
    The population is in ``checkpoint.pkl``, a pickle, read only if this user's key signed it
    (or with ``trust``); otherwise, or where there is none (an exported folder), the winner is
    drawn alone, with a warning."""
    from neatnc_mj.algos.neat.evaluator import evaluate_genomes
    from neatnc_mj.core.io import UntrustedFile, read_signed_pickle

    algo = info.spec["algo"]
    ck, st = RunFolder(info.path).checkpoint, RunFolder(info.path).stats
    if not ck.is_file() or not st.is_file():
        warnings.warn(
            f"{info.path} has no checkpoint.pkl (an exported run?): the final generation's "
            "paths are not drawn, only the winner's",
            stacklevel=2,
        )
        return []
    try:
        ckpt = read_signed_pickle(ck, trust)
    except UntrustedFile as e:
        warnings.warn(f"{e}; only the winner's path is drawn", stacklevel=2)
        return []
    except Exception as e:  # noqa: BLE001 (unpickling raises anything at all)
        raise RunFolderError(f"{ck} is unreadable (truncated or corrupt: {e})") from None
    try:
        stats = RunFolder(info.path).read_stats()
        genomes = list(ckpt["population"].population.values())
        last = stats[-1]
        if "phases" in last:
            phases = np.asarray(last["phases"], dtype=np.float64)
        else:  # a run from before the phases were recorded: draw them again from the seed
            from neatnc_mj.algos.neat.state import generation_phases

            phases = generation_phases(
                int(info.spec["seed"]), len(info.maze.movers), int(last["generation"])
            )
    except (OSError, ValueError, KeyError, IndexError, AttributeError, TypeError) as e:
        raise RunFolderError(f"{info.path}: cannot read the final population: {e}") from None
    if not genomes:
        return []
    n = len(genomes)
    res = evaluate_genomes(
        info.maze,
        algo,
        str(RunFolder(info.path).config),
        genomes,
        phases,
        record=range(n),
        options=with_perturb_seed(
            TaskSpec.of(info.spec).options, (last.get("perturb_seeds") or [None])[0]
        ),
    )
    for i, g in enumerate(genomes):
        stored = getattr(g, "fitness", None)
        if stored is not None and not abs(float(res.fitness[i]) - stored) <= FITNESS_TOL:
            raise RunFolderError(
                f"{info.path}: genome {g.key} of the final population re-simulates to "
                f"{float(res.fitness[i])!r}, the run stored {stored!r}"
            )
    return [res.traces[i] for i in range(n)]
