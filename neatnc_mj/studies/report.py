"""The Markdown report of an experiment folder: our Table 3 and tests beside the paper's, Dunn
matrices, critical-difference and convergence figures, links to winner videos.

It only reads the folder that ``neatnc experiment`` fills (``experiment.json``,
``rows/KEY.json``, ``runs/KEY/{stats,checkpoint}.json``, ``runs/KEY/best.mp4``).
"""

from __future__ import annotations

import math
import os
import warnings
from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from neatnc_mj.algos import registry as algorithms
from neatnc_mj.core.errors import NeatncError
from neatnc_mj.core.io import write_atomic
from neatnc_mj.studies import stats as st
from neatnc_mj.viz.plots import convergence_plot

MAZE_NUMBER = {"smaze": 1, "dynamic": 2, "zigzag": 3}
"""The paper's maze numbers (maze 1 = S-maze, 2 = dynamic, 3 = zigzag)."""


class PaperRow(NamedTuple):
    """One line of the paper's Table 3: means over 30 runs."""

    fitness: float
    path: float  # cm
    time: float  # s, Ryzen 7 4800H; the paper's code drew at 60 fps, so mostly that frame cap
    success: float  # %


# The NEAT-NC paper's Table 3 (30 runs per algorithm and maze), as printed (66.33% and 47% are
# not multiples of 1/30 there).
PAPER_TABLE: dict[tuple[str, str], PaperRow] = {
    ("smaze", "neat-nc"): PaperRow(9208.49, 1900.63, 176.20, 93.33),
    ("smaze", "neat"): PaperRow(5999.04, 2049.02, 288.57, 66.33),
    ("smaze", "ppo"): PaperRow(6226.21, 2048.65, 1489.49, 63.33),
    ("dynamic", "neat-nc"): PaperRow(10577.67, 832.66, 128.77, 100.0),
    ("dynamic", "neat"): PaperRow(4860.54, 762.46, 218.98, 47.0),
    ("dynamic", "ppo"): PaperRow(1781.44, 1409.18, 1040.66, 16.67),
    ("zigzag", "neat-nc"): PaperRow(6267.78, 2120.53, 186.89, 70.0),
    ("zigzag", "neat"): PaperRow(2281.24, 2259.63, 307.27, 23.33),
    ("zigzag", "ppo"): PaperRow(798.54, 2072.86, 1475.03, 6.67),
}

# The paper's p-values per maze, three algorithms: Kruskal-Wallis on fitness and on path
# length, chi-square on success.
PAPER_P: dict[str, tuple[float, float, float]] = {
    "smaze": (4.07e-11, 1.74e-4, 0.01),
    "dynamic": (1.85e-09, 1.79e-06, 1.60e-08),
    "zigzag": (3.01e-08, 0.042, 4.79e-07),
}


class ReportError(NeatncError, ValueError):
    """The results folder cannot be reported on: printed as one line."""


def format_p(p: float) -> str:
    """A p-value as the report prints it: 3 significant digits, scientific below 0.001."""
    if p is None or math.isnan(p):
        return "undefined"
    return f"{p:.2e}" if p < 1e-3 else f"{p:.3g}"


def _num(x: float | None, digits: int = 2) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def _label(algo: str) -> str:
    return algorithms.label(algo)


def _maze_label(maze: str) -> str:
    return f"{MAZE_NUMBER[maze]} ({maze})" if maze in MAZE_NUMBER else maze


def _read_json(path: Path) -> Any | None:
    """The JSON in ``path``; None if it is missing, a warning and None if it is unreadable."""
    from neatnc_mj.runs.folder import read_json_or_none

    return read_json_or_none(path)


def load_rows(root: str | Path) -> list[dict[str, Any]]:
    """The finished jobs' rows of ``root/rows/*.json`` (each with ``key``, ``algo``, ``maze``).
    A row whose names could make a path outside ``root`` or whose fields have the wrong types is
    skipped with a warning that says why (``row_problem``)."""
    rows = []
    for path in sorted(Path(root, "rows").glob("*.json")):
        row = _read_json(path)
        if row is None:
            continue
        why = row_problem(Path(root), path, row)
        if why:
            warnings.warn(f"{path}: skipped, {why}", stacklevel=2)
            continue
        row.setdefault("key", path.stem)
        rows.append(row)
    return rows


_NUMBERS = ("fitness", "path_length", "wall_time_s", "final_best_fitness")
_FLAGS = ("success", "final_best_success")


def is_name(text: object) -> bool:
    """Whether ``text`` is a plain name that is safe in a file name: a non-empty string of at
    most 200 printable characters, no path separator, not starting with a dot."""
    return (
        isinstance(text, str)
        and 0 < len(text) <= 200
        and text.isprintable()
        and not text.startswith(".")
        and "/" not in text
        and "\\" not in text
    )


def row_problem(root: Path, path: Path, row: Any) -> str | None:
    """Why ``row`` (read from ``path`` in results folder ``root``) is not a row, or None."""
    if not isinstance(row, dict) or not {"algo", "maze"} <= row.keys():
        return "not a row (no algo/maze)"
    for k in ("algo", "maze"):
        if not is_name(row[k]):
            return f"its {k} {row[k]!r} is not a plain name"
    key = row.get("key", path.stem)
    if key != path.stem:
        return f"its key {key!r} is not its file's name {path.stem!r}"
    for k in _NUMBERS:
        v = row.get(k)
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))):
            return f"its {k} {v!r} is not a number"
    for k in _FLAGS:
        if k in row and not isinstance(row[k], bool):
            return f"its {k} {row[k]!r} is not true or false"
    if "seed" in row and (isinstance(row["seed"], bool) or not isinstance(row["seed"], int)):
        return f"its seed {row['seed']!r} is not a whole number"
    run = row.get("run")
    if run is not None:
        if not isinstance(run, str) or not run:
            return f"its run {run!r} is not a folder name"
        here = root.resolve()
        there = (root / run).resolve()
        if Path(run).is_absolute() or not there.is_relative_to(here) or there == here:
            return f"its run {run!r} is not a folder inside {root}"
    return None


def _driver(algo: str) -> Any:
    """The driver of ``algo``; a row of an algorithm this package does not know has none."""
    from neatnc_mj.algos.driver import Driver
    from neatnc_mj.algos.registry import REGISTRY

    a = REGISTRY.get(algo)
    return a.driver if a is not None else Driver()


def _is_number(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _run_dir(root: Path, row: Mapping[str, Any]) -> Path:
    return root / (row.get("run") or f"runs/{row['key']}")


def _sort_mazes(mazes: Sequence[str]) -> list[str]:
    return sorted(set(mazes), key=lambda m: (MAZE_NUMBER.get(m, 99), m))


def _table(header: Sequence[str], lines: Sequence[Sequence[str]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return out + ["| " + " | ".join(line) + " |" for line in lines]


def _mean(xs: Sequence[float]) -> float:
    return float(np.mean(xs)) if len(xs) else math.nan


def _header(
    root: Path, out: Path, rows: list[dict], mazes: list[str], algos: list[str]
) -> list[str]:
    exp = _read_json(root / "experiment.json")
    budget = exp.get("budget") if isinstance(exp, dict) else None
    cmd = f"neatnc report {root}" + ("" if out == root / "report.md" else f" --out {out}")
    n = Counter((r["maze"], r["algo"]) for r in rows)
    lines = ["# NEAT-NC experiment report", ""]
    lines += [f"Results folder `{root}`; regenerate this report with `{cmd}`.", ""]
    lines += ["## What was run", "", "Finished runs per algorithm and maze:", ""]
    lines += _table(
        ["algorithm", *map(_maze_label, mazes)],
        [[_label(a), *(str(n.get((m, a), 0)) for m in mazes)] for a in algos],
    )
    lines += ["", "Budgets (`experiment.json`):", ""]
    if isinstance(budget, dict) and budget:
        for a in st.sort_algos(budget):
            b = budget[a]
            text = ", ".join(f"{k} {v}" for k, v in b.items()) if isinstance(b, dict) else str(b)
            lines.append(f"- {_label(a)}: {text}")
    else:
        lines.append("- not recorded (no `budget` in experiment.json)")
    wall = sum(float(r.get("wall_time_s") or 0.0) for r in rows)
    lines += [
        "",
        f"Total wall time, summed over the {len(rows)} run(s): {wall:.0f} s ({wall / 3600:.2f} h); "
        "runs in parallel overlap, so the sweep took less real time.",
        "",
    ]
    return lines + _sweep_time(exp.get("sweeps") if isinstance(exp, dict) else None, len(rows))


def _sweep_time(sweeps: object, n_rows: int) -> list[str]:
    """The wall-clock time of the sweeps logged in experiment.json, if any."""
    if not isinstance(sweeps, list):
        return []
    logged = [s for s in sweeps if isinstance(s, dict) and "wall_s" in s]
    if not logged:
        return []
    wall = sum(float(s["wall_s"]) for s in logged)
    ran = sum(int(s.get("finished", 0)) for s in logged)
    jobs = sorted({int(s["jobs"]) for s in logged if "jobs" in s})
    at_once = "/".join(map(str, jobs)) if jobs else "?"
    line = (
        f"Sweep wall-clock time (`sweeps` in experiment.json): {wall:.0f} s ({wall / 3600:.2f} h) "
        f"in {len(logged)} sweep(s) that finished {ran} run(s), {at_once} at a time."
    )
    if ran < n_rows:
        line += f" The other {n_rows - ran} run(s) were run by sweeps that did not log time."
    return [line, ""]


def _results(mazes: list[str], by_maze: dict[str, list[dict]]) -> list[str]:
    lines = ["## Results beside the paper (Table 3)", ""]
    lines += [
        "Each cell is *ours / paper*; means over our n runs and the paper's 30. Fitness, path "
        "and success are the winner's (the best genome of the run, in its own episode with the "
        "movers it was scored with); path length in cm over the runs that reached the goal "
        "only (k of them); wall time per run in s. *final best* is the paper's convention, "
        "the success of the final generation's best agent (its code records that one; a run "
        "that stopped at the fitness threshold has its winner in that generation). The "
        "paper's times (Ryzen 7 4800H) are mostly its 60 fps drawing cap, so times compare "
        "only loosely. Fitness spread is ours only.",
        "",
    ]
    body = []
    for m in mazes:
        rows = by_maze[m]
        for a in st.sort_algos(r["algo"] for r in rows):
            mine = [r for r in rows if r["algo"] == a]
            fit = st.by_algo(mine, "fitness")[a]
            path = st.successful_paths(mine)[a]
            time = st.by_algo(mine, "wall_time_s")[a]
            rate = 100.0 * _mean([bool(r.get("success")) for r in mine])
            finals = [
                r["final_best_success"] for r in mine if r.get("final_best_success") is not None
            ]
            final = f"{100.0 * _mean([bool(f) for f in finals]):.0f}%" if finals else "—"
            q1, med, q3 = np.percentile(fit, [25, 50, 75]) if fit else (math.nan,) * 3
            sd = float(np.std(fit, ddof=1)) if len(fit) > 1 else math.nan
            pr = PAPER_TABLE.get((m, a))
            body.append(
                [
                    _maze_label(m),
                    _label(a),
                    str(len(mine)),
                    f"{_num(_mean(fit))} / {_num(pr.fitness) if pr else '—'}",
                    f"{_num(sd)}; {_num(med)} [{_num(q1)}, {_num(q3)}]",
                    f"{_num(_mean(path))} / {_num(pr.path) if pr else '—'} (k {len(path)})",
                    f"{_num(_mean(time))} / {_num(pr.time) if pr else '—'}",
                    f"{rate:.2f}% / {f'{pr.success:g}%' if pr else '—'}",
                    final,
                ]
            )
    header = ["maze", "algorithm", "n", "fitness", "fitness sd; median [Q1, Q3]", "path (cm)"]
    header += ["time (s)", "success", "final best"]
    return lines + _table(header, body) + [""]


def _tests(mazes: list[str], tests: dict[str, dict]) -> list[str]:
    lines = ["## Significance tests", ""]
    lines += [
        "Kruskal-Wallis on fitness and on path length, chi-square on success (scipy's default "
        "correction: Yates' only for 2 algorithms). Each cell is *ours / paper*. The unit is "
        "the run: every test takes one value per run (its winner's fitness, path and success), "
        "never the episodes of a run.",
        "",
    ]
    body, notes = [], []
    for m in mazes:
        t = tests[m]
        paper = PAPER_P.get(m)
        cells = []
        for i, name in enumerate(("fitness", "path", "success")):
            cells.append(f"{format_p(t[name])} / {format_p(paper[i]) if paper else '—'}")
            if t["undefined"][name]:
                notes.append(f"- maze {_maze_label(m)}, {name}: undefined, {t['undefined'][name]}.")
        n = ", ".join(f"{_label(a)} {t['n'][a]}" for a in t["algos"])
        body.append([_maze_label(m), n, *cells])
        if len(t["algos"]) < 3:
            present = ", ".join(map(_label, t["algos"]))
            notes.append(
                f"- maze {_maze_label(m)}: only {present} ran, so the tests compare only the "
                f"algorithms present ({len(t['algos'])}), not the paper's three."
            )
    header = ["maze", "runs (n)", "fitness (KW)", "path (KW)", "success (chi-square)"]
    return lines + _table(header, body) + ([""] + notes if notes else []) + [""]


def _dunn_table(groups: Mapping[str, Sequence[float]]) -> list[str]:
    d = st.dunn(groups)
    names = list(d.index)
    body = [
        [f"**{_label(a)}**"] + ["—" if a == b else format_p(float(d.loc[a, b])) for b in names]
        for a in names
    ]
    return _table(["", *map(_label, names)], body)


def _posthoc(mazes: list[str], by_maze: dict[str, list[dict]], fig_dir: Path) -> list[str]:
    lines = ["## Post-hoc tests: Dunn (Holm) and critical-difference diagrams", ""]
    lines += [
        "Dunn's test p-values (tie-corrected, two-sided, Holm-adjusted) per pair. The diagrams "
        "place each algorithm at its mean rank in the pooled runs (1 = best: highest fitness, "
        "shortest path; path lengths of the runs that reached the goal only); a bar joins "
        "algorithms that Dunn's test does not tell apart (p > 0.05).",
        "",
    ]
    labels = {"fitness": ("fitness", True), "path length": ("path_length", False)}
    for m in mazes:
        rows = by_maze[m]
        lines += [f"### Maze {_maze_label(m)}", ""]
        if len({r["algo"] for r in rows}) < 2:
            lines += ["Only one algorithm: nothing to compare.", ""]
            continue
        for name, (field, higher) in labels.items():
            values = st.by_algo(rows, field) if field == "fitness" else st.successful_paths(rows)
            groups = {_label(a): v for a, v in values.items()}
            if len([v for v in values.values() if v]) < 2:
                lines += [f"Dunn on {name}: fewer than two algorithms with values.", ""]
                continue
            lines += [f"Dunn p-values on {name}:", "", *_dunn_table(values), ""]
            if not any(groups.values()):
                continue
            png = f"cd-{m}-{name.split()[0]}.png"
            better = "higher is better" if higher else "shorter is better"
            st.cd_diagram(
                groups, higher, fig_dir / png, f"maze {_maze_label(m)}: {name} ({better})"
            )
            lines += [f"![critical-difference diagram, {name}](figures/{png})", ""]
    return lines


def _convergence(
    root: Path, mazes: list[str], by_maze: dict[str, list[dict]], fig_dir: Path
) -> list[str]:
    lines = ["## Convergence", ""]
    lines += [
        "NEAT algorithms: best fitness of each generation (a run that stopped early at the "
        "threshold keeps its last value). PPO: episode return per 4096-step bin. Lines are "
        "means over runs, bands span min to max.",
        "",
    ]
    for m in mazes:
        neat: dict[str, list] = {}
        ppo = []
        for r in by_maze[m]:
            d = _run_dir(root, r)
            record = _driver(r["algo"]).convergence(d) if d.is_dir() else None
            if record is None:
                continue
            kind, data = record
            if kind == "episodes":
                if isinstance(data, dict) and data.get("episodes"):
                    ppo.append(data)
            elif isinstance(data, list) and data:
                if all(isinstance(g, dict) and _is_number(g.get("best_fitness")) for g in data):
                    neat.setdefault(r["algo"], []).append(data)
                else:
                    why = f"{d}: its generations' record skipped, not a list of generations"
                    warnings.warn(why, stacklevel=2)
        if not neat and not ppo:
            continue
        n_all = Counter(r["algo"] for r in by_maze[m])
        n_rec = {a: len(v) for a, v in neat.items()} | ({"ppo": len(ppo)} if ppo else {})
        partial = [
            f"{_label(a)} {n_rec[a]} of {n_all[a]}"
            for a in st.sort_algos(n_rec)
            if n_rec[a] < n_all[a]
        ]
        neat = {a: neat[a] for a in st.sort_algos(neat)}
        png = f"convergence-{m}.png"
        labels = {a: _label(a) for a in neat}
        convergence_plot(neat, ppo, fig_dir / png, f"maze {_maze_label(m)}", labels)
        lines += [f"### Maze {_maze_label(m)}", ""]
        if partial:
            lines += [
                "Runs with per-generation records in the folder (the others kept only their "
                f"rows): {', '.join(partial)}.",
                "",
            ]
        lines += [f"![convergence](figures/{png})", ""]
    return lines


def _videos(
    root: Path, out: Path, rows: list[dict], mazes: list[str], extra: Mapping[str, Path]
) -> list[str]:
    found = []
    for m in mazes:
        mine = [r for r in rows if r["maze"] == m]
        for a in st.sort_algos(r["algo"] for r in mine):
            for r in sorted((r for r in mine if r["algo"] == a), key=lambda r: r.get("seed", 0)):
                for video in (extra.get(r["key"]), _run_dir(root, r) / "best.mp4"):
                    if video is None or not Path(video).is_file():
                        continue
                    link = Path(os.path.relpath(video, out.parent)).as_posix()
                    what = f"{r['key']} (fitness {r['fitness']:.1f})"
                    found.append(f"- maze {_maze_label(m)}, {_label(a)}, {what}: [{link}]({link})")
                    break
    if not found:
        return []
    return ["## Winner videos", "", *found, ""]


def best_runs(rows: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    """The highest-fitness row of every (maze, algorithm): the runs worth a video."""
    best: dict[tuple[str, str], Mapping[str, Any]] = {}
    for r in rows:
        k = (r["maze"], r["algo"])
        if k not in best or r["fitness"] > best[k]["fitness"]:
            best[k] = r
    return [best[k] for k in sorted(best)]


def write_report(
    root: str | Path, out: str | Path | None = None, videos: Mapping[str, Path] | None = None
) -> Path:
    """Write the Markdown report of the results folder ``root`` to ``out`` (default
    ``root/report.md``) and its PNG figures to ``figures/`` beside it; return ``out``.
    ``videos`` maps run keys to video files to link (besides any ``runs/KEY/best.mp4``)."""
    root = Path(root)
    if not root.is_dir():
        raise ReportError(f"{root} is not a folder: give the --out folder of `neatnc experiment`")
    rows = load_rows(root)
    if not rows:
        raise ReportError(
            f"{root} holds no finished runs (no rows/*.json): "
            f"run `neatnc experiment --out {root}` first"
        )
    out = root / "report.md" if out is None else Path(out)
    fig_dir = out.parent / "figures"
    mazes = _sort_mazes([r["maze"] for r in rows])
    algos = st.sort_algos(r["algo"] for r in rows)
    by_maze = {m: [r for r in rows if r["maze"] == m] for m in mazes}
    tests = {m: st.maze_tests(by_maze[m]) for m in mazes}
    lines = _header(root, out, rows, mazes, algos)
    lines += _results(mazes, by_maze)
    lines += _tests(mazes, tests)
    lines += _posthoc(mazes, by_maze, fig_dir)
    lines += _convergence(root, mazes, by_maze, fig_dir)
    lines += _videos(root, out, rows, mazes, videos or {})
    write_atomic(out, "\n".join(lines).rstrip() + "\n")
    return out
