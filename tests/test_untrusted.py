"""Files someone hands you are data: no pickle is read unless this user's key signed it, and a
PPO model is loaded without unpickling anything. Each case with a hostile file, as an attacker
would write it: reading it would create a file ``pwned``."""

from __future__ import annotations

import base64
import io
import json
import os
import pickle
import shutil
import zipfile
from pathlib import Path

import pytest

from neatnc_mj.algos.neat.evolve import evolve
from neatnc_mj.algos.neat.spec import RunSpec
from neatnc_mj.cli.main import main
from neatnc_mj.core.io import UntrustedFile, key_path, read_signed_pickle, write_signed_pickle

ROOT = Path(__file__).resolve().parent.parent
PPO_RUN = ROOT / "docs" / "experiment" / "results" / "runs" / "ppo-smaze-s10"


class Pwn:
    """Unpickled, it creates the file ``target``."""

    def __init__(self, target: Path) -> None:
        self.target = target

    def __reduce__(self):
        return (os.system, (f"touch {self.target}",))


def test_a_signed_pickle_reads_back_and_a_changed_or_unsigned_one_is_refused(tmp_path):
    p = tmp_path / "c.pkl"
    write_signed_pickle(p, {"a": [1, 2.5]})
    assert read_signed_pickle(p) == {"a": [1, 2.5]}
    assert key_path().stat().st_mode & 0o077 == 0  # the key is the user's alone
    raw = bytearray(p.read_bytes())
    raw[-3] ^= 1
    p.write_bytes(bytes(raw))
    with pytest.raises(UntrustedFile, match="does not match its signature"):
        read_signed_pickle(p)
    p.write_bytes(pickle.dumps(Pwn(tmp_path / "pwned")))
    with pytest.raises(UntrustedFile, match="is not signed.*--trust-checkpoint"):
        read_signed_pickle(p)
    assert not (tmp_path / "pwned").exists()
    p.write_bytes(pickle.dumps([3]))
    assert read_signed_pickle(p, trust=True) == [3]  # the user vouches for it


def test_another_users_key_does_not_check(tmp_path, monkeypatch):
    p = tmp_path / "c.pkl"
    write_signed_pickle(p, 1)
    monkeypatch.setenv("NEATNC_CONFIG_DIR", str(tmp_path / "other-user"))
    with pytest.raises(UntrustedFile, match="does not match its signature"):
        read_signed_pickle(p)


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory) -> Path:
    """An evolution run stopped after its first generation's checkpoint."""
    out = tmp_path_factory.mktemp("runs") / "r"

    def stop(p) -> None:
        if p.generation == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        evolve(RunSpec("smaze", "neat-nc", 3, 6, seed=1), out, workers=1, on_generation=stop)
    return out


@pytest.mark.parametrize("command", ["evolve", "train-ppo"])
def test_resume_refuses_a_hostile_checkpoint_in_one_line(interrupted, tmp_path, capsys, command):
    run = tmp_path / "r"
    shutil.copytree(interrupted, run)
    if command == "train-ppo":
        spec = {"maze": "smaze", "steps": 768, "seed": 1, "n_steps": 256, "batch_size": 128}
        (run / "run.json").write_text(json.dumps({"algo": "ppo", "spec": spec}))
    (run / "checkpoint.pkl").write_bytes(pickle.dumps(Pwn(tmp_path / "pwned")))
    assert main([command, "--resume", str(run)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "checkpoint.pkl is not signed" in err
    assert "--trust-checkpoint" in err
    assert not (tmp_path / "pwned").exists()


def test_a_trusted_unsigned_checkpoint_resumes(interrupted, tmp_path, capsys):
    run = tmp_path / "r"
    shutil.copytree(interrupted, run)
    ckpt = read_signed_pickle(run / "checkpoint.pkl")
    (run / "checkpoint.pkl").write_bytes(pickle.dumps(ckpt))  # as an older version wrote it
    assert main(["evolve", "--resume", str(run), "--quiet"]) == 2
    capsys.readouterr()
    assert main(["evolve", "--resume", str(run), "--quiet", "--trust-checkpoint"]) == 0
    assert json.loads((run / "result.json").read_text())["generations"] == 3


def test_a_map_of_a_run_with_an_unsigned_checkpoint_draws_the_winner_alone(interrupted, tmp_path):
    from neatnc_mj.algos import load_run
    from neatnc_mj.studies.traces import population_traces

    run = tmp_path / "r"
    shutil.copytree(interrupted, run)
    assert main(["evolve", "--resume", str(run), "--quiet"]) == 0
    info = load_run(run)
    assert len(population_traces(info)) == 6  # signed: the final generation is drawn
    (run / "checkpoint.pkl").write_bytes(pickle.dumps(Pwn(tmp_path / "pwned")))
    with pytest.warns(UserWarning, match="is not signed.*only the winner's path is drawn"):
        assert population_traces(info) == []
    assert not (tmp_path / "pwned").exists()


def _serialized(obj: object) -> dict[str, str]:
    return {":type:": "x", ":serialized:": base64.b64encode(pickle.dumps(obj)).decode()}


def _rewrite_zip(src: Path, dst: Path, change) -> None:
    with zipfile.ZipFile(src) as z:
        files = {n: z.read(n) for n in z.namelist()}
    change(files)
    with zipfile.ZipFile(dst, "w") as z:
        for n, b in files.items():
            z.writestr(n, b)


@pytest.fixture
def ppo_run(tmp_path) -> Path:
    pytest.importorskip("stable_baselines3")
    run = tmp_path / "ppo"
    shutil.copytree(PPO_RUN, run)
    return run


def test_a_ppo_model_is_loaded_without_unpickling_its_entries(ppo_run, tmp_path):
    from neatnc_mj.algos.ppo.policy import load_model

    def poison(files: dict) -> None:  # every pickled entry would run code
        data = json.loads(files["data"])
        for k, v in data.items():
            if isinstance(v, dict) and ":serialized:" in v:
                data[k] = _serialized(Pwn(tmp_path / "pwned"))
        files["data"] = json.dumps(data).encode()

    _rewrite_zip(PPO_RUN / "model.zip", ppo_run / "model.zip", poison)
    model = load_model(ppo_run)
    assert not (tmp_path / "pwned").exists()
    assert model.observation_space.shape == (8,) and model.policy is not None


def test_a_ppo_model_with_an_unknown_pickled_entry_is_refused(ppo_run, tmp_path, capsys):
    def add(files: dict) -> None:
        data = json.loads(files["data"])
        data["evil"] = _serialized(Pwn(tmp_path / "pwned"))
        files["data"] = json.dumps(data).encode()

    _rewrite_zip(PPO_RUN / "model.zip", ppo_run / "model.zip", add)
    assert (
        main(
            [
                "evaluate",
                str(ppo_run),
                "--mazes",
                "dynamic",
                "--out",
                str(tmp_path / "e.json"),
                "--quiet",
            ]
        )
        == 2
    )
    err = capsys.readouterr().err.strip()
    assert (
        len(err.splitlines()) == 1 and "pickled entries this program does not write (evil)" in err
    )
    assert not (tmp_path / "pwned").exists()


def test_a_ppo_model_with_hostile_weights_is_refused(ppo_run, tmp_path):
    from neatnc_mj.algos.ppo.policy import load_model
    from neatnc_mj.algos.ppo.spec import PPOError

    def weights(files: dict) -> None:
        buf = io.BytesIO()
        pickle.dump(Pwn(tmp_path / "pwned"), buf)
        files["policy.pth"] = buf.getvalue()

    _rewrite_zip(PPO_RUN / "model.zip", ppo_run / "model.zip", weights)
    with pytest.raises(PPOError, match="cannot be loaded as this program's model"):
        load_model(ppo_run)
    assert not (tmp_path / "pwned").exists()


@pytest.mark.parametrize(
    ("row", "why"),
    [
        ({"key": "../../../X"}, "is not its file's name"),
        ({"maze": "a/../../../X"}, "is not a plain name"),
        ({"maze": 5}, "is not a plain name"),
        ({"algo": ["neat"]}, "is not a plain name"),
        ({"fitness": "high"}, "is not a number"),
        ({"success": "yes"}, "is not true or false"),
        ({"run": "../../elsewhere"}, "is not a folder inside"),
        ({"run": "/etc"}, "is not a folder inside"),
    ],
)
def test_report_skips_a_row_whose_names_or_types_are_wrong(tmp_path, capsys, row, why):
    src = ROOT / "docs" / "experiment" / "results"
    root = tmp_path / "deep" / "er" / "results"
    for key in ("neat-nc-smaze-s0", "neat-smaze-s0"):
        (root / "rows").mkdir(parents=True, exist_ok=True)
        shutil.copy(src / "rows" / f"{key}.json", root / "rows" / f"{key}.json")
        shutil.copytree(src / "runs" / key, root / "runs" / key)
    good = json.loads((src / "rows" / "neat-smaze-s1.json").read_text())
    (root / "rows" / "neat-smaze-s1.json").write_text(json.dumps({**good, **row}))
    before = set(tmp_path.rglob("*"))
    with pytest.warns(UserWarning, match=f"neat-smaze-s1.json: skipped, .*{why}"):
        assert main(["report", str(root)]) == 0
    made = set(tmp_path.rglob("*")) - before
    assert made and all(p.is_relative_to(root) for p in made)  # nothing written outside
    assert "wrote" in capsys.readouterr().out
