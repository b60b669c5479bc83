"""The benchmark suite: controllers in named families of held-out mazes, success with intervals.

A suite (``suites/suites.toml``, data) is named families of mazes whose seeds lie in a block
reserved for the benchmark (``RESERVED``), disjoint from every training set: grids of other
sizes, loops, narrow corridors, more and faster movers, rooms and corridors from labmaze. A
controller is a set of finished runs of one recipe, or a classical algorithm by name; each run
(or the algorithm) is driven through every family by ``studies.evaluate.evaluate_run``, the
same episodes ``neatnc evaluate`` gives, each as long as its maze's step limit
(``task.limits``). A family's row counts successes, time-outs and collisions with walls and with
movers; its interval is over runs (a percentile bootstrap of the per-run rates, the run the
unit) when the controller has several, else a Wilson interval over the episodes, labelled pooled.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

from neatnc_mj.core.errors import NeatncError

if TYPE_CHECKING:  # the command line starts without the simulator's imports
    from neatnc_mj.world.maze import Maze

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]


class BenchmarkError(NeatncError, ValueError):
    """A bad benchmark request: an unknown suite or family, runs of different algorithms, a
    record that does not match."""


SUITES_FILE = "suites.toml"
USER = "user"
"""The name of the family that ``--mazes`` adds."""


@dataclass(frozen=True)
class Family:
    """A named family of held-out mazes: generated (``knobs``) or text mazes (``texts``), or a
    user's maze set (``spec``)."""

    name: str
    about: str
    seed: int | None = None
    """The first seed (generated or labmaze); the family takes ``seed``, ``seed + 1``, ..."""
    knobs: str = ""
    """Generated mazes' knobs (``mazegen``), e.g. ``cols=5:rows=4:movers=1``."""
    texts: str | None = None
    """A file of DeepMind Lab text mazes beside the suites file, imported with thin walls."""
    spec: str | None = None
    """A user's maze set (``mazegen.maze_set``), whole."""

    def describe(self, count: int) -> str:
        """What makes the family's first ``count`` mazes again (a maze set, or the text file
        and seeds)."""
        if self.spec is not None:
            return self.spec
        if self.texts is not None:
            return f"{self.texts}:{count}@{self.seed} (thin walls)"
        return f"random:{count}@{self.seed}" + (f":{self.knobs}" if self.knobs else "")

    def seeds(self, count: int) -> range:
        """The seeds of the family's first ``count`` mazes (empty for a user's set)."""
        return range(0) if self.seed is None else range(self.seed, self.seed + count)

    def mazes(self, count: int) -> list[Maze]:
        """The family's first ``count`` mazes (all of a user's set)."""
        from neatnc_mj.world.mazegen import maze_set

        if self.texts is None:
            return maze_set(self.describe(count))
        return _text_mazes(self.texts, list(self.seeds(count)))


@dataclass(frozen=True)
class Suite:
    """A named suite: which families, how many mazes of each."""

    name: str
    about: str
    count: int
    families: tuple[Family, ...]

    def select(
        self, names: Sequence[str] | None = None, extra: Family | None = None
    ) -> list[Family]:
        """The families named (all by default), in the suite's order, then ``extra`` (a user's,
        ``--mazes``, whatever the names: naming only it leaves the suite's out); a one-line
        error for a name that is not one."""
        fams = list(self.families)
        known = [f.name for f in fams] + ([extra.name] if extra is not None else [])
        bad = [n for n in names or [] if n not in known]
        if bad:
            raise BenchmarkError(
                f"unknown family {bad[0]!r} in suite {self.name!r}: choose from {', '.join(known)}"
            )
        chosen = [f for f in fams if not names or f.name in names]
        return chosen + ([extra] if extra is not None else [])


def _data(name: str) -> str:
    return (resources.files("neatnc_mj.studies") / "suites" / name).read_text()


def _config() -> dict[str, Any]:
    return tomllib.loads(_data(SUITES_FILE))


def reserved() -> range:
    """The seeds reserved for the benchmark (no training set may draw from them)."""
    lo, hi = _config()["reserved"]
    return range(int(lo), int(hi))


def suites() -> dict[str, Suite]:
    """Every suite of the suites file, by name."""
    cfg = _config()
    fams = tuple(Family(**f) for f in cfg["family"])
    return {
        name: Suite(name, s["about"], int(s["count"]), fams) for name, s in cfg["suite"].items()
    }


def get_suite(name: str) -> Suite:
    """The suite ``name``, or a one-line ``BenchmarkError`` naming the suites."""
    all_ = suites()
    if name not in all_:
        raise BenchmarkError(f"unknown suite {name!r}: choose one of {', '.join(all_)}")
    return all_[name]


def user_family(spec: str) -> Family:
    """The family of a user's maze set (``--mazes``), checked now (a one-line ``MazeError``)."""
    from neatnc_mj.world.mazegen import set_names

    set_names(spec)
    return Family(USER, f"the user's maze set {spec}", spec=spec)


def _text_mazes(name: str, seeds: list[int]) -> list[Maze]:
    """The text mazes of ``seeds`` in the family file ``name``, imported with thin walls."""
    from neatnc_mj.world.mazeimport import import_text

    entries: dict[int, tuple[str, str]] = {}  # seed -> (maze name, text)
    for part in re.split(r"^# ", _data(name), flags=re.M)[1:]:  # a "# NAME@SEED" line each
        head, _, text = part.partition("\n")
        entries[int(head.strip().rpartition("@")[2])] = (head.strip(), text)
    missing = [s for s in seeds if s not in entries]
    if missing:
        raise BenchmarkError(f"{name} holds no maze of seed {missing[0]} ({len(entries)} mazes)")
    return [import_text(entries[s][1], entries[s][0], where=name, thin=True) for s in seeds]


# ---------------------------------------------------------------- controllers and rows


@dataclass
class Controller:
    """What one column of the table drives: runs of one recipe, or a classical algorithm."""

    label: str
    algo: str
    infos: list[Any]
    """``runs.folder.RunInfo`` of each run (one without a folder for an algorithm by name)."""

    @property
    def runs(self) -> list[str] | None:
        """The run folders (None for an algorithm by name)."""
        paths = [str(i.path) for i in self.infos if i.path is not None]
        return paths or None


def controllers(
    runs: Sequence[str], algos: Sequence[str], cells: str | None = None, label: str | None = None
) -> list[Controller]:
    """The controllers of a request: the runs (one controller: they must be of one algorithm),
    then each algorithm by name; one-line errors for a missing run or an unknown algorithm."""
    from neatnc_mj.algos import controller_info, load_run

    out = []
    if runs:
        infos = [load_run(r) for r in runs]
        kinds = sorted({i.spec["algo"] for i in infos})
        if len(kinds) > 1:
            raise BenchmarkError(
                f"the runs are of {', '.join(kinds)}: give runs of one recipe (the unit of the "
                "interval is the run), and benchmark each recipe on its own"
            )
        name = label or (Path(runs[0]).name if len(runs) == 1 else f"{kinds[0]} x{len(runs)}")
        out.append(Controller(name, kinds[0], infos))
    for a in algos:
        info = controller_info(a, cells)
        out.append(Controller(a if cells is None else f"{a} ({info.spec['cells']})", a, [info]))
    return out


def family_row(records: Sequence[dict[str, Any]], seed: int = 0) -> dict[str, Any]:
    """A family's row from the ``evaluate_run`` records of a controller's runs there: success
    K/N, its interval (over runs with several, else pooled Wilson), time-outs and collisions."""
    from neatnc_mj.studies.stats import bootstrap_ci, wilson_interval

    eps = [e for r in records for m in r["per_maze"] for e in m["runs"]]
    k, n = sum(e["success"] for e in eps), len(eps)
    per_run = [r["overall"]["success_rate"] for r in records]
    if len(records) > 1:
        ci, how = bootstrap_ci(per_run, seed=seed), f"bootstrap over {len(records)} runs"
    else:
        ci, how = wilson_interval(k, n), "Wilson, episodes pooled"
    hits = [e.get("collision") for e in eps if e["collided"]]
    return {
        "episodes": n,
        "successes": k,
        "success_rate": k / n if n else math.nan,
        "ci95": list(ci),
        "interval": how,
        "per_run": per_run,
        "timeouts": sum(not e["success"] and not e["collided"] for e in eps),
        "wall_hits": hits.count("wall"),
        "mover_hits": hits.count("mover"),
        "other_hits": len(hits) - hits.count("wall") - hits.count("mover"),
        "mean_steps": sum(e["steps"] for e in eps) / n if n else math.nan,
    }


def family_info(fam: Family, mazes: Sequence[Maze], count: int) -> dict[str, Any]:
    """A family's description in the record: what makes it, its mazes and their step limits."""
    from neatnc_mj.task.limits import PAPER_STEPS, step_limit

    limits = [step_limit(m) for m in mazes]
    return {
        "name": fam.name,
        "about": fam.about,
        "mazes": len(mazes),
        "spec": fam.describe(count),
        "step_limit": [min(limits), max(limits)],
        "longer_than_paper": sum(v > PAPER_STEPS for v in limits),
    }


@dataclass
class Cache:
    """Finished (run, family) evaluations of an interrupted benchmark, kept in a file beside
    its output so that running the same command again goes on where it stopped."""

    path: Path | None
    done: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def beside(cls, out: Path | None) -> Cache:
        if out is None:
            return cls(None)
        p = out.with_name(f".{out.name}.partial")
        try:
            done = json.loads(p.read_text()) if p.is_file() else {}
        except (OSError, ValueError):
            done = {}  # a damaged cache only costs the time to redo it
        return cls(p, done if isinstance(done, dict) else {})

    def get(self, key: str) -> Any:
        return self.done.get(key)

    def put(self, key: str, value: Any) -> None:
        from neatnc_mj.core.io import write_json

        self.done[key] = value
        if self.path is not None:
            write_json(self.path, self.done)

    def clear(self) -> None:
        if self.path is not None:
            self.path.unlink(missing_ok=True)


def _key(info: Any, fam: dict[str, Any], phases: int, seed: int) -> str:
    who = str(info.path.resolve()) if info.path is not None else info.spec["algo"]
    what = {k: info.spec.get(k) for k in ("algo", "cells", "radar_range")}
    return json.dumps([who, what, fam["name"], fam["spec"], phases, seed], sort_keys=True)


def run_benchmark(
    ctrls: Sequence[Controller],
    families: Sequence[Family],
    count: int,
    phases: int = 1,
    seed: int = 0,
    on_episode: Callable[[], None] | None = None,
    on_family: Callable[[str], None] | None = None,
    on_start: Callable[[int], None] | None = None,
    cache: Cache | None = None,
) -> dict[str, Any]:
    """The benchmark record of ``ctrls`` in the first ``count`` mazes of each family (a user's
    whole), ``phases`` mover draws each (episode p with seed ``seed + p``, as ``evaluate``).
    Mazes a run trained in are refused (a one-line ``MazeError``) before anything runs;
    ``on_start`` is told how many episodes there are, ``on_family`` which family begins and
    ``on_episode`` of every episode (a progress bar's)."""
    from neatnc_mj.studies.evaluate import evaluate_run, refuse_training, training_mazes

    if phases < 1:
        raise BenchmarkError(f"--phases must be at least 1, got {phases}")
    cache = cache or Cache(None)
    built = [(f, f.mazes(count)) for f in families]
    for c in ctrls:
        for info in c.infos:
            trained = training_mazes(info.path, info.spec)
            for _, mazes in built:
                refuse_training(mazes, trained)
    fams = [family_info(f, mazes, count) for f, mazes in built]
    if on_start is not None:
        runs = sum(len(c.infos) for c in ctrls)
        on_start(runs * phases * sum(len(m) for _, m in built))
    out = []
    for c in ctrls:
        rows, evals = {}, {}
        for (_, mazes), fam in zip(built, fams, strict=True):
            if on_family is not None:
                on_family(f"{c.label} {fam['name']}")
            recs = []
            for info in c.infos:
                key = _key(info, fam, phases, seed)
                rec = cache.get(key)
                if rec is None:
                    rec = evaluate_run(info, mazes, phases, seed, on_episode=on_episode)
                    cache.put(key, rec)
                elif on_episode is not None:
                    for _ in range(len(mazes) * phases):
                        on_episode()
                recs.append(rec)
            rows[fam["name"]] = family_row(recs, seed)
            evals[fam["name"]] = [compact(r) for r in recs]
        out.append(
            {"label": c.label, "algo": c.algo, "runs": c.runs, "rows": rows, "evaluations": evals}
        )
    return _record(fams, out, phases, seed)


EPISODE_COLUMNS = (
    "maze", "seed", "success", "collided", "collision", "steps", "path_length", "fitness",
)  # fmt: skip
"""The fields of an episode in a record's ``evaluations`` (``evaluate``'s, one row each)."""


def compact(rec: dict[str, Any]) -> dict[str, Any]:
    """An ``evaluate_run`` record as the benchmark keeps it: the run and one row per episode
    (``EPISODE_COLUMNS``; path in cm and fitness rounded to 0.01)."""
    rows = []
    for m in rec["per_maze"]:
        for e in m["runs"]:
            e = {**e, "maze": m["maze"], "collision": e.get("collision")}
            e["path_length"], e["fitness"] = round(e["path_length"], 2), round(e["fitness"], 2)
            rows.append([e[k] for k in EPISODE_COLUMNS])
    return {"run": rec["run"], "episodes": rows}


def dumps(record: dict[str, Any]) -> str:
    """A record as JSON: objects indented, lists of plain values (an episode) on one line."""

    def out(o: Any, pad: str) -> str:
        inner = pad + "  "
        if isinstance(o, dict) and o:
            items = [f"{inner}{json.dumps(k)}: {out(o[k], inner)}" for k in sorted(o)]
            return "{\n" + ",\n".join(items) + "\n" + pad + "}"
        if isinstance(o, list) and o and any(isinstance(v, dict | list) for v in o):
            return "[\n" + ",\n".join(inner + out(v, inner) for v in o) + "\n" + pad + "]"
        return json.dumps(o)

    return out(record, "") + "\n"


def _record(
    fams: list[dict[str, Any]], ctrls: list[dict[str, Any]], phases: int, seed: int
) -> dict[str, Any]:
    from neatnc_mj.task.limits import PAPER_STEPS, ROUTE_SPEED

    return {
        "benchmark": 1,
        "phases": phases,
        "seed": seed,
        "step_limit": {"paper_steps": PAPER_STEPS, "route_speed": ROUTE_SPEED},
        "episode_columns": list(EPISODE_COLUMNS),
        "families": fams,
        "controllers": ctrls,
    }


def combine(record: dict[str, Any], others: Sequence[tuple[str, dict[str, Any]]]) -> dict:
    """``record`` with the controllers of earlier benchmark records (``(where, record)``)
    added for the table, without their evaluations; a family of the same name must be the same
    mazes (a one-line ``BenchmarkError`` otherwise)."""
    fams = {f["name"]: f for f in record["families"]}
    order = list(fams)
    ctrls = list(record["controllers"])
    for where, other in others:
        if not isinstance(other, dict) or other.get("benchmark") != 1:
            raise BenchmarkError(f"{where} is not a benchmark record")
        for f in other["families"]:
            mine = fams.get(f["name"])
            if mine is not None and (mine["spec"], mine["mazes"]) != (f["spec"], f["mazes"]):
                raise BenchmarkError(
                    f"{where}: family {f['name']!r} is {f['spec']} there, {mine['spec']} here: "
                    "compare records of the same suite"
                )
            if mine is None:
                fams[f["name"]] = f
                order.append(f["name"])
        if (other["phases"], other["seed"]) != (record["phases"], record["seed"]):
            raise BenchmarkError(
                f"{where}: {other['phases']} mover draws from seed {other['seed']}, here "
                f"{record['phases']} from {record['seed']}: compare the same episodes"
            )
        ctrls += [{k: v for k, v in c.items() if k != "evaluations"} for c in other["controllers"]]
    return {**record, "families": [fams[n] for n in order], "controllers": ctrls}


# ---------------------------------------------------------------- what it prints and writes


def _pct(v: float) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.0%}"


def success_line(fam: dict[str, Any], c: dict[str, Any], phases: int) -> str:
    """A family's ``success K/N`` line, in the form of ``evaluate``'s overall line."""
    r = c["rows"][fam["name"]]
    lo, hi = r["ci95"]
    runs = f" x {len(r['per_run'])} runs" if len(r["per_run"]) > 1 else ""
    return (
        f"{fam['name']:12} {c['label']}: success {r['successes']}/{r['episodes']} = "
        f"{_pct(r['success_rate'])} (95% CI {_pct(lo)}-{_pct(hi)}, {r['interval']}) in "
        f"{fam['mazes']} held-out mazes x {phases} mover draws{runs}; time-outs "
        f"{r['timeouts']}, collisions: walls {r['wall_hits']}, movers {r['mover_hits']}"
    )


SUCCESS_NOTE = (
    "Success rate (95% interval) K/N: the interval over runs (bootstrap) where a column has "
    "several, else Wilson over its episodes, pooled."
)


def markdown(record: dict[str, Any], title: str = "Benchmark") -> str:
    """The record's tables: success (95% interval) per family and controller, then time-outs
    and collisions, then the families."""
    fams, ctrls = record["families"], record["controllers"]
    head = "| family | " + " | ".join(c["label"] for c in ctrls) + " |"
    rule = "|---|" + "---|" * len(ctrls)
    lines = [f"# {title}", "", SUCCESS_NOTE, "", head, rule]
    for f in fams:
        cells = []
        for c in ctrls:
            r = c["rows"].get(f["name"])
            if r is None:
                cells.append("-")
                continue
            lo, hi = r["ci95"]
            rate = f"{_pct(r['success_rate'])} ({_pct(lo)}-{_pct(hi)})"
            cells.append(f"{rate} {r['successes']}/{r['episodes']}")
        lines.append(f"| {f['name']} | " + " | ".join(cells) + " |")
    lines += ["", "Time-outs / collisions with walls / collisions with movers.", "", head, rule]
    for f in fams:
        cells = []
        for c in ctrls:
            r = c["rows"].get(f["name"])
            cells.append(
                "-" if r is None else f"{r['timeouts']} / {r['wall_hits']} / {r['mover_hits']}"
            )
        lines.append(f"| {f['name']} | " + " | ".join(cells) + " |")
    lines += ["", "| family | mazes | step limit | what | made by |", "|---|---|---|---|---|"]
    for f in fams:
        lo, hi = f["step_limit"]
        lim = f"{lo}" if lo == hi else f"{lo}-{hi} ({f['longer_than_paper']} over 1,000)"
        lines.append(f"| {f['name']} | {f['mazes']} | {lim} | {f['about']} | `{f['spec']}` |")
    lines += ["", _columns(ctrls, record["phases"], record["seed"]), ""]
    return "\n".join(lines)


def _columns(ctrls: Sequence[dict[str, Any]], phases: int, seed: int) -> str:
    parts = []
    for c in ctrls:
        runs = c.get("runs")
        what = f"{len(runs)} run(s): {', '.join(runs)}" if runs else "a classical controller"
        parts.append(f"- {c['label']} (`{c['algo']}`): {what}")
    return (
        f"{phases} mover draw(s) per maze (episode p seeded {seed} + p, as `neatnc evaluate`); "
        "each episode as long as its maze's step limit (docs/benchmark/README.md).\n\n"
        + "\n".join(parts)
    )


def plot(record: dict[str, Any], path: str | Path, title: str = "Benchmark") -> Path:
    """The record's success rates, families x controllers, with their intervals (PNG)."""
    import numpy as np

    from neatnc_mj.viz.plots import success_bars

    fams = [f["name"] for f in record["families"]]
    ctrls = record["controllers"]
    rates = np.full((len(fams), len(ctrls)), np.nan)
    iv = np.full((len(fams), len(ctrls), 2), np.nan)
    for j, c in enumerate(ctrls):
        for i, f in enumerate(fams):
            r = c["rows"].get(f)
            if r is not None:
                rates[i, j] = r["success_rate"]
                iv[i, j] = r["ci95"]
    return success_bars(fams, [c["label"] for c in ctrls], rates, iv, path, title)


def read_record(path: str | Path) -> dict[str, Any]:
    """A benchmark record written before (``--with``), or a one-line ``BenchmarkError``."""
    p = Path(path)
    try:
        rec = json.loads(p.read_text())
    except FileNotFoundError:
        raise BenchmarkError(f"{p}: no such benchmark record") from None
    except (OSError, ValueError) as e:
        raise BenchmarkError(f"{p}: cannot read the benchmark record ({e})") from None
    if not isinstance(rec, dict) or rec.get("benchmark") != 1:
        raise BenchmarkError(f"{p} is not a benchmark record")
    return rec


def empty_like(record: dict[str, Any]) -> dict[str, Any]:
    """A record of ``record``'s families and episodes with no controller (``combine`` adds
    them): the table of earlier records alone."""
    return _record(list(record["families"]), [], record["phases"], record["seed"])
