"""``neatnc benchmark``: the suite's families are held out from every committed training set, the
step limit follows its rule, collisions say what they hit, an algorithm's row is what
``evaluate`` gives for the same mazes, and bad requests get one line."""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

import numpy as np
import pytest

from neatnc_mj.algos import controller_info
from neatnc_mj.cli.main import main
from neatnc_mj.studies import benchmark as bench
from neatnc_mj.studies.evaluate import evaluate_run
from neatnc_mj.task import contact
from neatnc_mj.task.episode import evaluate
from neatnc_mj.task.limits import PAPER_STEPS, step_limit, steps_for
from neatnc_mj.world.maze import Maze, MazeError, Mover, Wall, paper_maze, reset_phases
from neatnc_mj.world.mazegen import Knobs, generate, is_generated, maze_set, reachable, set_names
from neatnc_mj.world.mazeimport import import_text

ROOT = Path(__file__).resolve().parent.parent
SPEC_KEYS = ("maze", "train_mazes", "curriculum_mazes", "validation_mazes")


def committed_training_seeds() -> dict[str, set[int]]:
    """The generated seeds of every maze set named in the committed runs' ``run.json``."""
    out: dict[str, set[int]] = {}
    for f in ROOT.glob("docs/**/run.json"):
        spec = json.loads(f.read_text())["spec"]
        for key in SPEC_KEYS:
            v = spec.get(key)
            if isinstance(v, str):
                for name in set_names(v):
                    if is_generated(name):
                        seed = int(name.split(":")[0].partition("@")[2])
                        out.setdefault(v, set()).add(seed)
    return out


def test_the_families_are_held_out_from_every_committed_training_set() -> None:
    sets = committed_training_seeds()
    assert "random:30@0:movers=1" in sets  # the generalization study's runs are read
    used = set().union(*sets.values())
    full = bench.get_suite("full")
    reserved = bench.reserved()
    seen: set[int] = set()
    for fam in full.families:
        seeds = set(fam.seeds(full.count))
        assert len(seeds) == full.count, fam.name
        assert seeds <= set(reserved), fam.name
        assert not seeds & seen, f"{fam.name} shares seeds with another family"
        seen |= seeds
    assert not used & set(reserved), "a committed run trained in the benchmark's seeds"
    quick = bench.get_suite("quick")
    assert quick.count == 3 and [f.name for f in quick.families] == [f.name for f in full.families]


def test_every_family_builds_its_mazes_and_the_robot_can_drive_them() -> None:
    names = [f.name for f in bench.get_suite("full").families]
    assert names[:6] == ["default", "3x3", "2x3", "5x4", "6x4", "6x5"]
    for fam in bench.get_suite("quick").families:
        mazes = fam.mazes(3)
        assert len(mazes) == 3 and all(reachable(m) for m in mazes), fam.name
    lab = next(f for f in bench.get_suite("full").families if f.name == "labmaze")
    assert len(lab.mazes(100)) == 100  # the committed file holds the full family


# ---------------------------------------------------------------- the generator's new knob


def test_the_corridor_knob_leaves_every_other_maze_bit_identical() -> None:
    h = hashlib.sha256()
    for spec in (
        "random:20@0",
        "random:20@0:movers=1",
        "random:10@1000:movers=3:loops=0.3",
        "random:10@50:cols=5:rows=4:movers=2:mover_speed=0.5",
        "random:10@7:cols=2:rows=3:on_route=1:movers=1",
        "random:5@9:cols=6:rows=4",
    ):
        for m in maze_set(spec):
            h.update(json.dumps(m.to_dict(), sort_keys=True).encode())
    # the digest of these mazes before the knob existed (commit f0e8653)
    assert h.hexdigest() == "f2f2345dc20f739c9585e50b8bb82868c240720d97766df00cad6894cfb12601"


def test_narrow_corridors_are_as_wide_as_asked() -> None:
    m = generate(107000, Knobs(corridor=0.5))
    assert m.name == "random@107000:corridor=0.5"
    assert m.size == pytest.approx((4 * 0.7 + 0.4, 3 * 0.7 + 0.4))
    inner = list(m.walls[4:])
    xs = sorted({round(w.x0, 6) for w in inner if w.x1 - w.x0 == pytest.approx(0.2)})
    assert all(round((x - 0.1) / 0.7, 6) == round((x - 0.1) / 0.7) for x in xs)  # on the grid
    assert reachable(m)
    for bad, why in (
        ("corridor=0.3", "at least|>= 0.4"),
        ("corridor=0.5:movers=1", "no room to glide"),
        ("cols=31:corridor=1", "at most 30"),
    ):
        with pytest.raises(MazeError, match=why):
            maze_set(f"random@1:{bad}")
    with pytest.raises(MazeError, match="corridor=W"):  # 6 x 5 needs it
        maze_set("random@1:cols=6:rows=5")


def test_thin_walls_put_walls_on_the_even_lines() -> None:
    text = "*****\n*P G*\n*****"
    m = import_text(text, "tiny", thin=True)
    c = (8.0 - 3 * 0.2) / 2  # two odd columns fill the 8 m arena
    assert m.size == pytest.approx((3 * 0.2 + 2 * c, 2 * 0.2 + c))
    assert m.start[:2] == pytest.approx((0.2 + c / 2, 0.2 + c / 2))
    assert m.goal == pytest.approx((0.2 + c + 0.2 + c / 2, 0.2 + c / 2))
    assert sorted(round(w.x1 - w.x0, 6) for w in m.walls)[:2] == [0.2, 0.2]
    with pytest.raises(MazeError, match="odd number"):
        import_text("****\n*PG*\n****", "even", thin=True)


def test_maze_import_takes_thin_walls_and_generate_a_corridor(tmp_path: Path) -> None:
    src = tmp_path / "lab.txt"
    first = (ROOT / "neatnc_mj/studies/suites/labmaze-rooms.txt").read_text().split("# ")[1]
    src.write_text(first.partition("\n")[2])  # the suite's first maze, without its name line
    out = tmp_path / "lab.json"
    assert main(["maze", "import", str(src), "--thin-walls", "--out", str(out)]) == 0
    m = json.loads(out.read_text())
    assert m["size"] == pytest.approx([8 * 0.2 + 7 * 1.0, 6 * 0.2 + 5 * 1.0])
    gen = tmp_path / "n.json"
    assert main(["maze", "generate", "--seed", "3", "--corridor", "0.5", "--out", str(gen)]) == 0
    assert json.loads(gen.read_text())["name"] == "random@3:corridor=0.5"


# ---------------------------------------------------------------- the step limit


def test_the_step_limit_by_hand() -> None:
    # 0.55 x 0.30 m/s x 0.1 s = 1.65 cm a step
    assert steps_for(33.0) == 2000
    assert steps_for(20.0) == 1213  # 1212.12...
    assert steps_for(16.5) == PAPER_STEPS and steps_for(3.0) == PAPER_STEPS
    for name in ("smaze", "dynamic", "zigzag"):
        assert step_limit(paper_maze(name)) == PAPER_STEPS
    long = corridor_maze(40.0)
    assert step_limit(long) == 2304  # a straight 38 m route: 38 / 0.0165 = 2303.03


def corridor_maze(length: float) -> Maze:
    t = 0.2
    walls = (
        Wall(0.0, 0.0, length, t),
        Wall(0.0, 2.0 - t, length, 2.0),
        Wall(0.0, t, t, 2.0 - t),
        Wall(length - t, t, length, 2.0 - t),
    )
    return Maze(
        name="long",
        size=(length, 2.0),
        walls=walls,
        start=(1.0, 1.0, 0.0),
        goal=(length - 1.0, 1.0),
        goal_radius=0.2,
        see_zone=(length - 1.5, 0.5, length - 0.5, 1.5),
    )


class Still:
    """A policy that stands still (linear command 0)."""

    def activate(self, obs: object) -> list[float]:
        return [0.0, -1.0]


def test_an_episode_lasts_its_mazes_step_limit() -> None:
    res = evaluate(corridor_maze(40.0), [Still()], "radar", None, motion="kinematic")
    assert int(res.steps[0]) == 2304 and not res.arrived[0] and not res.collided[0]
    res = evaluate(paper_maze("smaze"), [Still()], "radar", None, motion="kinematic")
    assert int(res.steps[0]) == PAPER_STEPS


# ---------------------------------------------------------------- what a collision hit


def test_the_gaps_name_what_was_touched() -> None:
    m = Maze(
        name="box",
        size=(4.0, 4.0),
        walls=(Wall(0.0, 0.0, 4.0, 0.2),),
        start=(2.0, 2.0, 0.0),
        goal=(3.0, 3.0),
        goal_radius=0.2,
        see_zone=(2.5, 2.5, 3.5, 3.5),
        movers=(Mover(1.0, 2.0, 0.15, 0.0, 0.0, 0.0),),
    )
    at_wall, at_mover = np.array([2.0, 0.3]), np.array([1.25, 2.0])
    movers = np.array([[1.0, 2.0]])
    assert contact.wall_gap(m, at_wall) == pytest.approx(0.0)
    assert contact.mover_gap(m, at_mover, movers) == pytest.approx(0.0)
    assert contact.hit_kind(m, at_wall, movers) == contact.WALL
    assert contact.hit_kind(m, at_mover, movers) == contact.MOVER


class Turning:
    def __init__(self, w: float) -> None:
        self.w = w

    def activate(self, obs: object) -> list[float]:
        return [self.w, 1.0]


def test_episodes_say_whether_they_hit_a_wall_or_a_mover() -> None:
    wall = generate(100000, Knobs(movers=3))
    ep = evaluate(wall, [Turning(-0.2)], "radar", reset_phases(wall, 0)).summary(0)
    assert ep["collided"] and ep["collision"] == "wall"
    mover = generate(100001, Knobs(movers=3))
    ep = evaluate(mover, [Turning(-0.1)], "radar", reset_phases(mover, 0)).summary(0)
    assert ep["collided"] and ep["collision"] == "mover"


# ---------------------------------------------------------------- rows and records


def test_an_algorithms_row_is_what_evaluate_gives(tmp_path: Path) -> None:
    suite = bench.get_suite("quick")
    fams = suite.select(["default", "2x3"])
    ctrls = bench.controllers([], ["wall-follower"])
    rec = bench.run_benchmark(ctrls, fams, suite.count)
    c = rec["controllers"][0]
    for fam in fams:
        ev = evaluate_run(controller_info("wall-follower"), fam.mazes(3), 1, 0)
        row = c["rows"][fam.name]
        assert (row["successes"], row["episodes"]) == (
            ev["overall"]["successes"],
            ev["overall"]["episodes"],
        )
        assert c["evaluations"][fam.name] == [bench.compact(ev)]
        eps = [e for m in ev["per_maze"] for e in m["runs"]]
        assert row["timeouts"] + row["wall_hits"] + row["mover_hits"] + row["successes"] == 3
        assert row["timeouts"] == sum(not e["success"] and not e["collided"] for e in eps)
        assert row["interval"] == "Wilson, episodes pooled"
        assert row["ci95"][0] <= row["success_rate"] <= row["ci95"][1]


def test_rows_over_runs_take_the_run_as_the_unit() -> None:
    def rec(wins: list[bool]) -> dict:
        runs = [{"success": w, "collided": not w, "collision": "wall", "steps": 10} for w in wins]
        rate = sum(wins) / len(wins)
        return {"overall": {"success_rate": rate}, "per_maze": [{"runs": runs}]}

    row = bench.family_row([rec([True, False]), rec([True, True]), rec([False, False])])
    assert (row["successes"], row["episodes"], row["wall_hits"]) == (3, 6, 3)
    assert row["per_run"] == [0.5, 1.0, 0.0] and row["interval"] == "bootstrap over 3 runs"
    assert 0.0 <= row["ci95"][0] < 0.5 < row["ci95"][1] <= 1.0


def test_the_command_writes_the_record_table_and_plot_and_resumes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "b" / "wf.json"
    argv = ["benchmark", "--algo", "wall-follower", "--suite", "quick", "--families", "2x3"]
    argv += ["--mazes", "random:2@7:cols=2:rows=2", "--out", str(out), "--quiet"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    line = next(x for x in text.splitlines() if x.startswith("2x3"))
    assert re.search(r"success \d+/3 = \d+% \(95% CI \d+%-\d+%, Wilson, episodes pooled\) in 3 "
                     r"held-out mazes x 1 mover draws; time-outs \d+, collisions: walls \d+, "
                     r"movers \d+", line)  # fmt: skip
    assert any(x.startswith("user") for x in text.splitlines())
    rec = json.loads(out.read_text())
    assert [f["name"] for f in rec["families"]] == ["2x3", "user"]
    assert rec["families"][1]["spec"] == "random:2@7:cols=2:rows=2"
    md = out.with_suffix(".md").read_text()
    assert "| 2x3 |" in md and "| user |" in md
    assert out.with_suffix(".png").read_bytes()[:4] == b"\x89PNG"
    assert not list(out.parent.glob(".*partial"))  # the cache goes once the record is written
    # an earlier record's columns join the table
    both = tmp_path / "both.json"
    argv2 = ["benchmark", "--algo", "bug2", "--suite", "quick", "--families", "2x3"]
    assert main([*argv2, "--with", str(out), "--out", str(both), "--quiet"]) == 0
    assert [c["label"] for c in json.loads(both.read_text())["controllers"]] == [
        "bug2",
        "wall-follower",
    ]
    # interrupted in the second family, the same request goes on from it
    calls: list[str] = []
    cache = bench.Cache.beside(tmp_path / "r.json")
    fams = bench.get_suite("quick").select(["2x3", "3x3"])
    ctrls = bench.controllers([], ["wall-follower"])

    def stop(name: str) -> None:
        calls.append(name)
        if name.endswith("2x3"):  # the second (the suite orders them)
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        bench.run_benchmark(ctrls, fams, 3, on_family=stop, cache=cache)
    assert len(cache.done) == 1 and (tmp_path / ".r.json.partial").is_file()
    import neatnc_mj.studies.evaluate as ev

    ran: list[int] = []
    original = ev.evaluate_run
    monkeypatch.setattr(ev, "evaluate_run", lambda *a, **k: ran.append(1) or original(*a, **k))
    again = bench.run_benchmark(ctrls, fams, 3, cache=bench.Cache.beside(tmp_path / "r.json"))
    assert len(ran) == 1 and set(again["controllers"][0]["rows"]) == {"2x3", "3x3"}


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["--algo", "wall-follower", "--suite", "huge"], "unknown suite 'huge': choose one of"),
        (["--algo", "wall-follower", "--families", "tiny"], "unknown family 'tiny'"),
        (["--algo", "teleport"], "unknown classical controller 'teleport'"),
        (["no/such/run"], "run folder no/such/run does not exist"),
        (["--algo", "bug2", "--mazes", "random:0@1"], "bad part 'random:0@1'"),
        (["--algo", "bug2", "--mazes", "random@1:cols=9"], "corridors of"),
        (["--algo", "bug2", "--phases", "0"], "--phases must be at least 1"),
        (["--with", "missing.json"], "missing.json: no such benchmark record"),
        ([], "give run folders, --algo NAME"),
    ],
)
def test_bad_requests_get_one_line(
    argv: list[str], says: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "x.json"
    assert main(["benchmark", *argv, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("neatnc benchmark: error: ") and says in err and "\n" not in err
    assert not out.exists()


def test_runs_of_two_algorithms_are_refused(tmp_path: Path) -> None:
    runs = ROOT / "docs" / "experiment" / "results" / "runs"
    a, b = runs / "neat-nc-smaze-s0", runs / "neat-smaze-s0"
    if not (a.is_dir() and b.is_dir()):
        pytest.skip("the committed experiment runs are not in this checkout")
    with pytest.raises(bench.BenchmarkError, match="runs of one recipe"):
        bench.controllers([str(a), str(b)], [])
