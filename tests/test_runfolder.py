"""Hostile run folders, as someone handing one over or racing a run would make them: each gets
one line and exit 2, nothing is written where it should not be, and a folder being written has
one writer."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from neatnc_mj.algos.neat.evolve import evolve
from neatnc_mj.algos.neat.spec import RunSpec
from neatnc_mj.cli.main import main
from neatnc_mj.runs.folder import NAMES, RunFolder, RunFolderError

RUN = Path(__file__).resolve().parent.parent / "docs/experiment/results/runs/neat-nc-smaze-s0"
TINY = ["--maze", "smaze", "--generations", "1", "--pop", "12", "--quiet"]


def one_line(capsys: pytest.CaptureFixture[str], needle: str) -> str:
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    assert needle in err, err
    return err


def copy_run(tmp_path: Path) -> Path:
    dst = tmp_path / "run"
    shutil.copytree(RUN, dst, ignore=shutil.ignore_patterns("*.pkl", "*.mp4"))
    return dst


def test_every_run_file_has_one_name_in_the_folder() -> None:
    f = RunFolder("r")
    assert f.stats == Path("r/stats.json") and f.winner_json == Path("r/winner.json")
    assert len(set(NAMES)) == len(NAMES) and RunFolder.CHECKPOINT in NAMES
    assert f.file(RunFolder.MODEL) == Path("r/model.zip")
    with pytest.raises(ValueError, match="not a run folder's file"):
        f.file("../../etc/passwd")


def test_an_out_that_is_a_dangling_link_is_refused(tmp_path, capsys) -> None:
    link = tmp_path / "out"
    link.symlink_to(tmp_path / "nowhere")
    assert main(["evolve", *TINY, "--out", str(link)]) == 2
    one_line(capsys, "which does not exist")
    assert not (tmp_path / "nowhere").exists()


def test_stats_of_the_wrong_shape_are_one_line_in_render_and_replay(tmp_path, capsys) -> None:
    run = copy_run(tmp_path)
    (run / "stats.json").write_text("[1, 2, 3]")
    assert main(["render", str(run), "--out", str(tmp_path / "m.png"), "--quiet"]) == 2
    one_line(capsys, "not a list of per-generation records")
    assert main(["replay", str(run)]) == 2
    one_line(capsys, "not a list of per-generation records")
    assert not (tmp_path / "m.png").exists()
    with pytest.raises(RunFolderError, match="is missing"):
        RunFolder(tmp_path / "none").read_stats()


@pytest.mark.parametrize("field", ["bias", "response", "weight"])
def test_a_winner_with_nan_in_it_is_not_a_network(tmp_path, capsys, field) -> None:
    run = copy_run(tmp_path)
    w = json.loads((run / "winner.json").read_text())
    rows = w["connections"] if field == "weight" else [n for n in w["nodes"] if field in n]
    rows[0][field] = math.nan
    (run / "winner.json").write_text(json.dumps(w))  # Python's json writes NaN
    assert main(["replay", str(run)]) == 2
    one_line(capsys, "not a finite number")


def test_a_winner_without_a_generation_is_refused(tmp_path, capsys) -> None:
    run = copy_run(tmp_path)
    w = json.loads((run / "winner.json").read_text())
    w["metadata"]["generation"] = "soon"
    (run / "winner.json").write_text(json.dumps(w))
    assert main(["replay", str(run)]) == 2
    one_line(capsys, "does not say the winner's fitness and generation")


def hold(out: Path) -> subprocess.Popen:
    """A child that holds ``out``'s claim, as a run writing it does."""
    code = (
        "import sys, time\nfrom pathlib import Path\nfrom neatnc_mj.runs.folder import RunFolder\n"
        "with RunFolder(Path(sys.argv[1])).claim(RuntimeError):\n"
        "    print('held', flush=True); time.sleep(60)\n"
    )
    child = subprocess.Popen(
        [sys.executable, "-c", code, str(out)], stdout=subprocess.PIPE, text=True
    )
    assert child.stdout.readline().strip() == "held"
    return child


def test_two_runs_into_one_folder_at_once_cannot_both_go_on(tmp_path, capsys) -> None:
    out = tmp_path / "same"
    child = hold(out)  # the first run made the folder and holds it, before its first write
    try:
        assert main(["evolve", *TINY, "--out", str(out)]) == 2
        one_line(capsys, "is being written by another run")
        assert list(out.iterdir()) == []  # the second wrote nothing
    finally:
        child.kill()
        child.wait()


def test_a_run_that_still_runs_cannot_be_resumed_beside_it(tmp_path) -> None:
    out, seen = tmp_path / "r", {}

    def try_resume(p) -> None:
        if p.generation == 1 and not seen:  # the run holds its folder while it runs
            r = subprocess.run(
                [sys.executable, "-m", "neatnc_mj", "evolve", "--resume", str(out), "--quiet"],
                capture_output=True, text=True, timeout=120,
            )  # fmt: skip
            seen.update(code=r.returncode, err=r.stderr.strip())

    evolve(RunSpec("smaze", "neat", 2, 12, seed=0), out, workers=1, on_generation=try_resume)
    assert seen["code"] == 2 and "still runs" in seen["err"], seen
    assert len(seen["err"].splitlines()) == 1
    assert (out / "result.json").is_file()  # the run itself went on to the end
