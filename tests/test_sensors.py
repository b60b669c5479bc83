"""What the robot senses in MuJoCo with rays: the ``rays`` border-cell model and the radar.

Checked against geometry worked out by hand, against a dense fan, and against an independent
ray caster (trimesh on a triangle mesh of the same walls and movers).

Border grid reminder (``neatnc_mj.physics.sensing.cells``): index = row * 3 + col, col 0 behind / 2
ahead,
row 0 right / 2 left, R = 1 m, cell side 2/3 m, so in the agent frame (x ahead, y left) the
column breaks are at x = -1/3 and +1/3 and the row breaks at y = -1/3 and +1/3.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest

from neatnc_mj.physics.sensing import cells
from neatnc_mj.physics.sensing.cells import BORDER
from neatnc_mj.physics.sensing.rays import N_RAYS
from neatnc_mj.physics.simulator import Simulator
from neatnc_mj.world.maze import ROBOT_RADIUS, Maze, Mover, Wall, paper_maze
from neatnc_mj.world.mjcf import MOVER_HEIGHT, WALL_HEIGHT
from neatnc_mj.world.robot import SENSOR_HEIGHT

R = 1.0
DENSE = 1440
BOX = (Wall(0, 0, 6, 0.1), Wall(0, 3.9, 6, 4), Wall(0, 0, 0.1, 4), Wall(5.9, 0, 6, 4))
S2 = math.sqrt(2.0)


def arena(walls=(), movers=(), start=(3.0, 2.0, 0.0)) -> Maze:
    """A 6 x 4 m box (inner faces x = 0.1, 5.9 and y = 0.1, 3.9) with extra walls / movers."""
    return Maze(
        name="test",
        size=(6.0, 4.0),
        walls=BOX + tuple(walls),
        start=start,
        goal=(5.0, 3.5),
        goal_radius=0.2,
        see_zone=(4.0, 3.0, 5.9, 3.9),
        movers=tuple(movers),
    )


def _rays_sim(maze: Maze, n: int, seed: int = 0, n_rays: int = N_RAYS) -> Simulator:
    """A simulator whose border cells come from the ray fan (the ``rays`` model)."""
    return Simulator(maze, n, seed=seed, cells=f"rays:n={n_rays}")


@cache
def _sim(maze_name: str, n_rays: int = N_RAYS) -> Simulator:
    sim = _rays_sim(paper_maze(maze_name), 1, seed=0, n_rays=n_rays)
    sim.reset()
    return sim


def sense(sim: Simulator, x: float, y: float, heading: float, phase=None):
    """Place agent 0 at a pose (movers at ``phase`` if given) and return its new state."""
    if phase is not None:
        sim._phase = np.asarray(phase, dtype=np.float64).copy()
    return sim.place(0, x, y, heading)


def free_poses(maze: Maze, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """n random poses (x, y, heading) whose robot disk touches no wall and no mover, and one set
    of random mover phases per pose."""
    rng = np.random.default_rng(seed)
    w, h = maze.size
    walls = np.array([[v.x0, v.y0, v.x1, v.y1] for v in maze.walls])
    mv = maze.movers
    poses, phases = [], []
    while len(poses) < n:
        x, y = rng.uniform(0, w), rng.uniform(0, h)
        th = rng.uniform(-np.pi, np.pi)
        ph = rng.uniform(0, 2 * np.pi, len(mv))
        dx = np.maximum.reduce([walls[:, 0] - x, np.zeros(len(walls)), x - walls[:, 2]])
        dy = np.maximum.reduce([walls[:, 1] - y, np.zeros(len(walls)), y - walls[:, 3]])
        if (dx * dx + dy * dy < ROBOT_RADIUS**2).any():
            continue
        if any(
            math.hypot(x - m.position(p)[0], y - m.position(p)[1]) < m.radius + ROBOT_RADIUS
            for m, p in zip(mv, ph, strict=True)
        ):
            continue
        poses.append((x, y, th))
        phases.append(ph)
    return np.array(poses), np.array(phases).reshape(n, len(mv))


# --------------------------------------------------------------------- border cells by hand

# Expected border grids are written row by row: [right row: behind, centre, ahead,
#                                                 middle row: ..., left row: ...].
HAND_CASES = [
    pytest.param(
        # smaze top border face y = 5.8 is 0.8 m to the left -> row 2; within R it spans
        # x - 1 in [-0.6, 0.6] -> cols 0, 1, 2 (breaks at +-1/3). Left border face x = 0.2 is
        # 0.8 m behind -> col 0, spanning y - 5 in [-0.6, 0.6] -> rows 0, 1, 2. Their corner
        # (0.2, 5.8) is 1.13 m away, out of range. Nothing else is within 1 m.
        "smaze",
        (1.0, 5.0, 0.0),
        [1, 0, 0, 1, 0, 0, 1, 1, 1],
        id="smaze-top-left-corner-heading-0",
    ),
    pytest.param(
        # Same spot facing +y: the top face is now 0.8 m ahead (col 2) across all three rows,
        # the left face (world -x) is 0.8 m to the left (row 2) across all three columns.
        "smaze",
        (1.0, 5.0, math.pi / 2),
        [0, 0, 1, 0, 0, 1, 1, 1, 1],
        id="smaze-top-left-corner-heading-pi/2",
    ),
    pytest.param(
        # Near the free end of the inner wall x in [0, 5.2], y in [3.7, 3.9]. From (5.5, 3.3):
        # its bottom face y = 3.7 is 0.4 m to the left (row 2) for x - 5.5 in [-0.92, -0.3]
        # -> cols 0 (x < -1/3) and 1; its end face x = 5.2 is 0.3 m behind (col 1, since
        # -0.3 > -1/3) for y - 3.3 in [0.4, 0.6] -> row 2. The top face y = 3.9 is hidden.
        "smaze",
        (5.5, 3.3, 0.0),
        [0, 0, 0, 0, 0, 0, 1, 1, 0],
        id="smaze-inner-wall-end-heading-0",
    ),
    pytest.param(
        # Same spot facing -y (ahead = world -y, left = world +x): the wall is behind.
        # Bottom face: 0.4 m behind (col 0), lateral offset x - 5.5 in [-0.92, -0.3] -> to the
        # right: rows 0 (< -1/3) and 1. End face: 0.3 m to the right (row 1), 0.4..0.6 m
        # behind (col 0).
        "smaze",
        (5.5, 3.3, -math.pi / 2),
        [1, 0, 0, 1, 0, 0, 0, 0, 0],
        id="smaze-inner-wall-end-heading--pi/2",
    ),
    pytest.param(
        # zigzag, under the free end (y = 1.6) of the wall x in [1.9, 2.1] hanging from the top,
        # facing +y. End face 0.45 m ahead (col 2), 0.2 m wide across the heading -> row 1.
        # Bottom border face y = 0.2 is 0.95 m behind (col 0); within R it spans
        # +-0.31 m sideways -> row 1 only. The wall's side faces are hidden (x = 2 is between
        # them); every other wall is > 1.8 m away and both movers are far.
        "zigzag",
        (2.0, 1.15, math.pi / 2),
        [0, 0, 0, 1, 0, 1, 0, 0, 0],
        id="zigzag-under-wall-end-heading-pi/2",
    ),
    pytest.param(
        # zigzag, up-left of the free end (y = 4.6) of the wall x in [3.9, 4.1] standing on
        # the bottom, facing +x. Top border face y = 5.8 is 0.8 m to the left -> row 2,
        # cols 0, 1, 2. The wall's left face x = 3.9 (0.4 m ahead -> col 2) and its end face
        # y = 4.6 (0.4..0.6 m ahead) are both 0.4 m or more to the right -> row 0.
        "zigzag",
        (3.5, 5.0, 0.0),
        [0, 0, 1, 0, 0, 0, 1, 1, 1],
        id="zigzag-above-wall-end-heading-0",
    ),
    pytest.param(
        # Same spot facing -x: the top border is now to the right (row 0, all columns) and
        # the wall end behind-left (col 0, row 2).
        "zigzag",
        (3.5, 5.0, math.pi),
        [1, 1, 1, 0, 0, 0, 1, 0, 0],
        id="zigzag-above-wall-end-heading-pi",
    ),
]


@pytest.mark.parametrize(("maze", "pose", "expected"), HAND_CASES)
def test_border_cells_match_hand_geometry(maze: str, pose: tuple, expected: list[int]) -> None:
    sim = _sim(maze)
    s = sense(sim, *pose, phase=np.zeros(len(sim.maze.movers)))
    np.testing.assert_allclose(s.pose[0], pose, atol=1e-12)
    assert not s.collided[0]
    np.testing.assert_array_equal(s.cells[0, BORDER], expected)


# --------------------------------------------------------------------- radar

_FACING_X = Wall(4.0, 0.5, 4.2, 3.5)  # face x = 4.0
_FACING_Y = Wall(1.0, 3.0, 5.0, 3.2)  # face y = 3.0


def _radar_facing(d: float) -> list[float]:
    """Radar facing a wide wall d m ahead with nothing else within 1 m: ray 0 at d, the two
    45-degree rays at d * sqrt 2 (capped at 1), the rest nothing (1.0)."""
    diag = min(d * S2, 1.0)
    return [d, diag, 1.0, 1.0, 1.0, 1.0, 1.0, diag]


@pytest.mark.parametrize("d", [0.3, 0.5, 0.8])
def test_radar_facing_a_wall(d: float) -> None:
    sim = _rays_sim(arena(walls=[_FACING_X, _FACING_Y]), 1, seed=0)
    sim.reset()
    # heading 0, face x = 4.0 at d m ahead (the other wall is >= 1.2 m away)
    s = sim.place(0, 4.0 - d, 1.8, 0.0)
    np.testing.assert_allclose(s.radar[0], _radar_facing(d), atol=1e-6)  # asked: 1 cm
    # heading pi/2, face y = 3.0 at d m ahead
    s = sim.place(0, 2.0, 3.0 - d, math.pi / 2)
    np.testing.assert_allclose(s.radar[0], _radar_facing(d), atol=1e-6)
    # heading 45 deg, d m from both faces: ray 7 (+x) and ray 1 (+y) meet them at d; ray 0
    # (45 deg) meets their corner (4.0, 3.0), ray 2 (135 deg) the face y = 3.0 and ray 6
    # (-45 deg) the face x = 4.0, all at d sqrt 2
    s = sim.place(0, 4.0 - d, 3.0 - d, math.pi / 4)
    diag = min(d * S2, 1.0)
    want = [diag, d, diag, 1.0, 1.0, 1.0, diag, d]
    np.testing.assert_allclose(s.radar[0], want, atol=1e-6)


def test_radar_nothing_within_range() -> None:
    sim = _rays_sim(arena(), 1, seed=0)
    sim.reset()
    for heading in (0.0, 0.3, math.pi / 2, -2.0):
        s = sim.place(0, 3.0, 2.0, heading)  # nearest face 1.9 m away
        np.testing.assert_array_equal(s.radar[0], np.ones(8))
        np.testing.assert_array_equal(s.cells[0, BORDER], np.zeros(9))


def test_radar_in_a_corner_all_eight_directions() -> None:
    sim = _rays_sim(arena(), 1, seed=0)
    sim.reset()
    # (0.4, 0.5): left face x = 0.1 is 0.3 m away, bottom face y = 0.1 is 0.4 m away.
    # World directions 0, 45, ..., 315 deg: +x, +x+y, +y: nothing within 1 m; 135 deg: meets
    # x = 0.1 first at 0.3 sqrt 2; 180: 0.3; 225: x = 0.1 (0.3 sqrt 2) before y = 0.1
    # (0.4 sqrt 2); 270: 0.4; 315: y = 0.1 at 0.4 sqrt 2.
    world = np.array([1.0, 1.0, 1.0, 0.3 * S2, 0.3, 0.3 * S2, 0.4, 0.4 * S2])
    for k in range(8):  # heading k * 45 deg: radar ray j looks along world direction j + k
        s = sim.place(0, 0.4, 0.5, k * math.pi / 4)
        np.testing.assert_allclose(s.radar[0], np.roll(world, -k), atol=1e-6)


def test_radar_agrees_with_the_fan_rays_along_the_same_directions() -> None:
    # the fan's ray 9 k (72 rays) points where radar ray k does; both see walls and movers
    assert N_RAYS % 8 == 0
    for name in ("smaze", "dynamic", "zigzag"):
        sim = _sim(name)
        poses, phases = free_poses(sim.maze, 50, seed=3)
        for pose, ph in zip(poses, phases, strict=True):
            s = sense(sim, *pose, phase=ph)
            pts = sim._points[0, :: N_RAYS // 8]
            fan = np.hypot(pts[:, 0] - pose[0], pts[:, 1] - pose[1])
            np.testing.assert_allclose(s.radar[0], np.where(np.isnan(fan), 1.0, fan), atol=1e-9)


# --------------------------------------------------------------------- movers


def test_a_mover_entering_range_lights_the_right_cell() -> None:
    # a mover gliding along x at y = 2.6 past a robot standing at (3, 2):
    # centre = (3 + 1.5 sin(phase), 2.6)
    mv = Mover(cx=3.0, cy=2.6, radius=0.15, range_x=1.5, range_y=0.0, speed=0.05)
    sim = _rays_sim(arena(movers=[mv]), 1, seed=0)
    sim.reset()
    a = math.asin(0.4)  # phase putting the mover 0.6 m along x
    cases = [
        # (phase, heading, the one lit cell or None)
        (math.pi / 2, 0.0, None),  # centre (4.5, 2.6): nearest surface 1.46 m away
        (-math.pi / 2, 0.0, None),  # centre (1.5, 2.6)
        (0.0, 0.0, 7),  # centre (3.0, 2.6): straight left, visible face 0.45 m off
        (a, 0.0, 8),  # centre (3.6, 2.6): ahead-left, surface 0.45..0.75 m along both axes
        (-a, 0.0, 6),  # centre (2.4, 2.6): behind-left
        (a, math.pi / 2, 2),  # facing +y, the mover at +x is ahead-right
        (a, math.pi, 0),  # facing -x, the mover at +x +y is behind-right
    ]
    for phase, heading, cell in cases:
        s = sense(sim, 3.0, 2.0, heading, phase=[phase])
        np.testing.assert_allclose(s.movers[0], mv.position(phase), atol=1e-12)
        np.testing.assert_allclose(sim._scratch.mocap_pos[0, :2], mv.position(phase), atol=1e-12)
        want = np.zeros(9)
        if cell is not None:
            want[cell] = 1.0
        np.testing.assert_array_equal(s.cells[0, BORDER], want, err_msg=f"phase {phase}")

    # sweep the mover in from +x: never lit while its nearest point is beyond R, always lit
    # (in cell 8, ahead-left) once it is 2 cm inside (a 14 cm arc, wider than the ray spacing)
    seen = False
    for phase in np.linspace(math.pi / 2, a, 200):
        x = 3.0 + 1.5 * math.sin(phase)
        gap = math.hypot(x - 3.0, 0.6) - mv.radius
        s = sense(sim, 3.0, 2.0, 0.0, phase=[phase])
        lit = np.flatnonzero(s.cells[0, BORDER])
        if gap > R:
            assert len(lit) == 0, (phase, gap)
        elif gap < R - 0.02:
            assert lit.tolist() == [8], (phase, gap, lit)
        seen |= len(lit) > 0
    assert seen


# --------------------------------------------------------------------- fan density


@cache
def _fan_grids(name: str, n: int = 300, seed: int = 0):
    """Border grids of the default fan and of the dense fan for n random free poses, and the
    border cell (-1 for none) of every dense-fan ray."""
    maze = paper_maze(name)
    poses, phases = free_poses(maze, n, seed)
    coarse, dense = _sim(name, N_RAYS), _sim(name, DENSE)
    g0, g1 = np.zeros((n, 9)), np.zeros((n, 9))
    pts = np.zeros((n, DENSE, 2))
    for i, (pose, ph) in enumerate(zip(poses, phases, strict=True)):
        g0[i] = sense(coarse, *pose, phase=ph).cells[0, BORDER]
        g1[i] = sense(dense, *pose, phase=ph).cells[0, BORDER]
        pts[i] = dense._points[0]
    # one encode per ray: the cell each dense-fan hit point falls in
    per = cells.encode_batch(
        np.repeat(poses, DENSE, 0), np.zeros(n * DENSE), maze.goal, pts.reshape(-1, 1, 2)
    )[:, BORDER]
    ray_cell = np.where(per.any(1), per.argmax(1), -1).reshape(n, DENSE)
    return g0, g1, ray_cell


@pytest.mark.parametrize("name", ["smaze", "dynamic", "zigzag"])
def test_default_fan_misses_only_slivers(name: str) -> None:
    """The default fan is every (DENSE / N_RAYS)-th ray of the dense one, so it can only miss
    cells the dense fan lights, and only cells whose visible part subtends less than one
    default ray spacing (a cell holding a run of DENSE / N_RAYS consecutive dense rays contains
    a default ray)."""
    assert DENSE % N_RAYS == 0
    step = DENSE // N_RAYS
    g0, g1, ray_cell = _fan_grids(name)
    assert (g0 <= g1).all(), "the default fan lit a cell the dense fan did not"
    for i in range(len(g0)):
        for c in np.flatnonzero(g1[i] != g0[i]):
            inside = np.concatenate([ray_cell[i], ray_cell[i, :step]]) == c
            run = np.convolve(inside, np.ones(step, dtype=int), "valid").max()
            assert run < step, f"pose {i}: cell {c} spans {run} dense rays but was missed"
    rate = (g0 == g1).all(1).mean()
    print(f"{name}: default fan ({N_RAYS} rays) == {DENSE}-ray fan for {rate:.1%} of poses")


# --------------------------------------------------------------------- independent ray caster

SECTIONS = 128
"""Facets of the trimesh mover cylinders: an inscribed polygon, at most r (1 - cos(pi / 128)),
i.e. 45 um (r = 0.15 m) or 60 um (r = 0.2 m), inside MuJoCo's exact circle."""


def _first_hit(mesh, origins: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """Distance to the first hit of each ray on ``mesh`` (inf for none), by trimesh's own
    ray-triangle intersector (rtree-accelerated, float64)."""
    from trimesh.ray.ray_triangle import RayMeshIntersector

    t = np.full(len(origins), np.inf)
    if not len(origins):
        return t
    _, ray, loc = RayMeshIntersector(mesh).intersects_id(
        origins, dirs, return_locations=True, multiple_hits=False
    )
    t[ray] = np.einsum("ij,ij->i", loc - origins[ray], dirs[ray])
    return t


@cache
def _compare_trimesh(name: str, n: int, seed: int, sections: int):
    """MuJoCo-derived vs trimesh-derived border grids and ray distances for n free poses."""
    trimesh = pytest.importorskip("trimesh")
    pytest.importorskip("rtree")
    maze = paper_maze(name)
    sim = _sim(name)
    poses, phases = free_poses(maze, n, seed)
    k = sim.border.fan.n_rays
    mj_grid = np.zeros((n, 9))
    mj_t = np.zeros((n, k))
    movers = np.zeros((n, len(maze.movers), 2))
    for i, (pose, ph) in enumerate(zip(poses, phases, strict=True)):
        s = sense(sim, *pose, phase=ph)
        mj_grid[i] = s.cells[0, BORDER]
        mj_t[i] = np.hypot(*(sim._points[0] - pose[:2]).T)
        movers[i] = s.movers
    mj_t = np.where(np.isnan(mj_t), np.inf, mj_t)

    # the same rays, built here: from the centre at SENSOR_HEIGHT, ray j at heading + j 2 pi / k
    ang = poses[:, 2:3] + np.arange(k) * (2 * np.pi / k)
    dirs = np.stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)], -1).reshape(-1, 3)
    org = np.repeat(np.column_stack([poses[:, :2], np.full(n, SENSOR_HEIGHT)]), k, 0)
    boxes = []
    for w in maze.walls:
        b = trimesh.creation.box(extents=[w.x1 - w.x0, w.y1 - w.y0, WALL_HEIGHT])
        b.apply_translation([(w.x0 + w.x1) / 2, (w.y0 + w.y1) / 2, WALL_HEIGHT / 2])
        boxes.append(b)
    t = _first_hit(trimesh.util.concatenate(boxes), org, dirs)
    for j, mv in enumerate(maze.movers):
        # one cylinder mesh per mover, at the origin: the rays are moved instead of the mesh,
        # and only rays starting within R + radius of the mover can hit it within R
        cyl = trimesh.creation.cylinder(radius=mv.radius, height=MOVER_HEIGHT, sections=sections)
        cyl.apply_translation([0.0, 0.0, MOVER_HEIGHT / 2])
        rel = org.copy()
        rel[:, :2] -= np.repeat(movers[:, j], k, 0)
        near = np.flatnonzero(np.hypot(rel[:, 0], rel[:, 1]) < R + mv.radius + 0.01)
        t[near] = np.minimum(t[near], _first_hit(cyl, rel[near], dirs[near]))
    t = t.reshape(n, k)
    tm_grid = np.zeros((n, 9))
    for i in range(n):
        d = np.where(t[i] <= R, t[i], np.nan)
        pts = poses[i, :2] + d[:, None] * dirs.reshape(n, k, 3)[i, :, :2]
        tm_grid[i] = cells.encode(poses[i], 0.0, maze.goal, pts)[BORDER]
    return poses, movers, mj_grid, tm_grid, mj_t, t


def _facet_cause(
    maze: Maze,
    movers: np.ndarray,
    pose: np.ndarray,
    a: float,
    t_mj: float,
    t_tm: float,
    sections: int,
) -> str | None:
    """Why the two casts of one ray (direction ``a``) differ, or None if a mover's facets cannot
    explain it. MuJoCo's cylinder is exact; trimesh's polygon lies between the circles of radius
    r cos(pi / sections) and r, so its hit lies between those two circles' hits, or the ray
    misses it where it passes outside the inner circle."""
    u = np.array([math.cos(a), math.sin(a)])
    for m, c in zip(maze.movers, movers, strict=True):
        rel = c - pose[:2]
        along = float(rel @ u)
        perp = abs(float(rel[0] * u[1] - rel[1] * u[0]))
        if perp > m.radius + 1e-9 or along <= 0:
            continue
        t_lo = along - math.sqrt(max(m.radius**2 - perp**2, 0.0))
        r_in = m.radius * math.cos(math.pi / sections)
        t_hi = along - math.sqrt(r_in**2 - perp**2) if perp <= r_in else math.inf
        mj_ok = abs(t_mj - t_lo) < 1e-9 or (t_mj == math.inf and t_lo > R - 1e-9)
        if mj_ok and t_lo - 1e-9 <= t_tm <= t_hi + 1e-9:
            if (t_lo <= R) == (t_tm <= R):
                return "mover facet offset"
            if perp > r_in:
                return "ray grazing a mover's rim"
            return "mover hit within a facet's depth of R"
    return None


def _check_trimesh(
    name: str, n: int, seed: int = 1, sections: int = SECTIONS, min_agree: float = 0.99
) -> None:
    """Every wall hit agrees to 1e-9 m, every other difference is a mover facet, and the border
    grids agree for >= ``min_agree`` of the poses (every grid difference traced to its rays)."""
    maze = paper_maze(name)
    poses, movers, mj_grid, tm_grid, mj_t, tm_t = _compare_trimesh(name, n, seed, sections)
    k = mj_t.shape[1]
    in_mj, in_tm = mj_t <= R, tm_t <= R
    differ = (in_mj != in_tm) | (in_mj & in_tm & (np.abs(mj_t - tm_t) > 1e-9))
    causes: dict[tuple[int, int], str] = {}
    for i, j in zip(*np.nonzero(differ), strict=True):
        a = poses[i, 2] + j * 2 * np.pi / k
        cause = _facet_cause(maze, movers[i], poses[i], a, mj_t[i, j], tm_t[i, j], sections)
        assert cause, f"{name}: pose {poses[i]} ray {j}: mujoco {mj_t[i, j]} trimesh {tm_t[i, j]}"
        causes[int(i), int(j)] = cause
    bad = np.flatnonzero((mj_grid != tm_grid).any(1))
    tally = {c: list(causes.values()).count(c) for c in sorted(set(causes.values()))}
    print(
        f"\n{name}: {n} poses x {k} rays, {sections}-facet movers: border grids agree for "
        f"{1 - len(bad) / n:.2%}; rays that differ (> 1e-9 m or hit / no hit): {tally or 0}"
    )
    for i in bad:
        # the rays that put a point in a different cell (or in none)
        a = poses[i, 2] + np.arange(k) * 2 * np.pi / k
        u = np.column_stack([np.cos(a), np.sin(a)])
        cell = []
        for t in (mj_t[i], tm_t[i]):
            pts = poses[i, :2] + np.where(t <= R, t, np.nan)[:, None] * u
            per = cells.encode_batch(
                np.repeat(poses[i : i + 1], k, 0), np.zeros(k), maze.goal, pts[:, None]
            )[:, BORDER]
            cell.append(np.where(per.any(1), per.argmax(1), -1))
        why = []
        for j in np.flatnonzero(cell[0] != cell[1]):
            c = causes[i, j]
            if c == "mover facet offset":
                c = "mover facet offset across a cell boundary"
            why.append((int(j), round(float(mj_t[i, j]), 5), round(float(tm_t[i, j]), 5), c))
        print(
            f"  pose {np.round(poses[i], 4)}: mujoco {mj_grid[i].astype(int)} "
            f"trimesh {tm_grid[i].astype(int)}; rays (index, mujoco t, trimesh t, cause) {why}"
        )
        assert why, "a border grid differs though every ray lands in the same cell"
    assert 1 - len(bad) / n >= min_agree


@pytest.mark.parametrize("name", ["smaze", "dynamic", "zigzag"])
def test_fan_matches_trimesh_ray_caster(name: str) -> None:
    _check_trimesh(name, 1000)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["dynamic", "zigzag"])
def test_fan_matches_coarse_trimesh_movers(name: str) -> None:
    """With 16-facet movers (up to 3 mm inside the circle) the casts differ often enough to
    exercise the tracing of every difference to a facet (grids agree for ~99.0% of the poses
    in dynamic, ~99.6% in zigzag)."""
    _check_trimesh(name, 3000, seed=2, sections=16, min_agree=0.98)


@pytest.mark.parametrize("name", ["smaze", "zigzag"])
def test_radar_equals_mujoco_rangefinders_on_the_radar_sites(name: str) -> None:
    """The radar cast once per control step reads what MuJoCo rangefinders on the robot's 8
    radar sites read (the sensors are added to a copy of the world for the comparison)."""
    import mujoco

    from neatnc_mj.world.mjcf import build_spec

    maze = paper_maze(name)
    spec = build_spec(maze)
    for k in range(8):
        spec.add_sensor(
            name=f"rf{k}",
            type=mujoco.mjtSensor.mjSENS_RANGEFINDER,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=f"robot/ray{k}",
            intprm=[1, 0, 0],  # the distance (XML's default data="dist")
        )
    m = spec.compile()
    d = mujoco.MjData(m)
    sim = Simulator(maze, 1, seed=0)
    sim.reset()
    poses, phases = free_poses(maze, 200, seed=4)
    adr = [m.sensor_adr[m.sensor(f"rf{k}").id] for k in range(8)]
    for pose, ph in zip(poses, phases, strict=True):
        s = sense(sim, *pose, phase=ph)
        d.qpos[:3] = [pose[0], pose[1], 0.0]
        d.qpos[3:7] = [math.cos(pose[2] / 2), 0, 0, math.sin(pose[2] / 2)]
        if len(maze.movers):
            d.mocap_pos[:, :2] = sim.mover_positions(ph)
            d.mocap_pos[:, 2] = MOVER_HEIGHT / 2
        mujoco.mj_forward(m, d)
        raw = d.sensordata[adr]
        want = np.where((raw < 0) | (raw > 1.0), 1.0, raw)
        np.testing.assert_allclose(s.radar[0], want, atol=1e-9)
