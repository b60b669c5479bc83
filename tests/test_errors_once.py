"""An error is raised once, as a ``NeatncError`` subclass: where a library call used to catch one
error and raise another with the same message, the first now travels as it is, and the command
line still prints it as the same one line with exit status 2."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest

from neatnc_mj.cli.main import main
from neatnc_mj.core.errors import NeatncError

ROOT = Path(__file__).resolve().parent.parent
RUN = ROOT / "docs" / "experiment" / "results" / "runs" / "neat-nc-smaze-s0"
CELLS = (
    "--cells: unknown cells model 'bogus': choose spine, geometry, paper or rays, with options as "
    "MODEL:key=value (geometry:walls=shape|spine,movers=shape|spine; "
    "spine:mover_value=V,ahead=S,reach=fixed|auto; paper:spacing=M; rays:n=N)"
)


def line(capsys: pytest.CaptureFixture[str]) -> str:
    """The one line a command wrote to stderr."""
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


@pytest.fixture
def bad_winner(tmp_path: Path) -> Path:
    """A committed run whose ``winner.json`` is not a network export."""
    run = tmp_path / "run"
    shutil.copytree(RUN, run)
    (run / "winner.json").write_text("{}")
    return run


@pytest.mark.parametrize("command", ["replay", "render", "evaluate"])
def test_a_bad_winner_is_one_line(bad_winner: Path, tmp_path: Path, capsys, command: str) -> None:
    """``load_winner``'s NetJSONError reaches the command as it is (replay, and through
    ``load_run``: render, evaluate)."""
    extra = {
        "replay": [],
        "render": ["--png", str(tmp_path / "m.png")],
        "evaluate": ["--mazes", "zigzag", "--out", str(tmp_path / "e.json")],
    }[command]
    assert main([command, str(bad_winner), *extra]) == 2
    assert line(capsys) == (
        f"neatnc {command}: error: {bad_winner}/winner.json: not a neat-python network export "
        "(KeyError('network_type'))"
    )


def test_bad_cells_of_a_classical_controller_are_one_line(tmp_path: Path, capsys) -> None:
    """``controller_info`` lets ``check_sensing``'s SensingError through."""
    argv = ["evaluate", "--algo", "bug2", "--cells", "bogus", "--mazes", "smaze"]
    assert main([*argv, "--out", str(tmp_path / "e.json")]) == 2
    assert line(capsys) == f"neatnc evaluate: error: {CELLS}"


def test_bad_sensing_is_a_neatnc_error_with_the_same_message(tmp_path: Path) -> None:
    """Each trainer and the classical runner raise ``check_sensing``'s error itself."""
    from neatnc_mj.algos.classical.baseline import run_classical
    from neatnc_mj.algos.neat.evolve import evolve
    from neatnc_mj.algos.neat.spec import RunSpec
    from neatnc_mj.algos.ppo.train import PPOSpec, train_ppo
    from neatnc_mj.physics.sensing.border import SensingError, check_sensing

    calls = [
        (lambda: check_sensing("bogus", 1.0), CELLS),
        (lambda: run_classical("bug2", "smaze", 0, tmp_path / "b", cells="bogus"), CELLS),
        (lambda: evolve(RunSpec("smaze", "neat-nc", cells="bogus"), tmp_path / "e"), CELLS),
        (
            lambda: evolve(RunSpec("smaze", "neat-nc", radar_range=0.0), tmp_path / "e"),
            "--radar-range must be > 0 (m), got 0.0",
        ),
        (lambda: train_ppo(PPOSpec("smaze", cells="bogus"), tmp_path / "p"), CELLS),
    ]
    for call, message in calls:
        with pytest.raises(SensingError) as e:
            call()
        assert isinstance(e.value, NeatncError) and isinstance(e.value, ValueError)
        assert str(e.value) == message
    assert not any(tmp_path.iterdir())  # refused before anything is written


def test_a_bad_perturbation_of_ppo_is_the_perturbation_error(tmp_path: Path) -> None:
    from neatnc_mj.algos.ppo.train import PPOSpec, train_ppo
    from neatnc_mj.physics.perturb import PerturbError

    with pytest.raises(PerturbError, match=r"^unknown perturbation 'bogus': use one of flip"):
        train_ppo(PPOSpec("smaze", perturb="bogus=1"), tmp_path / "p")


def test_tensorboard_missing_is_one_line(tmp_path: Path, capsys, monkeypatch) -> None:
    """``evolve --tensorboard`` without torch's tensorboard: TensorBoardMissing, one line."""
    from neatnc_mj.core.tb import TensorBoardMissing

    assert issubclass(TensorBoardMissing, NeatncError)
    assert issubclass(TensorBoardMissing, ImportError)
    monkeypatch.setitem(sys.modules, "torch.utils.tensorboard", None)  # import fails
    argv = ["evolve", "--generations", "1", "--pop", "4", "--workers", "1", "--quiet"]
    argv += ["--out", str(tmp_path / "r"), "--tensorboard", str(tmp_path / "tb")]
    assert main(argv) == 2
    assert line(capsys) == (
        'neatnc evolve: error: --tensorboard needs torch and tensorboard: pip install -e ".[ppo]"'
    )


def test_a_diverged_simulation_is_one_line(tmp_path: Path, capsys, monkeypatch) -> None:
    """SimulationError is a NeatncError: the command prints it as one line, exit status 2."""
    from neatnc_mj.physics.simulator import SimulationError, Simulator

    assert issubclass(SimulationError, NeatncError) and issubclass(SimulationError, RuntimeError)

    def diverge(self, actions):  # noqa: ANN001, ANN202
        raise SimulationError("MuJoCo diverged (a test's)")

    monkeypatch.setattr(Simulator, "step", diverge)
    assert main(["replay", str(RUN)]) == 2
    assert line(capsys) == "neatnc replay: error: MuJoCo diverged (a test's)"
