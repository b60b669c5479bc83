"""Statistics of the results: the paper's comparison of algorithms on one maze (Kruskal-Wallis on
fitness and path length, chi-square on success, Dunn's post-hoc test, critical-difference
diagrams) and comparisons over independent runs (per-run rates, exact permutation and
Mann-Whitney tests over seeds, bootstrap intervals over runs).

The unit of every comparison is the independent run (the seed). The paper's tests take one
value per run (a grid row), so they are over runs already. An evaluation of a run drives many
episodes; those episodes share the run's controller and, in a maze without movers under a
fixed perturbation, can be copies of each other, so they are not independent trials: the
functions below first reduce each run to its rate (``per_run_rates``) and test and bootstrap
those. ``pooled_interval`` (episodes pooled over runs, Clopper-Pearson) is only for a figure
labelled as pooled.

Every function of the paper's tests takes the runs grouped by algorithm
(``{"neat-nc": [...], "ppo": [...]}``), keeps the groups' order, drops NaN values and empty
groups, and returns NaN where a test is undefined rather than raising.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats as ss

from neatnc_mj.algos import registry as algorithms

ALGO_ORDER = algorithms.names()
"""The registry's algorithms in its order (the paper's three first); other names follow, sorted."""


def sort_algos(names: Iterable[str]) -> list[str]:
    """Algorithm names in the paper's order, unknown ones after them alphabetically."""
    names = set(names)
    known = [a for a in ALGO_ORDER if a in names]
    return known + sorted(names - set(ALGO_ORDER))


def _groups(groups: Mapping[str, Sequence[float]]) -> dict[str, np.ndarray]:
    """The non-empty groups as float arrays without NaN, in the given order."""
    out = {}
    for name, values in groups.items():
        a = np.asarray(values, dtype=float).ravel()
        a = a[~np.isnan(a)]
        if a.size:
            out[name] = a
    return out


def kruskal_undefined(groups: Mapping[str, Sequence[float]]) -> str | None:
    """Why Kruskal-Wallis (and Dunn) cannot be computed on ``groups``; None if it can."""
    g = _groups(groups)
    if len(g) < 2:
        return "fewer than 2 algorithms have values"
    if np.ptp(np.concatenate(list(g.values()))) == 0:
        return "all values are identical"
    return None


def kruskal_p(groups: Mapping[str, Sequence[float]]) -> float:
    """Kruskal-Wallis p-value (``scipy.stats.kruskal``, tie-corrected H, chi-square with
    k - 1 df) that the groups come from one distribution; NaN when undefined."""
    if kruskal_undefined(groups):
        return math.nan
    return float(ss.kruskal(*_groups(groups).values()).pvalue)


def contingency_table(successes: Mapping[str, Sequence[bool]]) -> pd.DataFrame:
    """The algorithms x [success, failure] table of run counts (empty groups dropped)."""
    rows = {a: [sum(map(bool, v)), len(v) - sum(map(bool, v))] for a, v in successes.items()}
    rows = {a: r for a, r in rows.items() if sum(r)}
    return pd.DataFrame.from_dict(rows, orient="index", columns=["success", "failure"])


def chi_square_undefined(successes: Mapping[str, Sequence[bool]]) -> str | None:
    """Why the chi-square test cannot be computed on ``successes``; None if it can."""
    t = contingency_table(successes)
    if len(t) < 2:
        return "fewer than 2 algorithms have runs"
    if not t["success"].any():
        return "no run succeeded"
    if not t["failure"].any():
        return "every run succeeded"
    return None


def chi_square_p(successes: Mapping[str, Sequence[bool]]) -> float:
    """Chi-square p-value of independence of algorithm and success
    (``scipy.stats.chi2_contingency`` on the algorithms x [success, failure] table); NaN when
    undefined. It keeps scipy's default ``correction=True``, which applies Yates' continuity
    correction only when the table has one degree of freedom (two algorithms); with three
    algorithms (2 df) it is Pearson's plain chi-square."""
    if chi_square_undefined(successes):
        return math.nan
    return float(ss.chi2_contingency(contingency_table(successes).to_numpy()).pvalue)


def dunn(groups: Mapping[str, Sequence[float]], p_adjust: str | None = "holm") -> pd.DataFrame:
    """Dunn's post-hoc p-values (``scikit_posthocs.posthoc_dunn``, tie-corrected, two-sided,
    adjusted by ``p_adjust``) as an algorithm x algorithm frame with 1 on the diagonal; all
    off-diagonal values NaN when Kruskal-Wallis is undefined."""
    import scikit_posthocs as sp

    g = _groups(groups)
    names = list(g)
    if kruskal_undefined(g):
        m = np.full((len(names), len(names)), np.nan)
        np.fill_diagonal(m, 1.0)
        return pd.DataFrame(m, index=names, columns=names)
    long = pd.DataFrame(
        {
            "value": np.concatenate(list(g.values())),
            "algo": np.repeat(names, [len(a) for a in g.values()]),
        }
    )
    p = sp.posthoc_dunn(long, val_col="value", group_col="algo", p_adjust=p_adjust, sort=False)
    return p.loc[names, names].astype(float)


def mean_ranks(groups: Mapping[str, Sequence[float]], higher_is_better: bool) -> dict[str, float]:
    """Each algorithm's mean rank in the pooled sample (``scipy.stats.rankdata``, ties get the
    average rank), rank 1 being the best value: what a critical-difference diagram places."""
    g = _groups(groups)
    if not g:
        return {}
    pooled = np.concatenate(list(g.values()))
    ranks = ss.rankdata(-pooled if higher_is_better else pooled)
    parts = np.split(ranks, np.cumsum([len(a) for a in g.values()])[:-1])
    return {name: float(r.mean()) for name, r in zip(g, parts, strict=True)}


def cd_diagram(
    groups: Mapping[str, Sequence[float]],
    higher_is_better: bool,
    path: str | Path,
    title: str,
    alpha: float = 0.05,
) -> Path:
    """Write a critical-difference diagram PNG (``scikit_posthocs.critical_difference_diagram``)
    of the algorithms' mean ranks; a bar joins algorithms whose Dunn (Holm) p-value is above
    ``alpha``. An undefined Dunn test counts as no difference."""
    import scikit_posthocs as sp

    from neatnc_mj.viz.plots import new_figure, save_png

    ranks = mean_ranks(groups, higher_is_better)
    if not ranks:
        raise ValueError(f"{title}: no values to rank")
    sig = dunn(groups).fillna(1.0)
    fig = new_figure(6.0, 1.2 + 0.35 * len(ranks))
    ax = fig.subplots()
    sp.critical_difference_diagram(
        ranks,
        sig,
        alpha=alpha,
        ax=ax,
        label_fmt_left="{label} ({rank:.2f})",
        label_fmt_right="({rank:.2f}) {label}",
    )
    ax.set_title(f"{title}\nmean rank (1 = best); bar: Dunn-Holm p > {alpha:g}", pad=18)
    return save_png(fig, path)


def maze_tests(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The paper's three tests on the rows of one maze: ``fitness``, ``path`` (Kruskal-Wallis;
    path lengths of the successful runs only: a run that crashes at once has a short path)
    and ``success`` (chi-square) p-values, ``n`` runs per algorithm, ``algos`` in the paper's
    order, and ``undefined``: for each test, why it is NaN (None when it is defined)."""
    mazes = {r.get("maze") for r in rows}
    if len(mazes) > 1:
        raise ValueError(f"maze_tests takes the rows of one maze, got mazes {sorted(mazes)}")
    algos = sort_algos(r["algo"] for r in rows)
    fitness = by_algo(rows, "fitness", algos)
    path = successful_paths(rows, algos)
    success = {a: [bool(r.get("success")) for r in rows if r["algo"] == a] for a in algos}
    return {
        "algos": algos,
        "n": {a: len(v) for a, v in success.items()},
        "fitness": kruskal_p(fitness),
        "path": kruskal_p(path),
        "success": chi_square_p(success),
        "undefined": {
            "fitness": kruskal_undefined(fitness),
            "path": kruskal_undefined(path),
            "success": chi_square_undefined(success),
        },
    }


def successful_paths(
    rows: Sequence[Mapping[str, Any]], algos: Sequence[str] | None = None
) -> dict[str, list[float]]:
    """Path lengths (cm) of the runs that reached the goal, grouped by algorithm."""
    algos = sort_algos(r["algo"] for r in rows) if algos is None else algos
    return by_algo([r for r in rows if r.get("success")], "path_length", algos)


def by_algo(
    rows: Sequence[Mapping[str, Any]], field: str, algos: Sequence[str] | None = None
) -> dict[str, list[float]]:
    """The numeric ``field`` of the rows grouped by algorithm (missing values skipped)."""
    algos = sort_algos(r["algo"] for r in rows) if algos is None else algos
    return {
        a: [float(r[field]) for r in rows if r["algo"] == a and r.get(field) is not None]
        for a in algos
    }


# Comparisons over independent runs.

EXACT_LIMIT = 200_000
"""The most rearrangements a permutation test enumerates; above it, it samples that many."""


def per_run_rates(successes: Sequence[int], episodes: Sequence[int] | int) -> np.ndarray:
    """Each run's success rate: ``successes[i] / episodes[i]`` (one ``episodes`` for all)."""
    k = np.asarray(successes, dtype=float)
    n = np.broadcast_to(np.asarray(episodes, dtype=float), k.shape)
    if k.ndim != 1 or np.any(n <= 0) or np.any(k < 0) or np.any(k > n):
        raise ValueError(f"need 0 <= successes <= episodes per run, got {successes}, {episodes}")
    return k / n


def _diff_of_means(x: np.ndarray, y: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean(x, axis=axis) - np.mean(y, axis=axis)


def _rearrangements(n: int, m: int | None = None) -> int:
    """How many ways an independent (``m`` given) or paired permutation test rearranges."""
    return math.comb(n + m, n) if m is not None else 2**n


def _exact_split_p(x: np.ndarray, y: np.ndarray) -> float:
    """The exact two-sided p of the difference of means over every split of the pooled runs
    (``scipy.stats.permutation_test``'s definition: twice the smaller tail, the observed split
    counted), enumerated through each split's sum of the first group, which fixes the statistic.
    Splits within 100 machine epsilons of the largest value count as ties: scipy's tolerance is
    relative to the statistic, which misses true ties of rates such as k/100 when the
    difference is small."""
    pooled = np.concatenate([x, y])
    n, m = x.size, y.size
    total = pooled.sum()
    splits = np.fromiter(
        itertools.chain.from_iterable(itertools.combinations(range(n + m), n)),
        dtype=np.intp,
        count=math.comb(n + m, n) * n,
    ).reshape(-1, n)
    first = pooled[splits].sum(axis=1)
    null = first / n - (total - first) / m
    obs = x.sum() / n - (total - x.sum()) / m
    gamma = 100 * np.finfo(float).eps * max(abs(obs), float(np.abs(pooled).max()))
    less, greater = np.mean(null <= obs + gamma), np.mean(null >= obs - gamma)
    return float(min(1.0, 2 * min(less, greater)))


def permutation_p(a: Sequence[float], b: Sequence[float], seed: int = 0) -> float:
    """Two-sided p-value that runs ``a`` and ``b`` (one value each, e.g. per-run rates) come
    from one distribution: the permutation test of the difference of means over every split of
    the pooled runs into groups of their sizes (exact up to ``EXACT_LIMIT`` splits; above it
    ``scipy.stats.permutation_test`` samples that many with ``seed``). With 5 runs a side the
    smallest possible p is 2/252 = 0.008; NaN when a side is empty or every value is the same."""
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if not x.size or not y.size or np.ptp(np.concatenate([x, y])) == 0:
        return math.nan
    if _rearrangements(x.size, y.size) <= EXACT_LIMIT:
        return _exact_split_p(x, y)
    r = ss.permutation_test(
        (x, y), _diff_of_means, permutation_type="independent", vectorized=True,
        n_resamples=EXACT_LIMIT, rng=np.random.default_rng(seed),
    )  # fmt: skip
    return float(r.pvalue)


def paired_permutation_p(a: Sequence[float], b: Sequence[float], seed: int = 0) -> float:
    """Two-sided p-value of the mean of the paired differences ``a[i] - b[i]`` (the same run
    under two conditions): every flip of the differences' signs (``scipy.stats.permutation_test``
    with ``permutation_type="samples"``; exact up to ``EXACT_LIMIT``). With 5 pairs the smallest
    possible p is 2/32 = 0.0625; NaN when every difference is 0."""
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if x.shape != y.shape or x.ndim != 1:
        raise ValueError(f"paired runs need equal lengths, got {x.shape} and {y.shape}")
    if not x.size or not np.any(x - y):
        return math.nan
    exact = _rearrangements(x.size) <= EXACT_LIMIT
    r = ss.permutation_test(
        (x - y,), lambda d, axis=-1: np.mean(d, axis=axis), permutation_type="samples",
        vectorized=True, n_resamples=np.inf if exact else EXACT_LIMIT,
        rng=np.random.default_rng(seed),
    )  # fmt: skip
    return float(r.pvalue)


def mann_whitney_p(a: Sequence[float], b: Sequence[float]) -> float:
    """Two-sided Mann-Whitney U p-value over runs (``scipy.stats.mannwhitneyu``, its default
    method: exact without ties and for small samples, else the tie-corrected normal
    approximation); NaN when a side is empty or every value is the same."""
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if not x.size or not y.size or np.ptp(np.concatenate([x, y])) == 0:
        return math.nan
    return float(ss.mannwhitneyu(x, y, alternative="two-sided").pvalue)


def bootstrap_ci(
    values: Sequence[float], confidence: float = 0.95, n_resamples: int = 10_000, seed: int = 0
) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean over runs: ``scipy.stats.bootstrap``
    resampling the runs (not their episodes) with replacement. With few runs it is narrower
    than the truth (5 runs: a 95% interval covers less than 95%); a single run gives its own
    value twice."""
    x = np.asarray(values, dtype=float)
    if not x.size:
        return math.nan, math.nan
    if x.size == 1 or np.ptp(x) == 0:
        return float(x[0]), float(x[0])
    r = ss.bootstrap(
        (x,), np.mean, confidence_level=confidence, n_resamples=n_resamples,
        method="percentile", rng=np.random.default_rng(seed),
    )  # fmt: skip
    return float(r.confidence_interval.low), float(r.confidence_interval.high)


def bootstrap_diff_ci(
    a: Sequence[float],
    b: Sequence[float],
    confidence: float = 0.95,
    n_resamples: int = 10_000,
    seed: int = 0,
) -> tuple[float, float]:
    """Percentile bootstrap interval of ``mean(a) - mean(b)``, each group's runs resampled on
    their own (``scipy.stats.bootstrap`` with two samples)."""
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if not x.size or not y.size:
        return math.nan, math.nan
    if np.ptp(x) == 0 and np.ptp(y) == 0:
        d = float(x[0] - y[0])
        return d, d
    r = ss.bootstrap(
        (x, y), _diff_of_means, confidence_level=confidence, n_resamples=n_resamples,
        method="percentile", vectorized=True, rng=np.random.default_rng(seed),
    )  # fmt: skip
    return float(r.confidence_interval.low), float(r.confidence_interval.high)


def pooled_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Exact (Clopper-Pearson) interval of ``k`` successes in ``n`` episodes pooled over runs:
    it treats the episodes as independent trials, which episodes of a few runs are not, so a
    table shows it labelled as pooled and never compares recipes with it."""
    ci = ss.binomtest(int(k), int(n)).proportion_ci(confidence, method="exact")
    return float(ci.low), float(ci.high)


def compare_runs(a: Sequence[float], b: Sequence[float], seed: int = 0) -> dict[str, float]:
    """Runs ``a`` against runs ``b`` (independent seeds): the two means, the difference, its
    bootstrap 95% interval over runs, and the exact permutation and Mann-Whitney p-values."""
    lo, hi = bootstrap_diff_ci(a, b, seed=seed)
    return {
        "mean_a": float(np.mean(a)),
        "mean_b": float(np.mean(b)),
        "diff": float(np.mean(a) - np.mean(b)),
        "diff_ci": (lo, hi),
        "permutation_p": permutation_p(a, b, seed=seed),
        "mann_whitney_p": mann_whitney_p(a, b),
    }


def wilson_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a success rate ``k / n`` over ``n`` trials taken as independent
    (episodes pooled: of one controller, or of several runs as if they were one)."""
    if n < 1:
        return math.nan, math.nan
    ci = ss.binomtest(int(k), int(n)).proportion_ci(confidence, method="wilson")
    return float(ci.low), float(ci.high)
