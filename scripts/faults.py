"""Bad input and faults against the ``neatnc`` CLI, as a user would meet them; a table of results.

Every case runs ``python -m neatnc_mj ...`` in a fresh folder: malformed and hostile files of
every kind the CLI reads, impossible options, kills at random moments of evolve, train-ppo and
experiment followed by a resume, and a full disk (a file-size limit, ``RLIMIT_FSIZE``). For each:
the exit code, the first line of the message, whether a traceback was printed, whether anything
partial was left (temporary files of the atomic writes), and for kills whether the resumed
result equals an uninterrupted run's.

    python scripts/faults.py [--out docs/reliability.md] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import random
import re
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from neatnc_mj.core.io import write_atomic

PY = [sys.executable, "-m", "neatnc_mj"]
TINY = ["--generations", "3", "--pop", "6", "--workers", "1", "--quiet"]


@dataclass
class Outcome:
    case: str
    code: int
    message: str
    traceback: bool
    partial: bool
    resumed_equal: str = "—"


def neatnc(args: list[str], cwd: Path, limit_bytes: int | None = None, timeout: float = 600):
    """Run the CLI; (return code, stderr)."""

    def limit() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))

    p = subprocess.run(
        PY + args,
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        preexec_fn=limit if limit_bytes else None,
    )
    return p.returncode, p.stderr


def partial_left(folder: Path) -> bool:
    """Temporary files of atomic writes (``.NAME.*.tmp``) anywhere under ``folder``."""
    return any(p.name.startswith(".") and ".tmp" in p.name for p in folder.rglob("*"))


def first_line(err: str) -> str:
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    if any(ln.startswith("Traceback") for ln in lines):
        return lines[-1][:140]
    return (lines[-1] if lines else "")[:140]


def outcome(case: str, code: int, err: str, folder: Path, equal: str = "—") -> Outcome:
    return Outcome(case, code, first_line(err), "Traceback" in err, partial_left(folder), equal)


# ---------------------------------------------------------------- the files a user passes

MAZE_OK = {
    "name": "corridor",
    "size": [4.0, 2.0],
    "walls": [{"x0": 0.0, "y0": 0.0, "x1": 4.0, "y1": 0.1}],
    "start": [0.5, 1.0, 0.0],
    "goal": [3.5, 1.0],
    "goal_radius": 0.2,
    "see_zone": [3.0, 0.5, 4.0, 1.5],
}


def _maze(**change) -> str:
    d = json.loads(json.dumps(MAZE_OK))
    d.update(change)
    return json.dumps(d)


MAZE_FILES: list[tuple[str, str, bytes | str]] = [
    ("maze file: binary garbage", "m.json", bytes(range(256)) * 4),
    ("maze file: not JSON", "m.json", "{walls: ["),
    ("maze file: broken TOML", "m.toml", "name = ["),
    ("maze file: empty", "m.json", ""),
    ("maze file: a list at the top", "m.json", "[1, 2, 3]"),
    ("maze file: unknown field", "m.json", _maze(colour="red")),
    (
        "maze file: wall outside the arena",
        "m.json",
        _maze(walls=[{"x0": 9, "y0": 0, "x1": 10, "y1": 1}]),
    ),
    ("maze file: start inside a wall", "m.json", _maze(start=[1.0, 0.05, 0.0])),
    (
        "maze file: start inside a mover",
        "m.json",
        _maze(
            movers=[{"cx": 0.5, "cy": 1.0, "radius": 0.2, "range_x": 0, "range_y": 0, "speed": 0}]
        ),
    ),
    ("maze file: negative goal radius", "m.json", _maze(goal_radius=-1)),
    ("maze file: NaN in the start", "m.json", _maze(start=["nan", 1.0, 0.0])),
    ("maze file: huge numbers", "m.json", _maze(size=[1e308, 1e308])),
    ("maze file: wrong suffix", "m.yaml", "name: x"),
]

CONFIG_FILES: list[tuple[str, bytes | str]] = [
    ("NEAT config: binary garbage", bytes(range(256)) * 4),
    ("NEAT config: empty", ""),
    ("NEAT config: 8 inputs for NEAT-NC", "num_inputs"),  # filled in below
    ("NEAT config: a missing section", "[NEAT]\npop_size = 5\n"),
]


def file_cases(work: Path) -> list[Outcome]:
    out = []
    for case, name, content in MAZE_FILES:
        d = work / f"maze-{len(out)}"
        d.mkdir()
        f = d / name
        f.write_bytes(content if isinstance(content, bytes) else content.encode())
        code, err = neatnc(["evolve", "--maze", str(f), "--out", str(d / "run"), *TINY], d)
        out.append(outcome(case, code, err, d))
    shipped = Path(__file__).resolve().parent.parent / "neatnc_mj" / "configs" / "neat-nc.ini"
    for case, content in CONFIG_FILES:
        d = work / f"cfg-{len(out)}"
        d.mkdir()
        f = d / "c.ini"
        if content == "num_inputs":
            content = re.sub(r"(?m)^num_inputs\s*=.*$", "num_inputs = 8", shipped.read_text())
        f.write_bytes(content if isinstance(content, bytes) else content.encode())
        code, err = neatnc(["evolve", "--config", str(f), "--out", str(d / "run"), *TINY], d)
        out.append(outcome(case, code, err, d))
    return out


def run_file_cases(work: Path) -> list[Outcome]:
    """Corrupt files inside a finished run, met by replay, render and resume."""
    base = work / "base"
    code, err = neatnc(["evolve", "--out", str(base), *TINY], work)
    assert code == 0, err
    cases: list[tuple[str, str, Callable[[Path], None], list[str]]] = [
        ("run.json truncated, then replay", "run.json", _truncate, ["replay"]),
        ("maze.json not JSON, then render", "maze.json", _garbage, ["render", "--out", "v.mp4"]),
        ("winner.json truncated, then replay", "winner.json", _truncate, ["replay"]),
        ("winner.json with a custom function", "winner.json", _custom_activation, ["replay"]),
        ("winner.pkl hostile (runs code if unpickled)", "winner.pkl", _hostile_pickle, ["replay"]),
        ("stats.json garbage, then render", "stats.json", _garbage, ["render", "--out", "v.mp4"]),
        ("results row garbage, then report", "rows", _bad_row, ["report"]),
    ]
    out = []
    for case, name, spoil, cmd in cases:
        d = work / f"run-{len(out)}"
        shutil.copytree(base, d / "run")
        if name == "rows":
            spoil(d)
            code, err = neatnc([*cmd, str(d)], d)
        else:
            spoil(d / "run" / name)
            args = [
                cmd[0],
                str(d / "run"),
                *[str(d / a) if a.endswith(".mp4") else a for a in cmd[1:]],
            ]
            code, err = neatnc(args, d)
        pwned = (d / "pwned").exists()
        o = outcome(case, code, err, d)
        if pwned:
            o.message = "UNPICKLED: hostile code ran"
        out.append(o)
    # a checkpoint cut in half, then --resume of an interrupted run
    d = work / "ckpt"
    code, err = neatnc(
        [
            "evolve",
            "--out",
            str(d / "run"),
            "--generations",
            "1",
            "--pop",
            "6",
            "--workers",
            "1",
            "--quiet",
        ],
        work,
    )
    (d / "run" / "result.json").unlink()
    _truncate(d / "run" / "checkpoint.pkl")
    code, err = neatnc(["evolve", "--resume", str(d / "run"), "--quiet"], work)
    out.append(outcome("checkpoint.pkl truncated, then --resume", code, err, d))
    # the same for PPO: a run whose result is gone, its checkpoint cut in half
    d = work / "ppo-ckpt"
    ppo = ["train-ppo", "--out", str(d / "run"), "--steps", "512", "--n-steps", "256", "--quiet"]
    code, err = neatnc(ppo, work)
    (d / "run" / "result.json").unlink()
    _truncate(d / "run" / "checkpoint.pkl")
    code, err = neatnc(["train-ppo", "--resume", str(d / "run"), "--quiet"], work)
    out.append(outcome("PPO checkpoint.pkl truncated, then --resume", code, err, d))
    return out


def _truncate(p: Path) -> None:
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])


def _garbage(p: Path) -> None:
    p.write_bytes(b"\x00\xff not what it should be")


def _custom_activation(p: Path) -> None:
    d = json.loads(p.read_text())
    for n in d["nodes"]:
        if n["type"] != "input":
            n["activation"] = {"name": "os.system", "custom": True}
    p.write_text(json.dumps(d))


class _Pwn:
    """Unpickled, it creates a file ``pwned`` beside the run folder."""

    def __init__(self, target: Path) -> None:
        self.target = target

    def __reduce__(self):
        return (os.system, (f"touch {self.target}",))


def _hostile_pickle(p: Path) -> None:
    p.write_bytes(pickle.dumps(_Pwn(p.parent.parent / "pwned")))


def _bad_row(d: Path) -> None:
    (d / "rows").mkdir()
    (d / "rows" / "neat-nc-smaze-s0.json").write_text("{not json")
    (d / "experiment.json").write_text("{}")


# ---------------------------------------------------------------- impossible options

OPTIONS: list[tuple[str, list[str]]] = [
    ("--generations 0", ["evolve", "--generations", "0"]),
    ("--pop 1", ["evolve", "--pop", "1"]),
    ("--workers 0", ["evolve", "--workers", "0"]),
    ("unknown maze", ["evolve", "--maze", "nope"]),
    ("unknown algorithm", ["evolve", "--algo", "lstm"]),
    ("unknown cells model", ["evolve", "--cells", "lidar"]),
    ("negative radar range", ["evolve", "--radar-range", "-1"]),
    ("--out is a file", ["evolve", "--out", "afile"]),
    ("train-ppo --envs 3 (does not divide 4096)", ["train-ppo", "--envs", "3"]),
    ("train-ppo --steps 0", ["train-ppo", "--steps", "0"]),
    ("experiment --runs 0", ["experiment", "--runs", "0"]),
    ("experiment unknown algorithm", ["experiment", "--algos", "neat,sac"]),
    ("render --width 7", ["render", "somerun", "--out", "v.mp4", "--width", "7"]),
    ("render to .avi", ["render", "somerun", "--out", "x.avi"]),
    ("world --out without .xml", ["world", "smaze", "--out", "w.txt"]),
    ("replay of a folder that does not exist", ["replay", "nowhere"]),
    ("view without a display", ["view", "nowhere"]),
]


def option_cases(work: Path) -> list[Outcome]:
    out = []
    for case, args in OPTIONS:
        d = work / f"opt-{len(out)}"
        d.mkdir()
        (d / "afile").write_text("x")
        extra = (
            ["--out", "o"]
            if args[0] in ("evolve", "train-ppo", "experiment") and "--out" not in args
            else []
        )
        env_args = [*args, *extra]
        if args[0] == "view":
            saved = os.environ.pop("DISPLAY", None)
        code, err = neatnc(env_args, d)
        if args[0] == "view" and saved is not None:
            os.environ["DISPLAY"] = saved
        out.append(outcome(case, code, err, d))
    return out


# ---------------------------------------------------------------- kills and a full disk


def _kill_after(args: list[str], cwd: Path, when: Callable[[], bool], delay: float) -> None:
    """Start the CLI, wait until ``when()`` holds plus ``delay`` s, SIGKILL it."""
    proc = subprocess.Popen(
        PY + args, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    deadline = time.monotonic() + 300
    while not when() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.01)
    time.sleep(delay)
    proc.kill()
    proc.wait()


def _result(folder: Path) -> dict:
    r = json.loads((folder / "result.json").read_text())
    return {
        k: r[k] for k in ("best_fitness", "path_length", "success", "generations", "agent_steps")
    }


def _kill_and_resume(
    work: Path, name: str, cmd: list[str], marker: str, delay: float, resume: list[str]
) -> tuple[Path, Path, int, str]:
    """Run ``cmd`` to the end in one folder (the reference); in another, SIGKILL it ``delay`` s
    after a file matching ``marker`` appears, then run ``resume`` (``{out}`` is the folder)."""
    ref, d = work / f"{name}-ref", work / f"{name}-killed"
    neatnc([*cmd, "--out", str(ref)], work)
    _kill_after([*cmd, "--out", str(d)], work, lambda: any(d.glob(marker)), delay)
    code, err = neatnc([a.replace("{out}", str(d)) for a in resume], work)
    return ref, d, code, err


def kill_cases(work: Path, rng: random.Random) -> list[Outcome]:
    out = []
    evo = ["evolve", "--maze", "dynamic", "--generations", "4", "--pop", "8", "--workers", "1"]
    ref, d, code, err = _kill_and_resume(
        work, "evolve", [*evo, "--quiet"], "checkpoint.pkl", rng.uniform(0, 1.5),
        ["evolve", "--resume", "{out}", "--quiet"],
    )  # fmt: skip
    same = "yes" if code == 0 and _result(d) == _result(ref) else "no"
    out.append(outcome("evolve SIGKILLed at a random moment, then --resume", code, err, d, same))

    ppo = ["train-ppo", "--maze", "dynamic", "--steps", "1024", "--n-steps", "256", "--quiet"]
    ref, d, code, err = _kill_and_resume(
        work, "ppo", ppo, "checkpoint.pkl", rng.uniform(0, 1.0),
        ["train-ppo", "--resume", "{out}", "--quiet"],
    )  # fmt: skip
    same = "yes" if code == 0 and _result(d) == _result(ref) else "no"
    out.append(outcome("train-ppo SIGKILLed at a random moment, then --resume", code, err, d, same))

    sweep = ["experiment", "--mazes", "smaze", "--algos", "neat", "--runs", "3"]
    sweep += ["--generations", "2", "--pop", "6", "--jobs", "2", "--quiet"]
    ref, d, code, err = _kill_and_resume(
        work,
        "sweep",
        sweep,
        "runs/*/checkpoint.pkl",
        rng.uniform(0, 2.0),
        [*sweep, "--out", "{out}"],
    )
    same = "yes" if code == 0 and _rows(d) == _rows(ref) else "no"
    out.append(outcome("experiment SIGKILLed at a random moment, then again", code, err, d, same))

    d = work / "disk"
    d.mkdir()
    code, err = neatnc(["evolve", "--out", str(d / "run"), *TINY], d, limit_bytes=20_000)
    out.append(outcome("full disk (20 kB file limit) during evolve", code, err, d))
    d = work / "disk-world"
    d.mkdir()
    code, err = neatnc(["world", "zigzag", "--out", str(d / "w.xml")], d, limit_bytes=2_000)
    out.append(outcome("full disk (2 kB file limit) writing a world", code, err, d))
    return out


# ---------------------------------------------------------------- hostile files and names

PPO_RUN = Path(__file__).resolve().parent.parent / "docs/experiment/results/runs/ppo-smaze-s10"
GRID = Path(__file__).resolve().parent.parent / "docs/experiment/results"


def _pwn_b64(target: Path) -> dict:
    import base64

    return {":type:": "x", ":serialized:": base64.b64encode(pickle.dumps(_Pwn(target))).decode()}


def _zip_edit(zpath: Path, change: Callable[[dict], None]) -> None:
    import zipfile

    with zipfile.ZipFile(zpath) as z:
        files = {n: z.read(n) for n in z.namelist()}
    change(files)
    with zipfile.ZipFile(zpath, "w") as z:
        for n, b in files.items():
            z.writestr(n, b)


def _poison_all(target: Path) -> Callable[[dict], None]:
    def change(files: dict) -> None:
        data = json.loads(files["data"])
        for k, v in list(data.items()):
            if isinstance(v, dict) and ":serialized:" in v:
                data[k] = _pwn_b64(target)
        files["data"] = json.dumps(data).encode()

    return change


def _poison_extra(target: Path) -> Callable[[dict], None]:
    def change(files: dict) -> None:
        data = json.loads(files["data"])
        data["evil"] = _pwn_b64(target)
        files["data"] = json.dumps(data).encode()

    return change


def _poison_weights(target: Path) -> Callable[[dict], None]:
    def change(files: dict) -> None:
        files["policy.pth"] = pickle.dumps(_Pwn(target))

    return change


def _results(d: Path, keys: tuple[str, ...] = ("neat-smaze-s0", "neat-nc-smaze-s0")) -> Path:
    """A small results folder deep inside ``d`` (so a path that escapes it shows)."""
    root = d / "a" / "b" / "results"
    (root / "rows").mkdir(parents=True)
    for k in keys:
        shutil.copy(GRID / "rows" / f"{k}.json", root / "rows" / f"{k}.json")
        shutil.copytree(GRID / "runs" / k, root / "runs" / k)
    shutil.copy(GRID / "experiment.json", root / "experiment.json")
    return root


def _spoil_row(root: Path, **change: object) -> None:
    row = json.loads((GRID / "rows" / "neat-smaze-s1.json").read_text())
    (root / "rows" / "neat-smaze-s1.json").write_text(json.dumps({**row, **change}))


def _outside(d: Path, root: Path, before: set[Path]) -> bool:
    """Whether a file appeared under ``d`` but outside ``root``."""
    return any(not p.is_relative_to(root) for p in set(d.rglob("*")) - before)


def hostile_cases(work: Path, rng: random.Random) -> list[Outcome]:
    """Files someone hands you, names that would escape their folder, and the bad input that
    ``docs/reliability.md``'s first 48 cases did not cover (issue 23)."""
    out: list[Outcome] = []
    base = work / "hbase"
    code, err = neatnc(["evolve", "--out", str(base), *TINY], work)
    assert code == 0, err
    interrupted = work / "hint"
    code, err = neatnc(["evolve", "--out", str(interrupted), *TINY], work)
    (interrupted / "result.json").unlink()

    def case(name: str) -> Path:
        d = work / f"h-{len(out)}"
        d.mkdir()
        (d / "afile").write_text("x")
        return d

    def add(name: str, code: int, err: str, d: Path, outside: bool = False, ok: str = "—"):
        o = outcome(name, code, err, d, ok)
        if (d / "pwned").exists():
            o.message = "UNPICKLED: hostile code ran"
        if outside:
            o.message = "WROTE OUTSIDE its folder: " + o.message
        out.append(o)

    # shared PPO models: nothing in them is unpickled
    for name, poison, expect in (
        ("model.zip: every pickled entry hostile, then evaluate", _poison_all, 0),
        ("model.zip: an unknown pickled entry, then evaluate", _poison_extra, 2),
        ("model.zip: hostile policy.pth (torch pickle), then evaluate", _poison_weights, 2),
    ):
        d = case(name)
        shutil.copytree(PPO_RUN, d / "run")
        _zip_edit(d / "run" / "model.zip", poison(d / "pwned"))
        code, err = neatnc(
            [
                "evaluate",
                str(d / "run"),
                "--mazes",
                "random@5",
                "--phases",
                "1",
                "--out",
                str(d / "e.json"),
                "--quiet",
            ],
            d,
        )
        add(name, code, err, d, ok="yes" if code == expect else "no")
    # resume files: unsigned pickles are refused before they are read
    for name, cmd in (
        ("checkpoint.pkl hostile, unsigned, then evolve --resume", ["evolve", "--resume"]),
        ("checkpoint.pkl hostile, unsigned, then render --png", ["render"]),
    ):
        d = case(name)
        shutil.copytree(interrupted if "resume" in name else base, d / "run")
        (d / "run" / "checkpoint.pkl").write_bytes(pickle.dumps(_Pwn(d / "pwned")))
        args = [*cmd, str(d / "run")] + (["--png", str(d / "m.png")] if cmd == ["render"] else [])
        code, err = neatnc([*args, "--quiet"] if "resume" in name else args, d)
        add(name, code, err, d)
    d = case("PPO checkpoint.pkl hostile, unsigned, then train-ppo --resume")
    (d / "run").mkdir()
    spec = {"maze": "smaze", "steps": 512, "seed": 0, "n_steps": 256, "batch_size": 128}
    (d / "run" / "run.json").write_text(json.dumps({"algo": "ppo", "spec": spec}))
    shutil.copy(base / "maze.json", d / "run" / "maze.json")
    (d / "run" / "checkpoint.pkl").write_bytes(pickle.dumps(_Pwn(d / "pwned")))
    code, err = neatnc(["train-ppo", "--resume", str(d / "run"), "--quiet"], d)
    add("PPO checkpoint.pkl hostile, unsigned, then train-ppo --resume", code, err, d)
    d = case("a sweep's checkpoint.pkl hostile, then the sweep again")
    sweep = ["experiment", "--mazes", "smaze", "--algos", "neat", "--runs", "1"]
    sweep += ["--generations", "2", "--pop", "6", "--jobs", "1", "--quiet", "--out", str(d / "s")]
    (d / "s" / "runs").mkdir(parents=True)
    shutil.copytree(interrupted, d / "s" / "runs" / "neat-smaze-s0")
    rs = json.loads((interrupted / "run.json").read_text())
    rs["spec"].update(generations=2, pop=6, seed=0)
    (d / "s" / "runs" / "neat-smaze-s0" / "run.json").write_text(json.dumps(rs))
    ck = d / "s" / "runs" / "neat-smaze-s0" / "checkpoint.pkl"
    ck.write_bytes(pickle.dumps(_Pwn(d / "pwned")))
    code, err = neatnc(sweep, d)
    failed = (d / "s" / "failed" / "neat-smaze-s0.txt").is_file()
    add(
        "a sweep's checkpoint.pkl hostile, then the sweep again",
        code,
        err,
        d,
        ok="yes" if failed else "no",
    )
    # names from rows are only names
    for name, change in (
        ('row with "key": "../../../X", then report', {"key": "../../../X"}),
        ('row with "maze": "a/../../../X", then report', {"maze": "a/../../../X"}),
        ('row with "run": "../../../X", then report', {"run": "../../../X"}),
        ('row with "fitness": "high", then report', {"fitness": "high"}),
        ('row with "algo": ["neat"], then report', {"algo": ["neat"]}),
        ('row with "maze": 5, then report', {"maze": 5}),
    ):
        d = case(name)
        root = _results(d)
        _spoil_row(root, **change)
        before = set(d.rglob("*"))
        code, err = neatnc(["report", str(root)], d)
        add(name, code, err, d, _outside(d, root, before))
    d = case("stats.json a list of numbers, then report")
    root = _results(d)
    (root / "runs" / "neat-smaze-s0" / "stats.json").write_text("[1, 2]")
    code, err = neatnc(["report", str(root)], d)
    add("stats.json a list of numbers, then report", code, err, d)
    d = case("experiment.json a list, then the sweep")
    root = _results(d)
    (root / "experiment.json").write_text("[1]")
    code, err = neatnc(["experiment", "--out", str(root), "--runs", "1", "--quiet"], d)
    add("experiment.json a list, then the sweep", code, err, d)
    for name, spoil in (
        ("PPO run.json with an unknown key, then train-ppo --resume", "key"),
        ("PPO run.json truncated, then train-ppo --resume", "cut"),
        ("PPO final_episode.json a list, then render", "final"),
    ):
        d = case(name)
        shutil.copytree(PPO_RUN, d / "run")
        rj = d / "run" / "run.json"
        if spoil == "key":
            r = json.loads(rj.read_text())
            r["spec"]["colour"] = "red"
            rj.write_text(json.dumps(r))
        elif spoil == "cut":
            _truncate(rj)
        else:
            (d / "run" / "final_episode.json").write_text("[1]")
        cmd = (
            ["render", str(d / "run"), "--out", str(d / "v.mp4")]
            if spoil == "final"
            else ["train-ppo", "--resume", str(d / "run"), "--quiet"]
        )
        code, err = neatnc(cmd, d)
        add(name, code, err, d)
    d = case("export_results.py of a folder with hostile rows")
    root = _results(d)
    _spoil_row(root, key="../../../X")
    before = set(d.rglob("*"))
    exp = [sys.executable, str(Path(__file__).parent / "export_results.py"), str(root)]
    p = subprocess.run([*exp, str(d / "copy")], capture_output=True, text=True, cwd=d)
    copied = sorted(x.name for x in (d / "copy" / "rows").iterdir())
    add(
        "export_results.py of a folder with hostile rows",
        p.returncode,
        p.stderr,
        d,
        _outside(d, root, before)
        and not all(
            x.is_relative_to(d / "copy") or x.is_relative_to(root)
            for x in set(d.rglob("*")) - before
        ),
        ok="yes" if copied == ["neat-nc-smaze-s0.json", "neat-smaze-s0.json"] else "no",
    )
    d = case("export_results.py sent SIGTERM at a random moment")
    root = _results(d, tuple(sorted(p.stem for p in (GRID / "rows").glob("neat-*-s1*.json"))))
    proc = subprocess.Popen([*exp, str(d / "copy")], stderr=subprocess.PIPE, text=True, cwd=d)
    time.sleep(rng.uniform(0.5, 1.5))
    proc.terminate()
    _, err = proc.communicate()
    whole = all(
        f.read_bytes() == (root / f.relative_to(d / "copy")).read_bytes()
        for f in (d / "copy").rglob("*")
        if f.is_file() and not f.name.startswith(".")
    )
    add(
        "export_results.py sent SIGTERM at a random moment",
        proc.returncode,
        err,
        d,
        ok="yes" if whole else "no",
    )
    # paths
    long = "x" * 300
    for cmd, flag in (
        (["world", "smaze"], ".xml"),
        (["evaluate", str(base), "--mazes", "random@5", "--quiet"], ".json"),
        (["report", str(GRID)], ".md"),
    ):
        for what, target in (
            ("a dangling symlink", f"dang{flag}"),
            ("under a regular file", f"afile/o{flag}"),
            ("longer than the file system allows", f"{long}{flag}"),
            ("a folder", f"folder{flag}"),
        ):
            if cmd[0] == "report" and what == "a dangling symlink":
                continue
            name = f"{cmd[0]} --out {what}"
            d = case(name)
            (d / f"dang{flag}").symlink_to(d / "nowhere")
            (d / f"folder{flag}").mkdir()
            code, err = neatnc([*cmd, "--out", target], d)
            add(name, code, err, d)
    # maze files
    d = case("maze file: a FIFO")
    os.mkfifo(d / "m.json")
    try:
        code, err = neatnc(["world", str(d / "m.json"), "--out", "w.xml"], d, timeout=30)
    except subprocess.TimeoutExpired:
        code, err = -1, "HUNG (30 s)"
    add("maze file: a FIFO", code, err, d)
    for name, make in (
        ("maze file: /dev/zero (a symlink m.json to it)", lambda f: f.symlink_to("/dev/zero")),
        ("maze file: 200 MB", lambda f: os.truncate(f.open("wb").name, 200_000_000)),
        ("maze file: a 100,000-deep JSON array", lambda f: f.write_text("[" * 100_000)),
        (
            "maze file: control characters in the name",
            lambda f: f.write_text(_maze(name="a\x00<b>\x1b")),
        ),
        (
            "maze file: a mover speed of 1e308",
            lambda f: f.write_text(
                _maze(
                    movers=[
                        {
                            "cx": 2.0,
                            "cy": 1.0,
                            "radius": 0.1,
                            "range_x": 0,
                            "range_y": 0.5,
                            "speed": 1e308,
                        }
                    ]
                )
            ),
        ),
        (
            "maze file: a wall from -1e308 to 1e308",
            lambda f: f.write_text(
                _maze(walls=[{"x0": -1e308, "y0": 0.0, "x1": 1e308, "y1": 0.1}])
            ),
        ),
        (
            "maze file: a 400-digit integer size",
            lambda f: f.write_text(
                _maze().replace('"size": [4.0, 2.0]', '"size": [' + "9" * 400 + ", 2.0]")
            ),
        ),
        (
            "maze file: a goal radius that covers the start",
            lambda f: f.write_text(_maze(goal_radius=3.5)),
        ),
    ):
        d = case(name)
        make(d / "m.json")
        try:
            code, err = neatnc(["world", str(d / "m.json"), "--out", "w.xml"], d, timeout=60)
        except subprocess.TimeoutExpired:
            code, err = -1, "HUNG (60 s)"
        add(name, code, err, d)
    # maze specs
    for name, spec in (
        ("maze spec random@² (a non-ASCII digit)", ["world", "random@²", "--out", "w.xml"]),
        ("maze spec random:²@0 as a training set", ["evolve", "--train-mazes", "random:²@0"]),
        (
            "maze spec random:100000@0 as a training set",
            ["evolve", "--train-mazes", "random:100000@0"],
        ),
        (
            "maze spec random:10000000000@0",
            ["evaluate", str(base), "--mazes", "random:10000000000@0"],
        ),
    ):
        d = case(name)
        extra = ["--out", str(d / "o")] if spec[0] == "evolve" else []
        extra += ["--out", str(d / "e.json")] if spec[0] == "evaluate" else []
        code, err = neatnc([*spec, *extra], d, timeout=120)
        add(name, code, err, d)
    d = case("two training mazes with the same name")
    for f, maze in (("a.json", MAZE_OK), ("b.json", {**MAZE_OK, "goal": [3.0, 1.0]})):
        (d / f).write_text(json.dumps(maze))
    code, err = neatnc(["evolve", "--train-mazes", "a.json,b.json", "--out", "o", *TINY], d)
    add("two training mazes with the same name", code, err, d)
    # NEAT configs neat-python rejects only later
    shipped = Path(__file__).resolve().parent.parent / "neatnc_mj" / "configs" / "neat-nc.ini"
    for name, key, value in (
        ("NEAT config: an unknown activation", "activation_options", "tanh bogus"),
        ("NEAT config: elitism above the population", "elitism", "60"),
        ("NEAT config: a negative compatibility threshold", "compatibility_threshold", "-1"),
        ("NEAT config: num_hidden = 5000, full connection", "num_hidden", "5000"),
    ):
        d = case(name)
        text = re.sub(rf"(?m)^{key}\s*=.*$", f"{key} = {value}", shipped.read_text())
        if key == "num_hidden":
            text = re.sub(r"(?m)^initial_connection\s*=.*$", "initial_connection = full", text)
        (d / "c.ini").write_text(text)
        code, err = neatnc(["evolve", "--config", "c.ini", "--out", "o", *TINY], d, timeout=120)
        add(name, code, err, d, ok="yes" if not (d / "o").exists() else "no")
    # a second resume of a running run
    d = case("a second evolve --resume of a run being resumed")
    long_run = ["evolve", "--out", str(d / "run"), "--generations", "40", "--pop", "20"]
    _kill_after(
        [*long_run, "--workers", "1", "--quiet"],
        d,
        lambda: (d / "run" / "checkpoint.pkl").is_file(),
        0.0,
    )
    first = subprocess.Popen(
        [*PY, "evolve", "--resume", str(d / "run"), "--quiet"],
        cwd=d,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    time.sleep(3.0)
    code, err = neatnc(["evolve", "--resume", str(d / "run"), "--quiet"], d)
    first.kill()
    first.wait()
    add("a second evolve --resume of a run being resumed", code, err, d)
    # SIGTERM to render
    d = case("render sent SIGTERM at a random moment")
    proc = subprocess.Popen(
        [*PY, "render", str(base), "--out", str(d / "v.mp4")],
        cwd=d,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while not any(d.glob(".v.mp4.*")) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.01)
    time.sleep(rng.uniform(0.0, 1.0))
    proc.terminate()
    _, err = proc.communicate()
    add("render sent SIGTERM at a random moment", proc.returncode, err, d)
    # a tampered winner
    d = case("winner.json with its fitness changed, then replay")
    shutil.copytree(base, d / "run")
    w = json.loads((d / "run" / "winner.json").read_text())
    w["metadata"]["fitness"] += 100.0
    (d / "run" / "winner.json").write_text(json.dumps(w))
    p = subprocess.run([*PY, "replay", str(d / "run")], capture_output=True, text=True, cwd=d)
    said = "does not reproduce the stored fitness" in p.stdout
    add(
        "winner.json with its fitness changed, then replay",
        p.returncode,
        p.stdout.strip().splitlines()[-1] if said else p.stderr,
        d,
        ok="yes" if said else "no",
    )
    return out


def _rows(folder: Path) -> list:
    """A sweep's rows without their wall times."""
    return sorted(
        (p.name, {k: v for k, v in json.loads(p.read_text()).items() if k != "wall_time_s"})
        for p in (folder / "rows").glob("*.json")
    )


def table(rows: list[Outcome]) -> str:
    head = (
        "| # | what was tried | exit | message (first line) | traceback | partial file left "
        "| resumed = uninterrupted, or as expected |\n|---|---|---|---|---|---|---|\n"
    )
    body = [
        f"| {i} | {o.case} | {o.code} | {o.message.replace('|', '/')} | "
        f"{'YES' if o.traceback else 'no'} | {'YES' if o.partial else 'no'} | {o.resumed_equal} |"
        for i, o in enumerate(rows, 1)
    ]
    return head + "\n".join(body) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument(
        "--out", type=Path, help="Markdown file to write the table into (between markers)"
    )
    ap.add_argument("--seed", type=int, default=0, help="seed of the random kill moments")
    ap.add_argument("--only", choices=["hostile", "kill"], help="run only these cases (no --out)")
    a = ap.parse_args()
    rng = random.Random(a.seed)
    env_display = os.environ.get("DISPLAY")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        if a.only == "hostile":
            rows = hostile_cases(work, rng)
        elif a.only == "kill":
            rows = kill_cases(work, rng)
        else:
            rows = file_cases(work) + run_file_cases(work) + option_cases(work)
            rows += kill_cases(work, rng) + hostile_cases(work, rng)
    if env_display is not None:
        os.environ["DISPLAY"] = env_display
    text = table(rows)
    bad = [
        o
        for o in rows
        if o.traceback
        or o.partial
        or o.resumed_equal == "no"
        or o.message.startswith(("UNPICKLED", "WROTE OUTSIDE", "HUNG"))
    ]
    print(text)
    print(
        f"{len(rows)} cases; {len(bad)} with a traceback, a partial file, an unpickled file or a "
        "resume that differs"
    )
    if a.out and not a.only:
        doc = (
            a.out.read_text() if a.out.is_file() else "<!-- faults:begin -->\n<!-- faults:end -->\n"
        )
        i, j = doc.index("<!-- faults:begin -->"), doc.index("<!-- faults:end -->")
        write_atomic(a.out, doc[: i + len("<!-- faults:begin -->")] + "\n" + text + doc[j:])
        print(f"wrote the table of {a.out}")


if __name__ == "__main__":
    main()
