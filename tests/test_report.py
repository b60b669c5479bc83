"""The report of a hand-made results folder: our means beside the paper's, the tests' p-values,
valid figures and links; a one-run folder works; an empty one is refused by name."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from neatnc_mj.studies import stats as st
from neatnc_mj.studies.report import PAPER_P, PAPER_TABLE, ReportError, format_p, write_report
from neatnc_mj.viz.plots import best_fitness_curves, ppo_return_curves

ALGOS = ("neat-nc", "neat", "ppo")
MAZES = ("smaze", "dynamic")
# Chosen numbers, four seeds per (maze, algo).
FIT = {
    ("smaze", "neat-nc"): [9000, 9100, 9200, 9300],  # mean 9150, sd 129.10
    ("smaze", "neat"): [6000, 6500, 5000, 5500],  # mean 5750
    ("smaze", "ppo"): [3000, 7000, 1000, 2000],  # mean 3250
    ("dynamic", "neat-nc"): [10000, 10500, 11000, 12000],  # mean 10875
    ("dynamic", "neat"): [4000, 4500, 5000, 6000],  # mean 4875
    ("dynamic", "ppo"): [1000, 1500, 2500, 3000],  # mean 2000
}
PATH = {
    ("smaze", "neat-nc"): [1800, 1900, 2000, 2100],  # successful runs' mean 1900
    ("smaze", "neat"): [2000, 2100, 2200, 2300],
    ("smaze", "ppo"): [1500, 2500, 2600, 2700],
    ("dynamic", "neat-nc"): [800, 820, 840, 860],  # mean 830
    ("dynamic", "neat"): [700, 760, 780, 800],
    ("dynamic", "ppo"): [1400, 1450, 1300, 1350],
}
SUCCESS = {
    ("smaze", "neat-nc"): [True, True, True, False],  # 75%
    ("smaze", "neat"): [True, False, True, False],
    ("smaze", "ppo"): [False, False, True, False],
    ("dynamic", "neat-nc"): [True, True, True, True],  # 100%
    ("dynamic", "neat"): [True, False, False, False],
    ("dynamic", "ppo"): [False, False, False, False],
}
WALL = {"neat-nc": 100.0, "neat": 200.0, "ppo": 1000.0}  # plus the seed
TOTAL_WALL = 2 * (4 * 100 + 6 + 4 * 200 + 6 + 4 * 1000 + 6)  # 10436 s


def _write(path: Path, obj: object) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(obj))


def make_root(root: Path, algos=ALGOS, mazes=MAZES, seeds=range(4)) -> Path:
    """A results folder as ``neatnc experiment`` leaves it, with the numbers above."""
    _write(root / "experiment.json", {"budget": {"neat-nc": {"generations": 10, "pop": 50}}})
    for maze in mazes:
        for algo in algos:
            for s in seeds:
                key = f"{algo}-{maze}-s{s}"
                row = {
                    "key": key,
                    "algo": algo,
                    "maze": maze,
                    "seed": s,
                    "fitness": float(FIT[maze, algo][s]),
                    "path_length": float(PATH[maze, algo][s]),
                    "success": SUCCESS[maze, algo][s],
                    # the paper's convention: seed 2's final generation lost the goal
                    "final_best_success": SUCCESS[maze, algo][s] and s != 2,
                    "wall_time_s": WALL[algo] + s,
                    "generations": None if algo == "ppo" else 10,
                    "agent_steps": 1000,
                    "run": f"runs/{key}",
                }
                _write(root / "rows" / f"{key}.json", row)
                if algo == "ppo":
                    episodes = [[t, t / 100.0 + s, False] for t in range(1000, 20000, 1500)]
                    ck = {"timesteps": 20000, "wall_time_s": 1.0, "episodes": episodes}
                    _write(root / "runs" / key / "checkpoint.json", ck)
                else:
                    n_gen = 3 + s  # runs of different lengths: early stops
                    stats = [
                        {"generation": g, "best_fitness": 1000.0 * (g + 1), "mean_fitness": 1.0}
                        for g in range(n_gen)
                    ]
                    _write(root / "runs" / key / "stats.json", stats)
    return root


def _line(md: str, start: str) -> str:
    lines = [ln for ln in md.splitlines() if ln.startswith(start)]
    assert len(lines) == 1, (start, lines)
    return lines[0]


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def _images(md: str) -> list[str]:
    return re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)


def test_full_report(tmp_path: Path) -> None:
    root = make_root(tmp_path / "results")
    (root / "runs/neat-nc-smaze-s2/best.mp4").write_bytes(b"fake video")
    out = write_report(root)
    assert out == root / "report.md"
    md = out.read_text()

    # header: runs per cell, budget, total wall time, the command
    assert _line(md, "| NEAT-NC |") == "| NEAT-NC | 4 | 4 |"
    assert "- NEAT-NC: generations 10, pop 50" in md
    assert f"{TOTAL_WALL} s" in md
    assert f"neatnc report {root}" in md

    # Table 3: our means (by hand) beside the paper's
    assert _cells(_line(md, "| 1 (smaze) | NEAT-NC |"))[2:] == [
        "4",
        "9150.00 / 9208.49",
        "129.10; 9150.00 [9075.00, 9225.00]",
        "1900.00 / 1900.63 (k 3)",  # the paths of the 3 runs that reached the goal
        "101.50 / 176.20",
        "75.00% / 93.33%",
        "50%",
    ]
    dyn = _line(md, "| 2 (dynamic) | NEAT-NC |")
    assert "10875.00 / 10577.67" in dyn and "830.00 / 832.66" in dyn and "100.00% / 100%" in dyn
    assert "2000.00 / 1781.44" in _line(md, "| 2 (dynamic) | PPO |")
    assert "5750.00 / 5999.04" in _line(md, "| 1 (smaze) | NEAT |")
    for (maze, algo), paper in PAPER_TABLE.items():
        if maze in MAZES:  # every paper figure of these mazes, on its algorithm's line
            label = {"smaze": "1 (smaze)", "dynamic": "2 (dynamic)"}[maze]
            line = _line(md, f"| {label} | {algo.upper()} |")
            for x in (paper.fitness, paper.path, paper.time):
                assert f" / {x:.2f}" in line
            assert f" / {paper.success:g}%" in line

    # the tests: ours equal the stats functions', formatted, beside the paper's
    for maze, label in (("smaze", "1 (smaze)"), ("dynamic", "2 (dynamic)")):
        fit = st.kruskal_p({a: FIT[maze, a] for a in ALGOS})
        path = st.kruskal_p(
            {
                a: [p for p, ok in zip(PATH[maze, a], SUCCESS[maze, a], strict=True) if ok]
                for a in ALGOS
            }
        )
        succ = st.chi_square_p({a: SUCCESS[maze, a] for a in ALGOS})
        assert all(math.isfinite(p) for p in (fit, path, succ))
        row = _line(md, f"| {label} | NEAT-NC 4, NEAT 4, PPO 4 |")
        paper = PAPER_P[maze]
        assert f"{format_p(fit)} / {format_p(paper[0])}" in row
        assert f"{format_p(path)} / {format_p(paper[1])}" in row
        assert f"{format_p(succ)} / {format_p(paper[2])}" in row
    assert "4.07e-11" in md and "0.042" not in md  # zigzag is not in this folder
    d = st.dunn({a: FIT["smaze", a] for a in ALGOS})
    dunn_rows = [ln for ln in md.splitlines() if ln.startswith("| **NEAT-NC** | — |")]
    assert len(dunn_rows) == 4  # fitness and path, two mazes
    dunn_row = dunn_rows[0]  # the first table: smaze fitness
    assert _cells(dunn_row)[2:] == [format_p(d.loc["neat-nc", a]) for a in ("neat", "ppo")]

    # figures: every embedded image is a real PNG in figures/ beside the report
    images = _images(md)
    assert sorted(images) == sorted(
        f"figures/{n}.png"
        for m in MAZES
        for n in (f"cd-{m}-fitness", f"cd-{m}-path", f"convergence-{m}")
    )
    for rel in images:
        data = (out.parent / rel).read_bytes()
        assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 5000, rel
    assert not [p for p in (root / "figures").iterdir() if ".tmp" in p.name]

    # the video link, relative to the report
    links = re.findall(r"\[[^\]]*\]\(([^)]+\.mp4)\)", md)
    assert links == ["runs/neat-nc-smaze-s2/best.mp4"]
    assert (out.parent / links[0]).read_bytes() == b"fake video"


def test_report_elsewhere_links_back(tmp_path: Path) -> None:
    root = make_root(tmp_path / "results", algos=("neat-nc", "neat"), mazes=("smaze",))
    (root / "runs/neat-smaze-s1/best.mp4").write_bytes(b"v")
    (root / "experiment.json").unlink()  # tolerated
    out = write_report(root, tmp_path / "docs" / "r.md")
    md = out.read_text()
    assert (tmp_path / "docs/figures/cd-smaze-fitness.png").is_file()
    assert not (root / "figures").exists()
    (link,) = re.findall(r"\]\(([^)]+\.mp4)\)", md)
    assert (out.parent / link).resolve() == (root / "runs/neat-smaze-s1/best.mp4").resolve()
    assert "not recorded" in md
    assert "only NEAT-NC, NEAT ran" in md  # two algorithms: the tests compare only those


def test_sweep_time_and_runs_without_records(tmp_path: Path) -> None:
    root = make_root(tmp_path / "results", algos=("neat-nc", "ppo"), mazes=("smaze",))
    exp = json.loads((root / "experiment.json").read_text())
    exp["sweeps"] = [
        {"wall_s": 3000.0, "finished": 5, "jobs": 2, "interrupted": True},
        {"wall_s": 600.5, "finished": 1, "jobs": 2, "interrupted": False},
    ]
    _write(root / "experiment.json", exp)
    (root / "runs/neat-nc-smaze-s3/stats.json").unlink()  # a run that kept only its row
    (root / "runs/ppo-smaze-s0/checkpoint.json").unlink()
    md = write_report(root).read_text()
    assert (
        "Sweep wall-clock time (`sweeps` in experiment.json): 3600 s (1.00 h) in 2 sweep(s) "
        "that finished 6 run(s), 2 at a time. The other 2 run(s) were run by sweeps that did "
        "not log time." in md
    )
    assert "rows): NEAT-NC 3 of 4, PPO 3 of 4." in md
    assert "figures/convergence-smaze.png" in _images(md)


def test_single_algo_single_maze(tmp_path: Path) -> None:
    root = make_root(tmp_path / "one", algos=("neat-nc",), mazes=("dynamic",), seeds=[0])
    md = write_report(root).read_text()
    assert "| 2 (dynamic) | NEAT-NC | 1 | 10000.00 / 10577.67 |" in md
    assert "undefined, fewer than 2 algorithms" in md
    assert "Only one algorithm: nothing to compare." in md
    assert _images(md) == ["figures/convergence-dynamic.png"]
    assert (root / "figures/convergence-dynamic.png").read_bytes().startswith(b"\x89PNG")
    assert "Winner videos" not in md


def test_empty_or_missing_folder_is_refused(tmp_path: Path) -> None:
    empty = tmp_path / "results"
    (empty / "rows").mkdir(parents=True)
    with pytest.raises(ReportError, match=re.escape(f"{empty} holds no finished runs")) as e:
        write_report(empty)
    assert "neatnc experiment" in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(ReportError, match=re.escape(str(tmp_path / "nope"))):
        write_report(tmp_path / "nope")
    assert not (empty / "report.md").exists()


def test_format_p() -> None:
    assert [format_p(p) for p in (4.07e-11, 1.74e-4, 0.01, 0.042, 0.12345)] == [
        "4.07e-11",
        "1.74e-04",
        "0.01",
        "0.042",
        "0.123",
    ]
    assert format_p(math.nan) == "undefined"


def test_best_fitness_carries_last_value_forward() -> None:
    runs = [
        [{"generation": 1, "best_fitness": 3.0}, {"generation": 0, "best_fitness": 1.0}],
        [{"generation": g, "best_fitness": v} for g, v in enumerate([2.0, 2.0, 5.0])],
    ]
    np.testing.assert_array_equal(best_fitness_curves(runs), [[1, 3, 3], [2, 2, 5]])
    np.testing.assert_array_equal(best_fitness_curves(runs[:1], 4), [[1, 3, 3, 3]])
    assert best_fitness_curves([[]]).size == 0


def test_ppo_return_bins() -> None:
    ck = {"episodes": [[100, 1.0, False], [4000, 3.0, False], [5000, 10.0, True], [13000, 7.0, 0]]}
    steps, curves = ppo_return_curves([ck], bin_steps=4096)
    np.testing.assert_array_equal(steps, [4096, 8192, 12288, 16384])
    # bin 0: mean(1, 3); bin 1: 10; bin 2 empty: carries 10; bin 3: 7
    np.testing.assert_array_equal(curves, [[2.0, 10.0, 10.0, 7.0]])
    steps, curves = ppo_return_curves([{"episodes": []}])
    assert steps.size == 0 and curves.size == 0


def test_best_runs_get_linked_videos(tmp_path: Path) -> None:
    from neatnc_mj.studies.report import best_runs, load_rows

    root = make_root(tmp_path / "results")
    rows = load_rows(root)
    best = best_runs(rows)
    assert len(best) == len(ALGOS) * len(MAZES)
    for b in best:
        same = [r["fitness"] for r in rows if (r["maze"], r["algo"]) == (b["maze"], b["algo"])]
        assert b["fitness"] == max(same)
    video = tmp_path / "docs" / "videos" / f"{best[0]['key']}.mp4"
    video.parent.mkdir(parents=True)
    video.write_bytes(b"\x00\x00\x00\x18ftypmp42")
    md = write_report(root, tmp_path / "docs" / "report.md", {best[0]["key"]: video}).read_text()
    assert f"[videos/{best[0]['key']}.mp4](videos/{best[0]['key']}.mp4)" in md


def test_report_videos_renders_each_best_run_once(tmp_path: Path, capsys, monkeypatch) -> None:  # noqa: ANN001
    """``neatnc report --videos``: each best run's video is drawn (by ``render_run``, stubbed
    here) into ``videos/`` beside the report and linked; a second call keeps them."""
    from neatnc_mj.cli.main import main
    from neatnc_mj.studies import renderrun
    from neatnc_mj.studies.report import best_runs, load_rows

    drawn = []

    def render_run(run, out, **kw):  # noqa: ANN001, ANN003, ANN202
        assert kw == {"progress": False, "strict": False}
        drawn.append(Path(run).name)
        Path(out).write_bytes(b"\x00\x00\x00\x18ftypmp42")
        return [Path(out)]

    monkeypatch.setattr(renderrun, "render_run", render_run)
    root = make_root(tmp_path / "results")
    best = best_runs(load_rows(root))
    md = tmp_path / "docs" / "report.md"
    assert main(["report", str(root), "--out", str(md), "--videos", "--quiet"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines == [
        *(
            f"rendering {md.parent / 'videos' / (b['key'] + '.mp4')} "
            f"(best {b['algo']} run on {b['maze']})"
            for b in best
        ),
        f"wrote {md}",
    ]
    assert drawn == [Path(b["run"]).name for b in best]
    text = md.read_text()
    assert all(f"(videos/{b['key']}.mp4)" in text for b in best)
    assert main(["report", str(root), "--out", str(md), "--videos", "--quiet"]) == 0
    assert capsys.readouterr().out.splitlines() == [f"wrote {md}"]
    assert len(drawn) == len(best)
    assert main(["report", str(tmp_path / "nope"), "--videos"]) == 2
    assert capsys.readouterr().err.strip() == (
        f"neatnc report: error: {tmp_path / 'nope'} is not a folder: give the --out folder of an "
        "experiment"
    )
