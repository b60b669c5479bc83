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

from neatnc_mj.io import write_atomic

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


def _rows(folder: Path) -> list:
    """A sweep's rows without their wall times."""
    return sorted(
        (p.name, {k: v for k, v in json.loads(p.read_text()).items() if k != "wall_time_s"})
        for p in (folder / "rows").glob("*.json")
    )


def table(rows: list[Outcome]) -> str:
    head = (
        "| # | what was tried | exit | message (first line) | traceback | partial file left "
        "| resumed = uninterrupted |\n|---|---|---|---|---|---|---|\n"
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
    a = ap.parse_args()
    rng = random.Random(a.seed)
    env_display = os.environ.get("DISPLAY")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        rows = file_cases(work) + run_file_cases(work) + option_cases(work) + kill_cases(work, rng)
    if env_display is not None:
        os.environ["DISPLAY"] = env_display
    text = table(rows)
    bad = [
        o
        for o in rows
        if o.traceback or o.partial or o.resumed_equal == "no" or o.message.startswith("UNPICKLED")
    ]
    print(text)
    print(
        f"{len(rows)} cases; {len(bad)} with a traceback, a partial file, an unpickled file or a "
        "resume that differs"
    )
    if a.out:
        doc = (
            a.out.read_text() if a.out.is_file() else "<!-- faults:begin -->\n<!-- faults:end -->\n"
        )
        i, j = doc.index("<!-- faults:begin -->"), doc.index("<!-- faults:end -->")
        write_atomic(a.out, doc[: i + len("<!-- faults:begin -->")] + "\n" + text + doc[j:])
        print(f"wrote the table of {a.out}")


if __name__ == "__main__":
    main()
