"""TensorBoard event files of evolve, train-ppo and sweeps, read back with TensorBoard's reader."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("tensorboard")
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator  # noqa: E402

from neatnc_mj.algos.neat.evolve import Progress, evolve  # noqa: E402
from neatnc_mj.algos.neat.spec import RunSpec
from neatnc_mj.algos.ppo.spec import PPOSpec  # noqa: E402
from neatnc_mj.algos.ppo.train import train_ppo
from neatnc_mj.studies.experiment import Budget, plan, run_experiment  # noqa: E402


def _scalars(folder: Path) -> dict[str, list[tuple[int, float]]]:
    files = sorted(folder.rglob("events.out.tfevents.*"))
    assert files, f"no event file under {folder}"
    out: dict[str, list[tuple[int, float]]] = {}
    for f in files:
        acc = EventAccumulator(str(f))
        acc.Reload()
        for tag in acc.Tags()["scalars"]:
            out.setdefault(tag, []).extend((e.step, e.value) for e in acc.Scalars(tag))
    return out


def test_evolve_writes_a_scalar_per_generation_and_resume_goes_on(tmp_path: Path) -> None:
    spec = RunSpec("smaze", "neat-nc", generations=3, pop=6, seed=2)

    def stop_after_two(p: Progress) -> None:
        if p.generation == 2:
            raise KeyboardInterrupt

    tb = tmp_path / "tb"
    with pytest.raises(KeyboardInterrupt):
        evolve(spec, tmp_path / "run", workers=1, tensorboard=tb, on_generation=stop_after_two)
    result = evolve(None, tmp_path / "run", workers=1, resume=True, tensorboard=tb)
    got = _scalars(tb)
    tags = {"best_fitness", "mean_fitness", "species", "arrived", "collided", "agent_steps_per_s"}
    assert set(got) == {f"evolve/{t}" for t in tags}
    assert sorted(s for s, _ in got["evolve/best_fitness"]) == [0, 1, 2]  # none twice
    assert max(v for _, v in got["evolve/best_fitness"]) == pytest.approx(result["best_fitness"])
    assert all(v > 0 for _, v in got["evolve/agent_steps_per_s"])


def test_ppo_logs_through_sb3(tmp_path: Path) -> None:
    spec = PPOSpec("dynamic", steps=512, seed=0, n_steps=256, batch_size=128)
    train_ppo(spec, tmp_path / "ppo", tensorboard=tmp_path / "tb")
    got = _scalars(tmp_path / "tb")
    assert "train/loss" in got and "time/fps" in got
    assert max(s for s, _ in got["time/fps"]) == 512
    assert [p.name for p in (tmp_path / "tb").iterdir()] == ["ppo_0"]  # one run, resumed in place


def test_a_sweep_logs_every_run_in_its_own_folder(tmp_path: Path) -> None:
    jobs = plan(["smaze"], ["neat"], 2, Budget(generations=1, pop=4), tensorboard=tmp_path / "tb")
    run_experiment(jobs, tmp_path / "out", n_jobs=1)
    for key in ("neat-smaze-s0", "neat-smaze-s1"):
        assert [s for s, _ in _scalars(tmp_path / "tb" / key)["evolve/best_fitness"]] == [0]
