"""Perturbations: each does what it says, nominal is the nominal simulation bit for bit, runs
stay reproducible, and bad specs get one line."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from neatnc_mj.algos import registry as algorithms
from neatnc_mj.physics.perturb import (
    KNOBS,
    PRESETS,
    PerturbError,
    level_spec,
    parse_perturb,
    reset_seed,
)
from neatnc_mj.physics.sensing import cells as cells_mod
from neatnc_mj.physics.simulator import Simulator
from neatnc_mj.task.episode import evaluate
from neatnc_mj.world.maze import Maze, Wall, paper_maze
from neatnc_mj.world.robot import V_MAX

BOX = (Wall(0, 0, 6, 0.1), Wall(0, 3.9, 6, 4), Wall(0, 0, 0.1, 4), Wall(5.9, 0, 6, 4))
AHEAD = np.array([[0.0, 1.0]])


def arena(walls=()) -> Maze:
    return Maze("open", (6.0, 4.0), BOX + tuple(walls), (0.5, 2.0, 0.0), (5.5, 3.5), 0.2,
                (4.0, 3.0, 5.9, 3.9), ())  # fmt: skip


def wall_follower() -> object:
    return algorithms.get("wall-follower").make_controller()


# ---------------------------------------------------------------- the spec


def test_specs_parse_to_a_canonical_form_and_presets_expand() -> None:
    p = parse_perturb(" delay=2, flip=0.05,friction=0.5:1.5 ")
    assert p.spec == "flip=0.05,delay=2,friction=0.5:1.5"  # the table's order
    assert parse_perturb(p.spec) == p
    assert parse_perturb(None) is None and parse_perturb("") is None
    assert parse_perturb("none") is None
    d = parse_perturb("default")
    assert d.spec == parse_perturb(PRESETS["default"]).spec
    assert parse_perturb("default,delay=3").high("delay") == 3  # later ones win
    assert parse_perturb("timestep=0.005").timestep == 0.005


@pytest.mark.parametrize(
    ("spec", "says"),
    [
        ("flip=2", "must lie in [0, 1]"),
        ("bogus=1", "unknown perturbation 'bogus'"),
        ("flip", "write name=value"),
        ("flip=x", "not a number"),
        ("friction=2:1", "low end is above"),
        ("delay=1.5", "whole number"),
        ("timestep=0.001:0.01", "one value, not a range"),
        ("timestep=0.03", "must divide"),
        ("flip=0.1,,delay=1", "empty part"),
        ("mass=nan", "must lie in"),
    ],
)
def test_bad_specs_say_what_is_wrong(spec: str, says: str) -> None:
    with pytest.raises(PerturbError, match=says.replace("[", r"\[").replace("]", r"\]")):
        parse_perturb(spec)


def test_curve_levels_scale_the_preset_from_nominal() -> None:
    assert level_spec("flip", 0.1) == "flip=0.1"
    zero = parse_perturb(level_spec("default", 0)).ranges
    assert all(lo == hi == KNOBS[n].nominal for n, lo, hi in zero)
    half = parse_perturb(level_spec("default", 0.5))
    assert dict((n, (lo, hi)) for n, lo, hi in half.ranges)["friction"] == (0.85, 1.15)
    with pytest.raises(PerturbError, match="unknown perturbation kind"):
        level_spec("timestep", 0.005)


# ---------------------------------------------------------------- nominal stays nominal


def test_a_spec_at_nominal_is_the_nominal_simulation_bit_for_bit() -> None:
    maze = paper_maze("dynamic")
    nominal = ",".join(
        ["flip=0", "radar_noise=0", "radar_dropout=0", "heading_noise=0", "wheel_noise=0",
         "motor=1", "delay=0", "friction=1", "mass=1", "wheel_radius=1", "mover_speed=1"]
    )  # fmt: skip
    for obs in ("cells", "radar"):
        a = evaluate(maze, [wall_follower()], obs, np.array([0.3, 1, 2, 3, 4]), record=[0])
        b = evaluate(maze, [wall_follower()], obs, np.array([0.3, 1, 2, 3, 4]), record=[0],
                     perturb=nominal, perturb_seed=7)  # fmt: skip
        assert a.fitness.tolist() == b.fitness.tolist()
        assert a.steps.tolist() == b.steps.tolist()
        np.testing.assert_array_equal(np.array(a.traces[0].poses), np.array(b.traces[0].poses))
        np.testing.assert_array_equal(np.array(a.traces[0].cells), np.array(b.traces[0].cells))


# ---------------------------------------------------------------- sensors


def _many_steps(spec: str, n: int = 400, agents: int = 1, obs=("cells", "radar")):
    sim = Simulator(paper_maze("dynamic"), agents, seed=0, perturb=spec, observe=obs)
    exact = Simulator(paper_maze("dynamic"), agents, seed=0, observe=obs)
    sim.reset(phases=np.zeros(5), perturb_seed=3)
    exact.reset(phases=np.zeros(5))
    rng = np.random.default_rng(0)
    out = []
    for _ in range(n):
        a = np.column_stack([rng.uniform(-0.3, 0.3, agents), np.full(agents, -0.6)])
        s, e = sim.step(a), exact.step(a)
        if s.done.any():
            break
        np.testing.assert_array_equal(s.pose, e.pose)  # sensor noise never moves the robot
        out.append((s, e))
    return out


def test_cell_flips_happen_at_their_rate() -> None:
    p = 0.1
    steps = _many_steps(f"flip={p}")
    flipped = np.concatenate([s.cells[0, :18] != e.cells[0, :18] for s, e in steps])
    k, n = int(flipped.sum()), flipped.size
    ci = stats.binomtest(k, n).proportion_ci(0.999)
    assert ci.low <= p <= ci.high, f"{k}/{n} flipped"
    for s, e in steps:  # head direction and speed are not binary cells: never flipped
        np.testing.assert_array_equal(s.cells[0, 18:], e.cells[0, 18:])


def test_radar_noise_and_dropout_at_their_levels() -> None:
    steps = _many_steps("radar_noise=0.05", obs=("radar",))
    diff = np.concatenate([s.radar[0] - e.radar[0] for s, e in steps])
    inside = np.concatenate([(e.radar[0] > 0.2) & (e.radar[0] < 0.8) for s, e in steps])
    assert np.std(diff[inside]) == pytest.approx(0.05, rel=0.1)  # away from the clipping
    assert abs(np.mean(diff[inside])) < 0.01
    steps = _many_steps("radar_dropout=0.2", obs=("radar",))
    seen = np.concatenate([e.radar[0] < 1.0 for s, e in steps])
    lost = np.concatenate([s.radar[0] == 1.0 for s, e in steps])[seen]
    ci = stats.binomtest(int(lost.sum()), lost.size).proportion_ci(0.999)
    assert ci.low <= 0.2 <= ci.high


def test_heading_noise_moves_the_goal_cells_only() -> None:
    steps = _many_steps("heading_noise=20", obs=("cells",))
    for s, e in steps:
        np.testing.assert_array_equal(s.cells[0, cells_mod.BORDER], e.cells[0, cells_mod.BORDER])
    # the head-direction cells' bearing moved by N(0, 20 deg)
    bear = [np.arctan2(*c.cells[0, cells_mod.HEAD]) for c in (s for s, _ in steps)]
    true = [np.arctan2(*c.cells[0, cells_mod.HEAD]) for c in (e for _, e in steps)]
    err = np.degrees(np.angle(np.exp(1j * (np.array(true) - np.array(bear)))))
    assert np.std(err) == pytest.approx(20, rel=0.15)


# ---------------------------------------------------------------- actuators


def test_a_delay_of_k_shifts_the_applied_command_by_k_steps() -> None:
    rng = np.random.default_rng(1)
    cmds = np.column_stack([rng.uniform(-1, 1, 40), rng.uniform(-1, 1, 40)])
    k = 3
    late = Simulator(arena(), 1, seed=0, perturb=f"delay={k}")
    late.reset(perturb_seed=0)
    now = Simulator(arena(), 1, seed=0)
    now.reset()
    stopped = np.array([0.0, -1.0])
    shifted = np.vstack([np.tile(stopped, (k, 1)), cmds[:-k]])
    a = [late.step(c[None]).pose[0].copy() for c in cmds]
    b = [now.step(c[None]).pose[0].copy() for c in shifted]
    np.testing.assert_array_equal(np.array(a), np.array(b))


def test_wheel_noise_spreads_the_path_and_is_reproducible() -> None:
    ends = []
    for seed in (0, 1, 0):
        sim = Simulator(arena(), 1, seed=0, perturb="wheel_noise=0.2")
        sim.reset(perturb_seed=seed)
        for _ in range(30):
            s = sim.step(AHEAD)
        ends.append(s.pose[0].copy())
    np.testing.assert_array_equal(ends[0], ends[2])
    assert np.abs(ends[0] - ends[1]).max() > 1e-3


def _start_up(spec: str | None) -> tuple[float, float]:
    """Seconds to 90% of the top speed from rest, and the speed after 3 s."""
    sim = Simulator(arena(), 1, seed=0, perturb=spec)
    sim.reset(perturb_seed=0)
    speeds = [sim.step(AHEAD).speed[0] for _ in range(30)]
    rise = (
        (np.argmax(np.array(speeds) >= 0.9 * V_MAX) + 1) * 0.1
        if max(speeds) >= 0.9 * V_MAX
        else np.inf
    )
    return float(rise), float(speeds[-1])  # fmt: skip


def test_physics_changes_move_the_start_up_the_way_physics_says() -> None:
    rise0, v0 = _start_up(None)
    assert v0 == pytest.approx(V_MAX, rel=3e-3)
    # torque-limited start: twice the mass, or half the torque, accelerates about half as fast
    rise_m, v_m = _start_up("mass=2")
    rise_t, v_t = _start_up("motor=0.5")
    assert rise_m > 1.4 * rise0 and rise_t > 1.4 * rise0
    assert v_m == pytest.approx(V_MAX, rel=5e-3) and v_t == pytest.approx(V_MAX, rel=5e-3)
    # the wheels slip on an icy floor: the start is limited by friction, not the motors
    rise_f, _ = _start_up("friction=0.02")
    assert rise_f > 1.4 * rise0
    # a wheel 10% larger (smaller) than the controller believes drives 10% faster (slower)
    for scale in (1.1, 0.9):
        _, v_w = _start_up(f"wheel_radius={scale}")
        assert v_w == pytest.approx(scale * V_MAX, rel=0.01)


def test_mover_speed_scales_the_movers_glide() -> None:
    maze = paper_maze("dynamic")
    fast = Simulator(maze, 1, seed=0, perturb="mover_speed=2")
    slow = Simulator(maze, 1, seed=0)
    ph = np.zeros(5)
    fast.reset(phases=ph, perturb_seed=0)
    slow.reset(phases=ph)
    for _ in range(10):
        f = fast.step(np.array([[0.0, -1.0]]))
    for _ in range(20):
        s = slow.step(np.array([[0.0, -1.0]]))
    np.testing.assert_allclose(f.movers, s.movers, atol=1e-12)


def test_another_timestep_builds_the_model_with_it() -> None:
    sim = Simulator(arena(), 1, seed=0, perturb="timestep=0.005")
    assert sim.model.opt.timestep == 0.005 and sim.substeps == 20
    sim.reset(perturb_seed=0)
    for _ in range(30):
        s = sim.step(AHEAD)
    assert s.speed[0] == pytest.approx(V_MAX, rel=5e-3)


def test_kinematic_motion_refuses_physics_perturbations() -> None:
    with pytest.raises(ValueError, match="need motion='physics'"):
        Simulator(arena(), 1, motion="kinematic", perturb="friction=0.5")
    Simulator(arena(), 1, motion="kinematic", perturb="flip=0.1")  # sensors are fine


# ---------------------------------------------------------------- reproducible, split-free


def test_an_agent_episode_does_not_depend_on_who_shares_its_simulator() -> None:
    """Evolution's workers split a population: a genome's perturbed episode must not change."""
    maze = paper_maze("smaze")
    spec = "default,delay=1:2"
    pols = [wall_follower() for _ in range(4)]
    whole = evaluate(maze, pols, "cells", np.zeros(0), perturb=spec, perturb_seed=11)
    a = evaluate(maze, pols[:1], "cells", np.zeros(0), perturb=spec, perturb_seed=11)
    b = evaluate(maze, pols[1:], "cells", np.zeros(0), perturb=spec, perturb_seed=11)
    assert whole.fitness.tolist() == [*a.fitness.tolist(), *b.fitness.tolist()]
    other = evaluate(maze, pols[:1], "cells", np.zeros(0), perturb=spec, perturb_seed=12)
    assert other.fitness[0] != a.fitness[0]


def test_env_and_vector_env_draw_the_same_perturbed_episodes() -> None:
    from neatnc_mj.envs.batch import RobotBatch
    from neatnc_mj.envs.maze_env import MazeEnv

    spec = "default,delay=0:2"
    env = MazeEnv("dynamic", observation="cells", perturb=spec)
    batch = RobotBatch("dynamic", 2, "cells", perturb=spec)
    for i in range(2):
        batch.seed(i, 40 + i)
    batch.reset(np.arange(2))
    acts = np.random.default_rng(0).uniform(-1, 1, (40, 2, 2)).astype(np.float32)
    for t in range(40):
        batch.step(acts[t])
    for i in range(2):
        env.reset(seed=40 + i)
        for t in range(40):
            obs, *_ = env.step(acts[t, i])
        np.testing.assert_array_equal(env.state.pose[0], batch.state.pose[i])
        np.testing.assert_array_equal(obs, batch.obs()[i])


def test_perturbed_env_passes_check_env() -> None:
    from gymnasium.utils.env_checker import check_env

    from neatnc_mj.envs.maze_env import MazeEnv

    check_env(MazeEnv("smaze", observation="cells", perturb="default"), skip_render_check=True)


def test_reset_seed_is_what_the_env_draws() -> None:
    from neatnc_mj.envs.maze_env import MazeEnv

    env = MazeEnv("dynamic", observation="cells", perturb="flip=0.2")
    sim = Simulator(paper_maze("dynamic"), 1, perturb="flip=0.2", observe=("cells",))
    from neatnc_mj.world.maze import reset_phases

    o, _ = env.reset(seed=5)
    s = sim.reset(phases=reset_phases(sim.maze, 5), perturb_seed=reset_seed(5, 5))
    np.testing.assert_array_equal(o, s.cells[0].astype(np.float32))


# ---------------------------------------------------------------- evolution and the CLI


def _neatnc(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "neatnc_mj", *args], cwd=cwd, capture_output=True, text=True
    )


@pytest.mark.slow  # over 10 s; CI runs the slow tests too (.ci/run)
def test_evolve_under_perturbation_replays_and_at_nominal_is_the_nominal_run(
    tmp_path: Path,
) -> None:
    from neatnc_mj.algos.neat.evolve import evolve
    from neatnc_mj.algos.neat.replay import replay
    from neatnc_mj.algos.neat.spec import RunSpec

    base = RunSpec("smaze", generations=2, pop=8, seed=3)
    nominal = evolve(base, tmp_path / "n", workers=1)
    zero = evolve(RunSpec(**{**base.__dict__, "perturb": "flip=0"}), tmp_path / "z", workers=1)
    assert zero["best_fitness"] == nominal["best_fitness"]
    assert zero["agent_steps"] == nominal["agent_steps"]
    assert "perturb" not in json.loads((tmp_path / "n" / "run.json").read_text())["spec"]
    spec = RunSpec(**{**base.__dict__, "perturb": "default"})
    r1 = evolve(spec, tmp_path / "p1", workers=1)
    r2 = evolve(spec, tmp_path / "p2", workers=2)  # the population split over two workers
    assert r1["best_fitness"] == r2["best_fitness"] and r1["agent_steps"] == r2["agent_steps"]
    assert r1["perturb"] == parse_perturb("default").spec
    stats1 = json.loads((tmp_path / "p1" / "stats.json").read_text())
    assert all(isinstance(s["perturb_seeds"][0], int) for s in stats1)
    rep = replay(tmp_path / "p1")
    assert rep["reproduces"], rep


def test_robustness_command_writes_curves_and_resumes(tmp_path: Path, capsys, monkeypatch) -> None:
    from neatnc_mj.cli.main import main
    from neatnc_mj.studies import robustness

    out, png = str(tmp_path / "r.json"), str(tmp_path / "r.png")
    args = ["robustness", "--algo", "wall-follower", "--mazes", "smaze", "--perturb", "flip",
            "--levels", "0,0.3", "--episodes", "1", "--workers", "1", "--quiet"]  # fmt: skip
    assert main([*args, "--out", out, "--png", png]) == 0
    rec = json.loads(Path(out).read_text())
    assert [c["level"] for c in rec["curves"]] == [0.0, 0.3]
    assert rec["curves"][0]["successes"] == 1  # the wall follower at nominal in this maze
    assert rec["curves"][1]["successes"] == 0  # blind to a third of its cells
    assert Path(png).stat().st_size > 1000

    def rerun(_: object) -> None:
        raise AssertionError("a point the record holds was run again")

    monkeypatch.setattr(robustness, "_point", rerun)
    assert main([*args, "--out", out]) == 0  # everything there: nothing re-run, the same record
    assert json.loads(Path(out).read_text()) == rec
    capsys.readouterr()
    assert main([*args[:-3], "--episodes", "3", "--quiet", "--out", out]) == 2
    assert "another question" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["evolve", "--maze", "smaze", "--perturb", "flip=3", "--out", "x"], "flip=3"),
        (
            [
                "evaluate",
                "--algo",
                "bug2",
                "--mazes",
                "smaze",
                "--perturb",
                "nope=1",
                "--out",
                "x.json",
            ],
            "unknown perturbation",
        ),  # fmt: skip
        (
            [
                "robustness",
                "--algo",
                "bug2",
                "--mazes",
                "smaze",
                "--perturb",
                "timestep",
                "--levels",
                "0.005",
                "--out",
                "x.json",
            ],
            "unknown perturbation kind",
        ),  # fmt: skip
        (
            [
                "robustness",
                "--algo",
                "bug2",
                "--perturb",
                "flip",
                "--levels",
                "0",
                "--out",
                "x.json",
            ],
            "--algo needs --mazes",
        ),  # fmt: skip
        (["train-ppo", "--perturb", "delay=-1", "--out", "x"], "delay=-1"),
    ],
)
def test_cli_refuses_bad_perturbations_in_one_line(tmp_path: Path, args, says: str) -> None:
    r = _neatnc(*args, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert says in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "x").exists() and not (tmp_path / "x.json").exists()


@pytest.fixture(scope="module")
def perturbed_run(tmp_path_factory) -> Path:
    from neatnc_mj.algos.neat.evolve import evolve
    from neatnc_mj.algos.neat.spec import RunSpec

    out = tmp_path_factory.mktemp("pr") / "run"
    evolve(RunSpec("smaze", generations=1, pop=6, seed=1, perturb="flip=0.05"), out, workers=1)
    return out


@pytest.mark.parametrize(
    ("file", "change", "says"),
    [
        ("run.json", lambda d: d["spec"].update(perturb="flip=9"), "not a perturbation spec"),
        ("run.json", lambda d: d["spec"].update(perturb=["x"]), "not a perturbation spec"),
        ("stats.json", lambda d: d[0].update(perturb_seeds=["0"]), "perturbation seeds"),
        ("stats.json", lambda d: d[0].update(perturb_seeds=[-1]), "perturbation seeds"),
        ("stats.json", lambda d: d[0].pop("perturb_seeds"), "perturbation seeds"),
    ],
)
def test_a_hostile_perturbation_in_a_run_folder_is_refused_in_one_line(
    perturbed_run: Path, tmp_path: Path, capsys, file: str, change, says: str
) -> None:
    import shutil

    from neatnc_mj.cli.main import main

    run = tmp_path / "run"
    shutil.copytree(perturbed_run, run)
    data = json.loads((run / file).read_text())
    change(data)
    (run / file).write_text(json.dumps(data))
    for cmd in (["replay", str(run)], ["render", str(run), "--png", str(tmp_path / "m.png")]):
        assert main(cmd) == 2
        err = capsys.readouterr().err
        assert says in err and "Traceback" not in err, err
    assert not (tmp_path / "m.png").exists()


def test_a_run_trained_under_perturbation_has_its_own_curve(perturbed_run: Path) -> None:
    from neatnc_mj.studies.robustness import curves, targets

    (t,) = targets([str(perturbed_run)], [], [])
    assert t.label == "neat-nc (randomised)" and t.trained == "flip=0.05"
    rows = [
        {"algo": "neat-nc", "maze": "smaze", "level": 0.0, "successes": 3, "episodes": 4},
        {"algo": "neat-nc", "maze": "smaze", "level": 0.0, "successes": 1, "episodes": 4},
        {"algo": t.label, "maze": "smaze", "level": 0.0, "successes": 0, "episodes": 4},
    ]
    got = {c["algo"]: c for c in curves(rows)}
    assert got["neat-nc"]["successes"] == 4 and got["neat-nc"]["episodes"] == 8
    assert got["neat-nc"]["controllers"] == 2
    lo, hi = got["neat-nc"]["ci95"]  # Clopper-Pearson of 4/8, as scipy gives it
    assert lo == pytest.approx(0.157, abs=1e-3) and hi == pytest.approx(0.843, abs=1e-3)
    assert got[t.label]["successes"] == 0


def test_several_episodes_per_generation_average_and_replay(tmp_path: Path) -> None:
    from neatnc_mj.algos.neat.evolve import evolve
    from neatnc_mj.algos.neat.replay import replay
    from neatnc_mj.algos.neat.spec import RunSpec
    from neatnc_mj.studies.robustness import targets

    spec = RunSpec("smaze", generations=1, pop=6, seed=2, perturb="flip=0.05",
                   episodes_per_generation=2)  # fmt: skip
    r = evolve(spec, tmp_path / "k2", workers=2)
    st = json.loads((tmp_path / "k2" / "stats.json").read_text())[0]
    assert st["mazes"] == ["smaze", "smaze"] and len(set(st["perturb_seeds"])) == 2
    per = [m["fitness"] for m in st["per_maze"]]
    assert st["best_fitness"] == pytest.approx(np.mean(per))
    assert replay(tmp_path / "k2")["reproduces"]
    (t,) = targets([str(tmp_path / "k2")], [], [])
    assert t.maze == "smaze" and t.label == "neat-nc (randomised, 2 ep/gen)"
    assert r["best_fitness"] == st["best_fitness"]


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["--maze", "smaze", "--episodes-per-generation", "0"], "at least 1"),
        (["--train-mazes", "random:3@40", "--episodes-per-generation", "2"], "for one maze"),
    ],
)
def test_episodes_per_generation_refuses_what_it_cannot_do(
    tmp_path: Path, capsys, args, says: str
) -> None:
    from neatnc_mj.cli.main import main

    assert main(["evolve", *args, "--out", str(tmp_path / "x"), "--quiet"]) == 2
    assert says in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


@pytest.mark.slow  # over 10 s; CI runs the slow tests too (.ci/run)
def test_ppo_trains_under_perturbation_and_records_it(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    from neatnc_mj.algos.ppo.spec import PPOSpec, make_env
    from neatnc_mj.algos.ppo.train import train_ppo

    spec = PPOSpec("dynamic", steps=256, seed=0, n_steps=128, batch_size=64, envs=2,
                   perturb="delay=1,friction=0.5:1.5")  # fmt: skip
    r = train_ppo(spec, tmp_path / "p")
    assert r["perturb"] == "delay=1,friction=0.5:1.5"
    stored = json.loads((tmp_path / "p" / "run.json").read_text())["spec"]
    assert stored["perturb"] == r["perturb"]
    env = make_env(paper_maze("dynamic"), "radar", 0, sensing=spec.sensing)
    assert env.unwrapped.sim.perturb.spec == r["perturb"]
