"""The exact border-cell models (``geometry``, ``spine``) and the authors' points (``paper``).

``geometry`` is checked against an independent dense reference: every obstacle filled with sample
points 5 mm apart, each point within R dropped into its cell by ``cells.encode`` (the paper's
algorithm, itself checked against the authors' code). The two must agree except where an
obstacle enters a cell by less than the sample spacing; every such case is confirmed by filling
the obstacles again 0.5 mm apart around that cell.

Border grid reminder: index = row * 3 + col, col 0 behind / 2 ahead, row 0 right / 2 left,
R = 1 m, so the column breaks are at x = -1/3, +1/3 and the row breaks at y = -1/3, +1/3 in
the agent frame (x ahead, y left).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree
from test_sensors import arena, free_poses

from neatnc_mj.physics.sensing import cells
from neatnc_mj.physics.sensing.border import obstacles, parse_cells, spine, spine_points
from neatnc_mj.physics.sensing.occupancy import Occupancy
from neatnc_mj.physics.simulator import Simulator
from neatnc_mj.world.maze import PAPER_MAZES, Maze, Mover, Wall, paper_maze
from neatnc_mj.world.mjcf import build_model

R = 1.0
H = 0.005
"""Spacing (m) of the dense reference."""


def _fill_box(box: np.ndarray, h: float, window: np.ndarray | None = None) -> np.ndarray:
    """Points h apart filling a box (x, y, hx, hy, yaw), edges included; only those inside
    ``window`` (x0, y0, x1, y1, world frame) if given."""
    x, y, hx, hy, yaw = box
    us = np.linspace(-hx, hx, max(2, int(np.ceil(2 * hx / h)) + 1))
    vs = np.linspace(-hy, hy, max(2, int(np.ceil(2 * hy / h)) + 1))
    u, v = (a.ravel() for a in np.meshgrid(us, vs))
    c, s = math.cos(yaw), math.sin(yaw)
    p = np.stack([x + u * c - v * s, y + u * s + v * c], -1)
    if window is not None:
        x0, y0, x1, y1 = window
        p = p[(p[:, 0] >= x0) & (p[:, 0] <= x1) & (p[:, 1] >= y0) & (p[:, 1] <= y1)]
    return p


def _fill_disc(x: float, y: float, r: float, h: float) -> np.ndarray:
    g = np.linspace(-r, r, int(np.ceil(2 * r / h)) + 1)
    u, v = (a.ravel() for a in np.meshgrid(g, g))
    keep = u * u + v * v <= r * r
    ring = np.linspace(0, 2 * np.pi, int(2 * np.pi * r / h) + 1)
    return np.concatenate(
        [
            np.stack([x + u[keep], y + v[keep]], -1),
            np.stack([x + r * np.cos(ring), y + r * np.sin(ring)], -1),
        ]
    )


def _dense_border(pose: np.ndarray, pts: np.ndarray) -> np.ndarray:
    return cells.encode(pose, 0.0, pose[:2], pts, radius=R)[cells.BORDER]


def _cell_window(pose: np.ndarray, k: int, pad: float = 0.01) -> np.ndarray:
    """World bounding box of border cell k of ``pose`` (clipped to R), padded."""
    g = R * np.array([-1, -1 / 3, 1 / 3, 1])
    row, col = divmod(k, 3)
    corners = np.array([[g[col + i], g[row + j]] for i in (0, 1) for j in (0, 1)])
    c, s = math.cos(pose[2]), math.sin(pose[2])
    w = pose[:2] + corners @ np.array([[c, s], [-s, c]])
    return np.array([*(w.min(0) - pad), *(w.max(0) + pad)])


@pytest.mark.parametrize(
    "name", [PAPER_MAZES[0], *(pytest.param(n, marks=pytest.mark.slow) for n in PAPER_MAZES[1:])]
)
def test_geometry_matches_a_dense_reference(name: str) -> None:
    maze = paper_maze(name)
    model = build_model(maze)
    boxes, radii = obstacles(model)
    walls = np.concatenate([_fill_box(b, H) for b in boxes])
    tree = cKDTree(walls)
    poses, phases = free_poses(maze, 1200, seed=1)
    geometry = parse_cells("geometry")
    geometry.bind(model, R)
    sim = Simulator(maze, 1, seed=0)
    movers = np.array([sim.mover_positions(p) for p in phases]).reshape(len(poses), -1, 2)
    exact = geometry.border(poses, movers)  # every agent with its own movers
    dense = np.empty_like(exact)
    for i, pose in enumerate(poses):
        near = walls[tree.query_ball_point(pose[:2], R + 1e-6)]
        mv = [_fill_disc(*movers[i, j], radii[j], H) for j in range(len(radii))]
        dense[i] = _dense_border(pose, np.concatenate([near.reshape(-1, 2), *mv]))
    assert (dense <= exact).all(), "a cell with obstacle sample points in it did not fire"
    miss = np.argwhere(exact > dense)
    assert len(miss) <= 0.01 * exact.sum(), f"{len(miss)} of {int(exact.sum())} fired cells"
    eroded = boxes.copy()
    eroded[:, 2:4] -= H
    thin = Occupancy(eroded, R)
    for i, k in miss:
        # each one a sliver: found by a 10x denser fill around the cell, or thinner than H (the
        # cell goes dark when every obstacle is eroded by H)
        win = _cell_window(poses[i], k)
        fine = [_fill_box(b, H / 10, win) for b in boxes]
        fine += [_fill_disc(*movers[i, j], radii[j], H / 10) for j in range(len(radii))]
        if _dense_border(poses[i], np.concatenate(fine))[k] == 1.0:
            continue
        discs = np.column_stack([movers[i], radii - H])
        assert thin.border(poses[i : i + 1], discs)[0, k] == 0.0, (name, i, k)
    print(f"{name}: geometry == dense (5 mm) on {np.mean((exact == dense).all(1)):.1%} of poses")


def _one_box(x: float, y: float, hx: float, hy: float) -> Occupancy:
    return Occupancy(np.array([[x, y, hx, hy, 0.0]]), R)


@pytest.mark.parametrize("k", range(9))
def test_a_small_box_at_the_middle_of_each_cell_lights_that_cell_alone(k: int) -> None:
    row, col = divmod(k, 3)
    # cell centres at -2/3, 0, +2/3 along either axis; the corner cells' centres are at
    # 0.94 m, within R; a 2 cm box keeps clear of the cell edges
    cx, cy = (col - 1) * 2 / 3, (row - 1) * 2 / 3
    for heading in (0.0, math.pi / 2, 2.0):
        c, s = math.cos(heading), math.sin(heading)
        wx, wy = 3.0 + cx * c - cy * s, 2.0 + cx * s + cy * c  # agent at (3, 2)
        occ = Occupancy(np.array([[wx, wy, 0.01, 0.01, heading]]), R)
        got = occ.border(np.array([[3.0, 2.0, heading]]), np.zeros((0, 3)))[0]
        assert got.tolist() == [1.0 if j == k else 0.0 for j in range(9)], heading


def test_a_wall_corner_just_inside_r_lights_its_cell_and_just_outside_nothing() -> None:
    # a box whose lower-left corner is at distance d along 45 degrees: ahead-left (cell 8)
    for d, want in ((R - 1e-4, 1.0), (R + 1e-4, 0.0)):
        x = y = d / math.sqrt(2)
        occ = _one_box(x + 0.5, y + 0.5, 0.5, 0.5)
        got = occ.border(np.zeros((1, 3)), np.zeros((0, 3)))[0]
        assert got.tolist() == [0.0] * 8 + [want], d


def test_a_wall_face_on_a_cell_edge_within_r_but_its_body_beyond() -> None:
    # a wall face at x = 0.9 ahead: it lights the ahead column only where it lies within R,
    # |y| <= sqrt(1 - 0.81) = 0.436, so the right-ahead and left-ahead cells too (0.436 > 1/3)
    occ = _one_box(1.4, 0.0, 0.5, 2.0)
    got = occ.border(np.zeros((1, 3)), np.zeros((0, 3)))[0]
    assert got.tolist() == [0, 0, 1, 0, 0, 1, 0, 0, 1]
    # at x = 0.95, |y| <= 0.312 < 1/3: only the ahead cell
    occ = _one_box(1.45, 0.0, 0.5, 2.0)
    got = occ.border(np.zeros((1, 3)), np.zeros((0, 3)))[0]
    assert got.tolist() == [0, 0, 0, 0, 0, 1, 0, 0, 0]


def test_a_mover_straddling_two_cells_lights_both() -> None:
    occ = Occupancy(np.zeros((0, 5)), R)
    # a disc of 0.15 m centred 0.6 m ahead on the row break y = 1/3: cells 5 and 8
    disc = np.array([[0.6, 1 / 3, 0.15]])
    assert occ.border(np.zeros((1, 3)), disc)[0].tolist() == [0, 0, 0, 0, 0, 1, 0, 0, 1]
    # moved 0.2 m to the left, it lies in cell 8 alone (0.533 - 0.15 > 1/3)
    disc = np.array([[0.6, 1 / 3 + 0.2, 0.15]])
    assert occ.border(np.zeros((1, 3)), disc)[0].tolist() == [0] * 8 + [1]
    # its centre beyond R but its rim within: it fires
    disc = np.array([[1.1, 0.0, 0.15]])
    assert occ.border(np.zeros((1, 3)), disc)[0].tolist() == [0, 0, 0, 0, 0, 1, 0, 0, 0]
    # as a point (the spine of a mover) it does not
    disc = np.array([[1.1, 0.0, 0.0]])
    assert occ.border(np.zeros((1, 3)), disc)[0].tolist() == [0] * 9


def test_rotating_agent_and_scene_together_changes_nothing() -> None:
    rng = np.random.default_rng(3)
    boxes = np.column_stack(
        [rng.uniform(-1, 1, (6, 2)), rng.uniform(0, 0.4, (6, 2)), rng.uniform(-3, 3, 6)]
    )
    discs = np.column_stack([rng.uniform(-1, 1, (3, 2)), rng.uniform(0, 0.2, 3)])
    occ = Occupancy(boxes, R)
    poses = np.column_stack([rng.uniform(-0.5, 0.5, (200, 2)), rng.uniform(-3, 3, 200)])
    base = occ.border(poses, discs)
    for angle in (0.7, -2.1, math.pi):
        c, s = math.cos(angle), math.sin(angle)
        rot = np.array([[c, -s], [s, c]])
        b2 = boxes.copy()
        b2[:, :2] = boxes[:, :2] @ rot.T
        b2[:, 4] += angle
        d2 = discs.copy()
        d2[:, :2] = discs[:, :2] @ rot.T
        p2 = poses.copy()
        p2[:, :2] = poses[:, :2] @ rot.T
        p2[:, 2] += angle
        got = Occupancy(b2, R).border(p2, d2)
        assert (got != base).sum() <= 2, angle  # exact ties at cell edges may round either way


def test_paper_points_are_the_authors_points() -> None:
    """The ``paper`` model's wall points are the authors' list (``../shared/spec/reference.md``),
    converted to metres in our frame (x = px / 100, y = (600 - py) / 100)."""

    def px(pts: list[tuple[int, int]]) -> np.ndarray:
        a = np.array(pts, dtype=np.float64)
        return np.column_stack([a[:, 0] / 100, (600 - a[:, 1]) / 100])

    border = [(x, 10) for x in range(0, 800, 20)] + [(x, 590) for x in range(0, 800, 20)]
    border += [(10, y) for y in range(0, 600, 20)] + [(790, y) for y in range(0, 600, 20)]
    inner = {
        "smaze": [(x, 220) for x in range(10, 520, 20)] + [(x, 420) for x in range(270, 790, 20)],
        "dynamic": [],
        "zigzag": [(200, y) for y in range(10, 450, 20)]
        + [(400, y) for y in range(150, 590, 20)]
        + [(600, y) for y in range(10, 450, 20)],
    }
    for name in PAPER_MAZES:
        ours = spine_points(obstacles(build_model(paper_maze(name)))[0], 0.2)
        theirs = px(border + inner[name])
        key = lambda p: sorted(map(tuple, np.round(p, 9)))  # noqa: E731
        assert key(ours) == key(theirs), name


def test_spine_is_the_centre_line() -> None:
    boxes = np.array([[1.0, 2.0, 0.5, 0.1, 0.0], [3.0, 1.0, 0.1, 0.4, 0.0], [0, 0, 0.2, 0.2, 0]])
    np.testing.assert_allclose(
        spine(boxes), [[1.0, 2.0, 0.4, 0.0, 0.0], [3.0, 1.0, 0.0, 0.3, 0.0], [0, 0, 0, 0, 0]]
    )


def test_every_model_in_the_simulator_and_its_names() -> None:
    maze = arena(walls=[Wall(3.5, 1.0, 3.7, 3.0)], movers=[Mover(3.0, 2.9, 0.15, 0.0, 0.0, 0.0)])
    got = {}
    for name in ("spine", "geometry", "paper", "rays", "geometry:walls=spine", "rays:n=72"):
        sim = Simulator(maze, 1, seed=0, cells=name)
        assert sim.cells == name
        got[name] = sim.reset().cells[0, cells.BORDER].tolist()
    # the wall's face at x = 3.5 is 0.5 m ahead (cell 5, |y| <= 0.33 of it within... all rows:
    # the face spans y 1..3, within R for |dy| <= 0.866): cells 2, 5, 8; its centre line at
    # x = 3.6 likewise. The mover (rim 0.75 m to the left, centre 0.9 m) fires cell 7.
    assert got["geometry"] == [0, 0, 1, 0, 0, 1, 0, 1, 1]
    assert got["spine"] == got["geometry"]
    assert got["paper"][7] == 1.0 and got["paper"][5] == 1.0
    assert parse_cells("geometry:walls=spine,movers=spine").spec() == "spine"
    assert parse_cells("paper:spacing=0.2").spec() == "paper"
    assert parse_cells("paper:spacing=0.02").spec() == "paper:spacing=0.02"


@pytest.mark.parametrize(
    "bad", ["lidar", "rays:n=0", "geometry:walls=round", "paper:spacing=-1", "rays:m=3", "rays:n"]
)
def test_bad_cells_names_get_one_line(bad: str) -> None:
    with pytest.raises(ValueError) as e:
        parse_cells(bad)
    assert "\n" not in str(e.value) and "cells" in str(e.value)


def test_a_maze_without_obstacles_in_range_fires_nothing() -> None:
    maze = Maze(
        "open", (8.0, 6.0), (Wall(0, 0, 8, 0.1),), (4.0, 3.0, 0.0), (7.0, 5.0), 0.2, (0, 0, 1, 1)
    )
    for name in ("spine", "geometry", "paper", "rays"):
        assert Simulator(maze, 1, cells=name).reset().cells[0, cells.BORDER].sum() == 0, name


@pytest.mark.parametrize(
    "argv",
    [
        ["evolve", "--cells", "lidar"],
        ["evolve", "--cells", "rays:n=0"],
        ["experiment", "--cells", "geometry:walls=round"],
        ["train-ppo", "--radar-range", "-1"],
        ["evolve", "--motion", "teleport"],
    ],
)
def test_bad_sensing_options_on_the_command_line(argv, tmp_path, capsys) -> None:
    from neatnc_mj.cli.main import main

    with pytest.raises(SystemExit) as e:
        main([*argv, "--out", str(tmp_path / "out")])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "error: argument --" in err[-1]
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("name", PAPER_MAZES)
def test_segments_and_points_equal_the_general_test_on_zero_width_shapes(name: str) -> None:
    """The spine model's faster path (walls as segments, movers as points) fires exactly the
    cells that the general box and disc test fires for the same zero-width shapes."""
    from neatnc_mj.physics.sensing.occupancy import _square_candidates, discs_fire, segments_fire

    maze = paper_maze(name)
    boxes = spine(obstacles(build_model(maze))[0])
    fast, general = Occupancy(boxes, R), Occupancy(boxes, R)
    general._ends = None
    assert fast._ends is not None
    rng = np.random.default_rng(11)
    w, h = maze.size
    n = 6000
    poses = np.column_stack(
        [rng.uniform(0, w, n), rng.uniform(0, h, n), rng.uniform(-np.pi, np.pi, n)]
    )
    poses[: n // 4, 2] = rng.integers(-4, 5, n // 4) * np.pi / 4  # axis-aligned: edges on walls
    poses[n // 8 : n // 4, :2] = np.round(poses[n // 8 : n // 4, :2] * 3) / 3
    got = fast.border(poses, np.zeros((0, 3)))
    assert got.any(1).mean() > 0.5
    np.testing.assert_array_equal(got, general.border(poses, np.zeros((0, 3))))
    # points near the agents, some exactly on the grid lines or on R
    ang, r = rng.uniform(-np.pi, np.pi, n), rng.uniform(0.0, 1.2, n)
    r[: n // 10] = rng.choice([1 / 3, 1.0, 0.0, np.sqrt(2) / 3], n // 10)
    pts = poses[:, :2] + np.column_stack([r * np.cos(ang), r * np.sin(ang)])
    as_points = segments_fire(poses, np.concatenate([pts, pts], 1), R)
    as_discs = discs_fire(poses, np.column_stack([pts, np.zeros(n)]), R, _square_candidates(R))
    assert as_points.any(1).mean() > 0.7
    np.testing.assert_array_equal(as_points, as_discs)


def test_mover_value_marks_cells_only_a_mover_occupies() -> None:
    # the robot at (3, 2) facing +x in the 6 x 4 arena, a wall stub ahead-left and a mover
    # gliding through: a wall's cell reads 1, a cell only the mover enters reads 0.5, and the
    # cells equal the default model's where the mover is out of reach
    from test_sensors import sense

    stub = Wall(3.55, 2.55, 3.65, 2.9)  # ahead-left (cell 8)
    mv = Mover(cx=3.0, cy=2.0, radius=0.15, range_x=0.0, range_y=0.6, speed=0.05)
    maze = arena(walls=[stub], movers=[mv])
    apart = Simulator(maze, 1, cells="spine:mover_value=0.5", observe=("cells",))
    plain = Simulator(maze, 1, observe=("cells",))
    assert apart.cells == "geometry:walls=spine,movers=spine,mover_value=0.5"
    assert parse_cells(apart.cells).spec() == apart.cells
    for sim in (apart, plain):
        sim.reset()
    # phase 0: the mover at (3, 2.6), straight left (cell 7); phase pi: (3, 1.4), right (1)
    for phase, cell in ((0.0, 7), (math.pi, 1)):
        a = sense(apart, 3.0, 2.0, 0.0, phase=[phase]).cells[0, cells.BORDER]
        p = sense(plain, 3.0, 2.0, 0.0, phase=[phase]).cells[0, cells.BORDER]
        assert a[8] == p[8] == 1.0  # the wall stub
        assert p[cell] == 1.0 and a[cell] == 0.5
        others = [k for k in range(9) if k not in (cell, 8)]
        np.testing.assert_array_equal(a[others], p[others])
    # out of the mover's reach (the robot at (5, 1)) the two models are the same
    a = sense(apart, 5.0, 1.0, 0.0, phase=[0.0]).cells[0]
    p = sense(plain, 5.0, 1.0, 0.0, phase=[0.0]).cells[0]
    np.testing.assert_array_equal(a, p)


@pytest.mark.parametrize(
    "bad", ["spine:mover_value=0", "spine:mover_value=1.5", "geometry:mover_value=0.5"]
)
def test_bad_mover_values_get_one_line(bad: str) -> None:
    with pytest.raises(ValueError, match="mover_value"):
        parse_cells(bad)


def test_ahead_shows_where_the_mover_will_be() -> None:
    # a mover gliding right along y = 2 (x = 3 + sin(phase), 0.2 rad a step), now at its left
    # end (x = 2, out of reach of the robot at (4.2, 2)); within the next second it comes to
    # x = 3.42, 0.78 m behind the robot: spine:ahead=1 shows it there, the default model not
    from test_sensors import sense

    mv = Mover(cx=3.0, cy=2.0, radius=0.15, range_x=1.0, range_y=0.0, speed=0.2)
    maze = arena(walls=[], movers=[mv])
    ahead = Simulator(maze, 1, cells="spine:ahead=1", observe=("cells",))
    plain = Simulator(maze, 1, observe=("cells",))
    assert ahead.cells == "geometry:walls=spine,movers=spine,ahead=1.0"
    assert parse_cells(ahead.cells).spec() == ahead.cells
    now = -math.pi / 2
    a = sense(ahead, 4.2, 2.0, 0.0, phase=[now])
    p = sense(plain, 4.2, 2.0, 0.0, phase=[now])
    assert not p.cells[0, cells.BORDER].any()
    assert a.cells[0, cells.BORDER].any()
    # exactly the cells of the mover's centres now and at each of the next 10 steps
    j = np.arange(11)
    pts = np.stack([3.0 + np.sin(now + 0.2 * j), 2.0 + np.cos(now + 0.2 * j) * 0.0], -1)
    want = plain.border.border(a.pose[:1], pts[None])
    np.testing.assert_array_equal(a.cells[0, cells.BORDER], want[0])
    np.testing.assert_array_equal(a.cells[0, 9:], p.cells[0, 9:])  # the other cells as before
    # agents with their own phases (the vector envs) see the same as with shared ones
    two = Simulator(maze, 2, cells="spine:ahead=1", observe=("cells",))
    two.reset(phases=[now])
    two.reset_agents([0, 1], [[now], [now]])
    shared = Simulator(maze, 2, cells="spine:ahead=1", observe=("cells",))
    shared.reset(phases=[now])
    for s in (two, shared):
        s.place(0, 4.2, 2.0, 0.0)
    assert two._own is not None and shared._own is None
    np.testing.assert_array_equal(two.state().cells, shared.state().cells)


@pytest.mark.parametrize("bad", ["spine:ahead=-1", "spine:ahead=0.15", "geometry:ahead=1"])
def test_bad_ahead_gets_one_line(bad: str) -> None:
    with pytest.raises(ValueError, match="ahead"):
        parse_cells(bad)
