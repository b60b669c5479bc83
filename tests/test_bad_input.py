"""Bad input as a hostile user would give it: one line, a non-zero exit, nothing written where
it should not be, nothing that hangs or fills memory (``docs/reliability.md`` lists them all)."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from neatnc_mj.algos.neat.evolve import evolve
from neatnc_mj.algos.neat.spec import RunSpec
from neatnc_mj.cli.main import main
from neatnc_mj.core.io import folder_lock

ROOT = Path(__file__).resolve().parent.parent
MAZE = {
    "name": "corridor",
    "size": [4.0, 2.0],
    "walls": [{"x0": 0.0, "y0": 0.0, "x1": 4.0, "y1": 0.1}],
    "start": [0.5, 1.0, 0.0],
    "goal": [3.5, 1.0],
    "goal_radius": 0.2,
    "see_zone": [3.0, 0.5, 4.0, 1.5],
}
MOVER = {"cx": 2.0, "cy": 1.0, "radius": 0.1, "range_x": 0.0, "range_y": 0.5, "speed": 0.05}


def one_line(capsys: pytest.CaptureFixture[str], *needles: str) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert "Traceback" not in err
    for n in needles:
        assert n in err, err
    return err


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("r") / "run"
    evolve(RunSpec("smaze", "neat-nc", 1, 4, seed=0), out, workers=1)
    return out


@pytest.mark.parametrize(
    ("command", "suffix"),
    [(["world", "smaze"], ".xml"), (["report", "RESULTS"], ".md"), (["evaluate", "RUN"], ".json")],
)
@pytest.mark.parametrize(
    ("what", "needle"),
    [
        ("dangling", "is a symbolic link"),
        ("under-file", "afile is a file, not a folder"),
        ("too-long", "a name too long for the file system"),
        ("folder", "is a folder"),
    ],
)
def test_a_bad_out_path_is_one_line(
    tmp_path, capsys, monkeypatch, run, command, suffix, what, needle
):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("x")
    (tmp_path / f"dang{suffix}").symlink_to(tmp_path / "nowhere")
    (tmp_path / f"folder{suffix}").mkdir()
    target = {
        "dangling": f"dang{suffix}",
        "under-file": f"afile/o{suffix}",
        "too-long": "x" * 300 + suffix,
        "folder": f"folder{suffix}",
    }[what]
    results = ROOT / "docs" / "experiment" / "results"
    cmd = [str(results) if c == "RESULTS" else str(run) if c == "RUN" else c for c in command]
    if cmd[0] == "evaluate":
        cmd += ["--mazes", "random@3", "--quiet"]
    assert main([*cmd, "--out", target]) == 2
    one_line(capsys, needle)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["afile", f"dang{suffix}", f"folder{suffix}"]
    )


def _maze_file(tmp_path: Path, what: str) -> Path:
    f = tmp_path / "m.json"
    if what == "fifo":
        os.mkfifo(f)
    elif what == "dev-zero":
        f.symlink_to("/dev/zero")
    elif what == "200MB":
        with f.open("wb") as h:
            h.truncate(200_000_000)
    elif what == "deep":
        f.write_text("[" * 100_000 + "]" * 100_000)
    else:
        d = json.loads(json.dumps(MAZE))
        if what == "control-chars":
            d["name"] = "a\x00<b>\x1b"
        elif what == "mover-speed":
            d["movers"] = [{**MOVER, "speed": 1e308}]
        elif what == "huge-wall":
            d["walls"] = [{"x0": -1e308, "y0": 0.0, "x1": 1e308, "y1": 0.1}]
        elif what == "goal-covers-start":
            d["goal_radius"] = 3.5
        text = json.dumps(d)
        if what == "400-digits":
            text = text.replace('"size": [4.0, 2.0]', '"size": [' + "9" * 400 + ", 2.0]")
        f.write_text(text)
    return f


@pytest.mark.parametrize(
    ("what", "needle"),
    [
        ("fifo", "not a regular file"),
        ("dev-zero", "not a regular file"),
        ("200MB", "too large for a maze file"),
        ("deep", "nested too deeply"),
        ("control-chars", "printable characters"),
        ("mover-speed", "radians per step"),
        ("huge-wall", "outside the"),
        ("400-digits", "size must be a list of 2 numbers"),
        ("goal-covers-start", "covers the start"),
    ],
)
def test_a_hostile_maze_file_is_one_line_at_once(tmp_path, capsys, what, needle):
    f = _maze_file(tmp_path, what)
    t = time.perf_counter()
    assert main(["world", str(f), "--out", str(tmp_path / "w.xml")]) == 2
    assert time.perf_counter() - t < 30  # neither hangs on the FIFO nor reads 200 MB
    one_line(capsys, needle)
    assert not (tmp_path / "w.xml").exists()


@pytest.mark.parametrize(
    ("command", "needle"),
    [
        (["world", "random@²", "--out", "w.xml"], "bad generated maze"),
        (["world", "random@٣", "--out", "w.xml"], "bad generated maze"),
        (["evolve", "--train-mazes", "random:²@0", "--out", "o"], "bad part"),
        (["evolve", "--train-mazes", "random:100000@0", "--out", "o"], "at most 2000"),
        (["evaluate", "RUN", "--mazes", "random:10000000000@0", "--out", "e.json"], "at most"),
        (["evolve", "--train-mazes", "random:2@0:cols=٣", "--out", "o"], "bad value"),
    ],
)
def test_a_bad_maze_spec_is_one_line(tmp_path, capsys, monkeypatch, run, command, needle):
    monkeypatch.chdir(tmp_path)
    t = time.perf_counter()
    assert main([str(run) if c == "RUN" else c for c in command]) == 2
    assert time.perf_counter() - t < 20  # refused before any maze is built
    one_line(capsys, needle)
    assert list(tmp_path.iterdir()) == []


def test_two_training_mazes_with_one_name_are_refused(tmp_path, capsys):
    for f, goal in (("a.json", [3.5, 1.0]), ("b.json", [3.0, 1.0])):
        (tmp_path / f).write_text(json.dumps({**MAZE, "goal": goal}))
    sets = f"{tmp_path / 'a.json'},{tmp_path / 'b.json'}"
    assert main(["evolve", "--train-mazes", sets, "--out", str(tmp_path / "o")]) == 2
    one_line(capsys, "are both named 'corridor'")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("key", "value", "needle"),
    [
        ("activation_options", "tanh bogus", "unknown activation function 'bogus'"),
        ("elitism", "60", "below what each species keeps (elitism 60"),
        ("compatibility_threshold", "-1", "compatibility_threshold = -1.0 must be > 0"),
        ("num_hidden", "5000", "num_hidden = 5000"),
    ],
)
def test_a_neat_config_that_fails_only_later_is_refused_first(tmp_path, capsys, key, value, needle):
    shipped = (ROOT / "neatnc_mj" / "configs" / "neat-nc.ini").read_text()
    text = re.sub(rf"(?m)^{key}\s*=.*$", f"{key} = {value}", shipped)
    assert text != shipped
    if key == "num_hidden":
        text = re.sub(r"(?m)^initial_connection\s*=.*$", "initial_connection = full", text)
    (tmp_path / "c.ini").write_text(text)
    out = tmp_path / "o"
    assert main(["evolve", "--config", str(tmp_path / "c.ini"), "--out", str(out)]) == 2
    one_line(capsys, needle)
    assert not out.exists()


def test_a_second_resume_of_a_run_being_resumed_is_refused(tmp_path, capsys):
    out = tmp_path / "r"

    def stop(p) -> None:
        if p.generation == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        evolve(RunSpec("smaze", "neat", 3, 4, seed=0), out, workers=1, on_generation=stop)
    # another process resuming it holds the lock: the same flock, taken here in a child
    child = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from neatnc_mj.core.io import folder_lock\n"
         "with folder_lock(sys.argv[1], 'x'):\n    print('held', flush=True); time.sleep(60)",
         str(out)],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert child.stdout.readline().strip() == "held"
        assert main(["evolve", "--resume", str(out), "--quiet"]) == 2
        one_line(capsys, "is being resumed by another process")
    finally:
        child.kill()
        child.wait()
    with folder_lock(out, "x"):  # released when its holder dies
        pass
    assert main(["evolve", "--resume", str(out), "--quiet"]) == 0


def test_sigterm_leaves_no_temporary_file(tmp_path):
    """``kill`` of a command mid-write: its atomic write removes its temporary file (a world
    file written many times stands for an MP4 that takes long; render's is the same code)."""
    code = (
        "import sys, time\n"
        "from neatnc_mj.core import io\n"
        "real = io.os.replace\n"
        "def slow(a, b):\n"
        "    print('writing', flush=True); time.sleep(60); real(a, b)\n"
        "io.os.replace = slow\n"
        "from neatnc_mj.cli.main import main\n"
        "sys.exit(main(['world', 'smaze', '--out', sys.argv[1]]))\n"
    )
    p = subprocess.Popen(
        [sys.executable, "-c", code, str(tmp_path / "w.xml")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert p.stdout.readline().strip() == "writing"
    assert any(tmp_path.iterdir())  # the temporary file exists now
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=30)
    assert p.returncode == 130 and "interrupted" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []
