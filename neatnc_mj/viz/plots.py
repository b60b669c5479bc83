"""Figures of the experiment report: headless matplotlib figures saved atomically as PNG, and
the convergence curves (NEAT best fitness per generation, PPO episode return per step bin)."""

from __future__ import annotations

import sys
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from neatnc_mj.core.io import atomic_path

if TYPE_CHECKING:
    from matplotlib.figure import Figure

PPO_BIN_STEPS = 4096
"""Width of a PPO convergence bin in environment steps (a typical PPO rollout size)."""


def new_figure(width: float, height: float) -> Figure:
    """A matplotlib figure that draws without a display and touches no pyplot state."""
    import matplotlib

    if "matplotlib.pyplot" not in sys.modules:
        # Headless by default; a session that already chose a backend (a notebook) keeps it,
        # which is harmless since the figure below is drawn by Agg whatever the backend.
        matplotlib.use("Agg")
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def save_png(fig: Figure, path: str | Path, dpi: int = 120) -> Path:
    """Write ``fig`` to ``path`` as PNG, atomically (a temporary file beside it, then a rename)."""
    path = Path(path)
    with atomic_path(path, suffix=".tmp.png") as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    return path


def _quiet_nan_stats(curves: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean, min and max over runs (rows), ignoring NaN; a column with no value stays NaN."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns: "empty slice"
        return np.nanmean(curves, 0), np.nanmin(curves, 0), np.nanmax(curves, 0)


def _forward_fill(row: np.ndarray) -> np.ndarray:
    """``row`` with each NaN after the first value replaced by the last value before it."""
    out = row.copy()
    last = np.nan
    for i, v in enumerate(out):
        if np.isnan(v):
            out[i] = last
        else:
            last = v
    return out


def best_fitness_curves(runs: Sequence[Sequence[Mapping[str, Any]]], n_gens: int = 0) -> np.ndarray:
    """Best fitness per generation (at least ``n_gens`` of them), one row per NEAT run (its
    ``stats.json`` list); a run that stopped early (it reached the fitness threshold) carries
    its last value forward."""
    series = []
    for stats in runs:
        by_gen = {
            int(s["generation"]): float(s["best_fitness"])
            for s in stats
            if s.get("generation") is not None and s.get("best_fitness") is not None
        }
        if by_gen:
            series.append(by_gen)
    if not series:
        return np.empty((0, 0))
    n = max(n_gens, max(max(d) for d in series) + 1)
    out = np.full((len(series), n), np.nan)
    for i, d in enumerate(series):
        for g, v in d.items():
            out[i, g] = v
        out[i] = _forward_fill(out[i])
    return out


def ppo_return_curves(
    checkpoints: Sequence[Mapping[str, Any]], bin_steps: int = PPO_BIN_STEPS
) -> tuple[np.ndarray, np.ndarray]:
    """Steps at the end of each bin, and per run (rows) the mean return of the episodes that
    ended in each ``bin_steps``-step bin; an empty bin carries the run's last value forward."""
    runs = []
    for ck in checkpoints:
        eps = np.asarray([(e[0], e[1]) for e in ck.get("episodes") or []], dtype=float)
        if eps.size:
            runs.append(eps)
    if not runs:
        return np.empty(0), np.empty((0, 0))
    n_bins = int(max(r[:, 0].max() for r in runs) // bin_steps) + 1
    out = np.full((len(runs), n_bins), np.nan)
    for i, eps in enumerate(runs):
        idx = (eps[:, 0] // bin_steps).astype(int)
        count = np.bincount(idx, minlength=n_bins)
        total = np.bincount(idx, weights=eps[:, 1], minlength=n_bins)
        with np.errstate(invalid="ignore", divide="ignore"):
            out[i] = np.where(count > 0, total / np.maximum(count, 1), np.nan)
        out[i] = _forward_fill(out[i])
    return (np.arange(n_bins) + 1.0) * bin_steps, out


def convergence_plot(
    neat_runs: Mapping[str, Sequence[Sequence[Mapping[str, Any]]]],
    ppo_runs: Sequence[Mapping[str, Any]],
    path: str | Path,
    title: str,
    labels: Mapping[str, str] | None = None,
) -> Path:
    """Write the convergence PNG of one maze: NEAT algorithms' best fitness per generation and
    (if any) PPO's episode return per training step, each the mean over runs with a min-max
    band. ``neat_runs`` maps an algorithm to its runs' ``stats.json`` lists."""
    labels = labels or {}
    neat = {a: best_fitness_curves(r) for a, r in neat_runs.items()}
    neat = {a: c for a, c in neat.items() if c.size}
    n_gens = max((c.shape[1] for c in neat.values()), default=0)
    neat = {a: best_fitness_curves(neat_runs[a], n_gens) for a in neat}  # one common length
    steps, ppo = ppo_return_curves(ppo_runs)
    panels = int(bool(neat)) + int(ppo.size > 0)
    if not panels:
        raise ValueError(f"{title}: no NEAT stats and no PPO episodes to plot")
    fig = new_figure(5.0 * panels, 3.6)
    axes = list(np.atleast_1d(fig.subplots(1, panels)))
    if neat:
        ax = axes.pop(0)
        for algo, curves in neat.items():
            mean, lo, hi = _quiet_nan_stats(curves)
            gens = np.arange(curves.shape[1])
            (line,) = ax.plot(gens, mean, label=f"{labels.get(algo, algo)} (n={len(curves)})")
            ax.fill_between(gens, lo, hi, color=line.get_color(), alpha=0.2, linewidth=0)
        ax.set(xlabel="generation", ylabel="best fitness", title="NEAT: best of each generation")
        ax.legend(loc="lower right", fontsize="small")
        ax.grid(alpha=0.3)
    if ppo.size:
        ax = axes.pop(0)
        mean, lo, hi = _quiet_nan_stats(ppo)
        (line,) = ax.plot(steps, mean, label=f"{labels.get('ppo', 'PPO')} (n={len(ppo)})")
        ax.fill_between(steps, lo, hi, color=line.get_color(), alpha=0.2, linewidth=0)
        ax.set(
            xlabel="training steps",
            ylabel=f"episode return (mean per {PPO_BIN_STEPS} steps)",
            title="PPO: episode return",
        )
        ax.legend(loc="lower right", fontsize="small")
        ax.grid(alpha=0.3)
    fig.suptitle(f"{title} (line: mean over runs, band: min-max)")
    return save_png(fig, path)


def success_bars(
    families: Sequence[str],
    controllers: Sequence[str],
    rates: np.ndarray,
    intervals: np.ndarray,
    path: str | Path,
    title: str,
) -> Path:
    """A grouped bar chart of success rates, families x controllers (``rates`` of that shape,
    NaN where a controller has no row), with 95% intervals (``intervals``: (..., 2) low, high)
    as error bars; written to ``path`` (PNG)."""
    rates = np.asarray(rates, dtype=float)
    iv = np.asarray(intervals, dtype=float)
    nf, nc = len(families), len(controllers)
    fig = new_figure(max(6.0, 0.75 * nf * max(nc, 1) ** 0.5 + 2.0), 4.2)
    ax = fig.subplots()
    width = 0.8 / max(nc, 1)
    x = np.arange(nf)
    for j, name in enumerate(controllers):
        r = np.nan_to_num(rates[:, j] * 100, nan=0.0)
        lo = np.clip(r - np.nan_to_num(iv[:, j, 0] * 100, nan=0.0), 0, None)
        hi = np.clip(np.nan_to_num(iv[:, j, 1] * 100, nan=0.0) - r, 0, None)
        missing = np.isnan(rates[:, j]) | np.isnan(iv[:, j]).any(-1)
        err = np.where(missing, 0.0, np.vstack([lo, hi]))
        ax.bar(x + (j - (nc - 1) / 2) * width, r, width, yerr=err, capsize=2, label=name)
    ax.set_xticks(x, families, rotation=30, ha="right")
    ax.set_ylim(0, 100)
    ax.set_ylabel("success (%)")
    ax.axhline(80, color="0.6", lw=0.8, ls="--")
    ax.set_title(title)
    ax.legend(fontsize=8, ncols=min(nc, 4), loc="upper right")
    return save_png(fig, path)
