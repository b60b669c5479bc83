"""Tests for neatnc_mj.physics.sensing.cells (navigation-cell encoding, Algorithm 1)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from neatnc_mj.physics.sensing.cells import (
    BORDER,
    HEAD,
    N_CELLS,
    PLACE,
    SPEED,
    encode,
    encode_batch,
)

FAR_GOAL = (100.0, 0.0)  # out of range, so the place grid stays empty


def border_hot(vec: np.ndarray) -> list[int]:
    """Indices of the set border cells."""
    return [int(i) for i in np.flatnonzero(vec[BORDER])]


def place_hot(vec: np.ndarray) -> list[int]:
    return [int(i) for i in np.flatnonzero(vec[PLACE])]


def to_world(pose: tuple[float, float, float], local: tuple[float, float]) -> tuple[float, float]:
    """Agent-frame point (ahead, left) -> world coordinates."""
    x, y, th = pose
    lx, ly = local
    return (x + lx * math.cos(th) - ly * math.sin(th), y + lx * math.sin(th) + ly * math.cos(th))


# --------------------------------------------------------------------------- constants / layout


def test_constants_and_output_shape() -> None:
    assert N_CELLS == 21
    assert slice(0, 9) == BORDER
    assert slice(9, 18) == PLACE
    assert slice(18, 20) == HEAD
    assert SPEED == 20
    v = encode((0.0, 0.0, 0.0), 0.0, FAR_GOAL, np.zeros((0, 2)))
    assert v.shape == (21,)
    assert v.dtype == np.float64


# --------------------------------------------------------------------------- border grid


@pytest.mark.parametrize(
    ("pose", "point", "index"),
    [
        ((0.0, 0.0, 0.0), (0.5, 0.0), 5),  # dead ahead
        ((0.0, 0.0, math.pi / 2), (0.0, 0.5), 5),  # facing +y, point at +y: still ahead
        ((0.0, 0.0, 0.0), (0.0, 0.5), 7),  # left
        ((0.0, 0.0, 0.0), (0.0, -0.5), 1),  # right
        ((0.0, 0.0, 0.0), (-0.5, 0.0), 3),  # behind
        ((0.0, 0.0, math.pi / 2), (-0.5, 0.0), 7),  # facing +y, -x world is to the left
        ((0.0, 0.0, math.pi), (-0.5, 0.0), 5),  # facing -x, -x world is ahead
        ((2.0, -1.0, -math.pi / 2), (2.0, -1.5), 5),  # facing -y, displaced agent
    ],
)
def test_single_obstacle_direction(
    pose: tuple[float, float, float], point: tuple[float, float], index: int
) -> None:
    v = encode(pose, 0.0, FAR_GOAL, [point])
    assert border_hot(v) == [index]
    assert v[BORDER].sum() == 1.0


@pytest.mark.parametrize("row", [0, 1, 2])
@pytest.mark.parametrize("col", [0, 1, 2])
def test_each_cell_centre(row: int, col: int) -> None:
    radius = 1.0
    d = 2.0 * radius / 3.0
    pose = (1.5, -2.0, 0.7)
    local = ((col - 1) * d, (row - 1) * d)  # centre of the cell in the agent frame
    point = to_world(pose, local)
    v = encode(pose, 0.0, FAR_GOAL, [point], radius=radius)
    assert border_hot(v) == [row * 3 + col]
    assert v[BORDER][row * 3 + col] == 1.0


def test_each_cell_centre_larger_radius() -> None:
    pose = (-3.0, 4.0, -2.2)
    radius = 2.5
    d = 2.0 * radius / 3.0
    pts = [to_world(pose, ((c - 1) * d, (r - 1) * d)) for r in range(3) for c in range(3)]
    v = encode(pose, 0.0, FAR_GOAL, pts, radius=radius)
    np.testing.assert_array_equal(v[BORDER], np.ones(9))


def test_beyond_radius_is_ignored() -> None:
    v = encode((0.0, 0.0, 0.0), 0.0, FAR_GOAL, [(1.01, 0.0), (0.0, -1.01), (-0.8, 0.8)])
    assert border_hot(v) == []


def test_exactly_at_radius_dead_ahead_is_clamped() -> None:
    # (R + R) / D = 3 -> col 3 by the formula, clamped to col 2.
    v = encode((0.0, 0.0, 0.0), 0.0, FAR_GOAL, [(1.0, 0.0)])
    assert border_hot(v) == [5]


def test_exactly_at_radius_left_is_clamped() -> None:
    v = encode((0.0, 0.0, 0.0), 0.0, FAR_GOAL, [(0.0, 1.0)])
    assert border_hot(v) == [7]


def test_exactly_at_radius_behind_and_right() -> None:
    assert border_hot(encode((0.0, 0.0, 0.0), 0.0, FAR_GOAL, [(-1.0, 0.0)])) == [3]
    assert border_hot(encode((0.0, 0.0, 0.0), 0.0, FAR_GOAL, [(0.0, -1.0)])) == [1]


def test_exactly_at_radius_displaced_agent() -> None:
    # R = 3, agent at (1, 2): point at (4, 2) is exactly 3 m ahead.
    v = encode((1.0, 2.0, 0.0), 0.0, FAR_GOAL, [(4.0, 2.0)], radius=3.0)
    assert border_hot(v) == [5]
    v = encode((1.0, 2.0, 0.0), 0.0, FAR_GOAL, [(4.0 + 1e-12, 2.0)], radius=3.0)
    assert border_hot(v) == []


def test_rounding_just_behind_radius_is_clamped_to_col_0() -> None:
    # A point R behind the agent built in world coordinates: rounding makes
    # (r_x + R) / D slightly negative (floor -> -1) although dx**2 + dy**2 <= R**2.
    pose = (0.7105868279698431, 1.8674317792658925, 0.3232127462705985)
    point = (-0.2376330704309726, 1.5498171947822028)
    dx, dy = point[0] - pose[0], point[1] - pose[1]
    assert dx * dx + dy * dy <= 1.0
    # Here r_x + R is about -1e-16 (with correctly rounded cos/sin); without the lower
    # clamp the formula would give col -1. Either way the point belongs in col 0.
    v = encode(pose, 0.0, FAR_GOAL, [point])
    assert border_hot(v) == [3]


@pytest.mark.parametrize(
    ("point", "index"),
    [
        ((1.0, 0.0), 5),  # r_x = +R/3 -> col 2
        ((-1.0, 0.0), 4),  # r_x = -R/3 -> col 1
        ((0.0, 1.0), 7),  # r_y = +R/3 -> row 2
        ((0.0, -1.0), 4),  # r_y = -R/3 -> row 1
        ((1.0, 1.0), 8),
        ((-1.0, -1.0), 4),
        ((-1.0 - 2.0**-50, 0.0), 3),  # just below the boundary -> col 0
        ((1.0 - 2.0**-50, 0.0), 4),  # just below the boundary -> col 1
    ],
)
def test_inner_boundary_goes_to_higher_cell(point: tuple[float, float], index: int) -> None:
    # R = 3: cell size D = 2, boundaries at r = -1 and r = +1, all exact in floating point.
    v = encode((0.0, 0.0, 0.0), 0.0, FAR_GOAL, [point], radius=3.0)
    assert border_hot(v) == [index]


def test_point_at_agent_position_is_centre() -> None:
    v = encode((0.3, -0.7, 1.234), 0.0, FAR_GOAL, [(0.3, -0.7)])
    assert border_hot(v) == [4]


def test_no_points() -> None:
    for pts in (np.zeros((0, 2)), [], np.empty((0, 2), dtype=np.float32)):
        v = encode((0.0, 0.0, 0.0), 0.1, FAR_GOAL, pts)
        np.testing.assert_array_equal(v[BORDER], np.zeros(9))
    vb = encode_batch(np.zeros((4, 3)), np.zeros(4), FAR_GOAL, np.zeros((4, 0, 2)))
    np.testing.assert_array_equal(vb[:, BORDER], np.zeros((4, 9)))


def test_nan_rows_are_ignored() -> None:
    nan = math.nan
    pts = [(nan, nan), (0.5, 0.0), (nan, nan), (nan, 0.0), (0.0, nan)]
    v = encode((0.0, 0.0, 0.0), 0.0, FAR_GOAL, pts)
    assert border_hot(v) == [5]
    v = encode((0.0, 0.0, 0.0), 0.0, FAR_GOAL, np.full((10, 2), nan))
    assert border_hot(v) == []
    assert np.isfinite(v).all()


def test_multiple_points_in_one_cell_give_one() -> None:
    pts = [(0.5, 0.0), (0.6, 0.1), (0.7, -0.1), (0.5, 0.0), (0.0, 0.5)]
    v = encode((0.0, 0.0, 0.0), 0.0, FAR_GOAL, pts)
    assert border_hot(v) == [5, 7]
    assert v[BORDER][5] == 1.0
    assert set(np.unique(v[BORDER]).tolist()) <= {0.0, 1.0}


def test_obstacles_do_not_touch_place_grid_and_goal_not_border() -> None:
    v = encode((0.0, 0.0, 0.0), 0.0, (0.5, 0.0), [(0.0, 0.5)])
    assert border_hot(v) == [7]
    assert place_hot(v) == [5]


# --------------------------------------------------------------------------- place grid / goal


def test_goal_in_range_sets_place_cell() -> None:
    pose = (1.0, 1.0, math.pi / 2)  # facing +y
    v = encode(pose, 0.0, (1.0, 1.5), [])  # 0.5 m ahead
    assert place_hot(v) == [5]
    v = encode(pose, 0.0, (1.5, 1.0), [])  # +x world is to the right
    assert place_hot(v) == [1]
    v = encode(pose, 0.0, (0.4, 0.4), [])  # behind-left when facing +y
    assert place_hot(v) == [6]
    assert border_hot(v) == []


def test_goal_at_radius_counts() -> None:
    v = encode((0.0, 0.0, 0.0), 0.0, (0.0, 1.0), [])
    assert place_hot(v) == [7]


def test_goal_out_of_range() -> None:
    v = encode((0.0, 0.0, 0.0), 0.0, (0.0, 1.5), [])
    np.testing.assert_array_equal(v[PLACE], np.zeros(9))
    np.testing.assert_allclose(v[HEAD], (1.0, 0.0), atol=1e-12)  # still to the left


def test_goal_at_agent_position() -> None:
    th = 0.8
    v = encode((2.0, 3.0, th), 0.0, (2.0, 3.0), [])
    assert place_hot(v) == [4]
    # atan2(0, 0) = 0, so a = -theta.
    np.testing.assert_allclose(v[HEAD], (math.sin(-th), math.cos(-th)), atol=1e-15)


@pytest.mark.parametrize(
    ("pose", "goal", "expected"),
    [
        ((0.0, 0.0, 0.0), (5.0, 0.0), (0.0, 1.0)),  # ahead
        ((0.0, 0.0, 0.0), (0.0, 5.0), (1.0, 0.0)),  # left
        ((0.0, 0.0, 0.0), (0.0, -5.0), (-1.0, 0.0)),  # right
        ((0.0, 0.0, 0.0), (-5.0, 0.0), (0.0, -1.0)),  # behind
        ((0.0, 0.0, math.pi / 4), (3.0, 3.0), (0.0, 1.0)),  # ahead along the diagonal
        ((0.0, 0.0, math.pi / 4), (3.0, 0.0), (-math.sqrt(0.5), math.sqrt(0.5))),  # 45 deg right
        ((0.0, 0.0, math.pi / 4), (0.0, 3.0), (math.sqrt(0.5), math.sqrt(0.5))),  # 45 deg left
        ((1.0, 1.0, math.pi / 2), (1.0, -4.0), (0.0, -1.0)),  # facing +y, goal at -y: behind
        ((1.0, 1.0, -math.pi / 2), (6.0, 1.0), (1.0, 0.0)),  # facing -y, +x is to the left
        (
            (0.0, 0.0, 3.0),
            (-1.0, -1.0),
            (math.sin(-0.75 * math.pi - 3.0), math.cos(0.75 * math.pi + 3.0)),
        ),
    ],
)
def test_head_direction(
    pose: tuple[float, float, float], goal: tuple[float, float], expected: tuple[float, float]
) -> None:
    v = encode(pose, 0.0, goal, [])
    np.testing.assert_allclose(v[HEAD], expected, atol=1e-12)


# --------------------------------------------------------------------------- speed


@pytest.mark.parametrize(
    ("speed", "expected"),
    [(0.15, 0.5), (0.45, 1.0), (0.30, 1.0), (0.0, 0.0), (-0.1, 0.0), (0.06, 0.2)],
)
def test_speed_cell(speed: float, expected: float) -> None:
    v = encode((0.0, 0.0, 0.0), speed, FAR_GOAL, [])
    assert v[SPEED] == pytest.approx(expected, abs=1e-15)


def test_speed_cell_custom_vmax() -> None:
    v = encode((0.0, 0.0, 0.0), 0.25, FAR_GOAL, [], v_max=0.5)
    assert v[SPEED] == 0.5


# --------------------------------------------------------------------------- invariance / batch


def _near_boundary(local: np.ndarray, radius: float, eps: float = 1e-9) -> bool:
    """Whether any agent-frame point is within eps of R or of an inner cell boundary."""
    r = np.hypot(local[:, 0], local[:, 1])
    third = radius / 3.0
    near = np.abs(r - radius) < eps
    for b in (-third, third):
        near |= np.abs(local[:, 0] - b) < eps
        near |= np.abs(local[:, 1] - b) < eps
    return bool(near.any())


def _transform(pts: np.ndarray, phi: float, t: np.ndarray) -> np.ndarray:
    c, s = math.cos(phi), math.sin(phi)
    rot = np.array([[c, -s], [s, c]])
    return pts @ rot.T + t


def test_rigid_motion_invariance() -> None:
    rng = np.random.default_rng(12345)
    radius = 1.0
    checked = 0
    for _ in range(200):
        pose = np.array([*rng.uniform(-5, 5, 2), rng.uniform(-math.pi, math.pi)])
        k = int(rng.integers(0, 30))
        pts = pose[:2] + rng.uniform(-1.5 * radius, 1.5 * radius, (k, 2))
        goal = pose[:2] + rng.uniform(-1.5 * radius, 1.5 * radius, 2)
        c, s = math.cos(pose[2]), math.sin(pose[2])
        to_local = np.array([[c, s], [-s, c]])
        local = (np.vstack([pts, goal]) - pose[:2]) @ to_local.T
        if _near_boundary(local, radius):
            continue
        speed = float(rng.uniform(0, 0.4))
        ref = encode(pose, speed, goal, pts, radius=radius)

        phi = float(rng.uniform(-math.pi, math.pi))
        t = rng.uniform(-10, 10, 2)
        pose2 = np.array([*_transform(pose[None, :2], phi, t)[0], pose[2] + phi])
        got = encode(
            pose2, speed, _transform(goal[None], phi, t)[0], _transform(pts, phi, t), radius=radius
        )
        np.testing.assert_array_equal(got[:18], ref[:18])  # grids are exact
        np.testing.assert_allclose(got, ref, atol=1e-9)
        checked += 1
    assert checked > 100


def test_invariance_sees_all_cells() -> None:
    """Sanity check that the random invariance setup actually exercises many cells."""
    rng = np.random.default_rng(7)
    pose = np.array([1.0, 2.0, 0.3])
    pts = pose[:2] + rng.uniform(-1.0, 1.0, (500, 2))
    v = encode(pose, 0.0, FAR_GOAL, pts)
    np.testing.assert_array_equal(v[BORDER], np.ones(9))


def _random_batch(
    rng: np.random.Generator, n: int, k: int, radius: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    poses = np.column_stack([rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), rng.uniform(-4, 4, n)])
    speeds = rng.uniform(-0.1, 0.5, n)
    goal = rng.uniform(-2, 2, 2)
    points = poses[:, None, :2] + rng.uniform(-1.5 * radius, 1.5 * radius, (n, k, 2))
    points[rng.random((n, k)) < 0.3] = np.nan
    points[0, :, :] = np.nan  # one agent with no hits at all
    return poses, speeds, goal, points


@pytest.mark.parametrize(("n", "k", "radius"), [(50, 72, 1.0), (7, 3, 0.5), (5, 0, 1.0)])
def test_batch_equals_single(n: int, k: int, radius: float) -> None:
    rng = np.random.default_rng(n * 1000 + k)
    poses, speeds, goal, points = _random_batch(rng, n, k, radius)
    poses[1, :2] = goal  # goal at an agent's position
    batch = encode_batch(poses, speeds, goal, points, radius=radius)
    assert batch.shape == (n, N_CELLS)
    assert batch.dtype == np.float64
    for i in range(n):
        single = encode(poses[i], speeds[i], goal, points[i], radius=radius)
        assert np.array_equal(batch[i], single), i
    # Goal in range for some agents and not for others in this draw.
    assert 0 < batch[:, PLACE].sum() < n or n < 10


def test_batch_out_parameter() -> None:
    rng = np.random.default_rng(3)
    poses, speeds, goal, points = _random_batch(rng, 10, 20, 1.0)
    ref = encode_batch(poses, speeds, goal, points)
    out = np.full((10, N_CELLS), 7.0)  # stale content must be overwritten
    res = encode_batch(poses, speeds, goal, points, out=out)
    assert res is out
    assert np.array_equal(out, ref)
    # Reuse the same buffer with different inputs.
    poses2, speeds2, goal2, points2 = _random_batch(rng, 10, 20, 1.0)
    encode_batch(poses2, speeds2, goal2, points2, out=out)
    assert np.array_equal(out, encode_batch(poses2, speeds2, goal2, points2))


def test_batch_accepts_lists_and_float32() -> None:
    v = encode_batch(
        [[0.0, 0.0, 0.0], [0.0, 0.0, math.pi]],
        [0.15, 0.3],
        [0.5, 0.0],
        np.array([[[0.0, 0.5]], [[0.0, 0.5]]], dtype=np.float32),
    )
    assert border_hot(v[0]) == [7]
    assert border_hot(v[1]) == [1]
    assert place_hot(v[0]) == [5]
    assert place_hot(v[1]) == [3]


def _reference(
    pose: np.ndarray, speed: float, goal: np.ndarray, points: np.ndarray, radius: float
) -> np.ndarray:
    """Literal scalar transcription of Algorithm 1 (plus the clamping decision)."""
    x, y, th = (float(v) for v in pose)
    size = 2 * radius / 3
    vec = np.zeros(21)

    def cell(px: float, py: float) -> int | None:
        dx, dy = px - x, py - y
        if not math.hypot(dx, dy) <= radius:  # also False for NaN
            return None
        rx = dx * math.cos(-th) - dy * math.sin(-th)
        ry = dx * math.sin(-th) + dy * math.cos(-th)
        col = min(max(math.floor((rx + radius) / size), 0), 2)
        row = min(max(math.floor((ry + radius) / size), 0), 2)
        return row * 3 + col

    for px, py in points:
        i = cell(float(px), float(py))
        if i is not None:
            vec[i] = 1.0
    i = cell(float(goal[0]), float(goal[1]))
    if i is not None:
        vec[9 + i] = 1.0
    a = math.atan2(goal[1] - y, goal[0] - x) - th
    vec[18:20] = (math.sin(a), math.cos(a))
    vec[20] = min(max(speed / 0.30, 0.0), 1.0)
    return vec


def test_matches_scalar_reference() -> None:
    rng = np.random.default_rng(2024)
    radius = 0.8
    n, k = 40, 50
    poses, speeds, goal, points = _random_batch(rng, n, k, radius)
    goal = poses[5, :2] + (0.3, -0.2)  # in range for at least one agent
    batch = encode_batch(poses, speeds, goal, points, radius=radius)
    compared = 0
    for i in range(n):
        c, s = math.cos(poses[i, 2]), math.sin(poses[i, 2])
        rel = np.vstack([points[i], goal]) - poses[i, :2]
        local = rel @ np.array([[c, s], [-s, c]]).T
        if _near_boundary(local[~np.isnan(local).any(axis=1)], radius):
            continue  # scalar libm vs numpy could differ by an ulp right on a boundary
        ref = _reference(poses[i], float(speeds[i]), goal, points[i], radius)
        np.testing.assert_array_equal(batch[i, :18], ref[:18])
        np.testing.assert_allclose(batch[i, 18:], ref[18:], atol=1e-12)
        compared += 1
    assert compared > 30
    assert batch[:, BORDER].sum() > 100
    assert batch[:, PLACE].sum() >= 1


def test_dump_cell_does_not_leak_into_head() -> None:
    # Many ignored points (NaN and out of range) must not disturb the head cells.
    pts = np.vstack([np.full((5, 2), np.nan), [[5.0, 5.0], [0.0, -3.0]]])
    v = encode((0.0, 0.0, 0.0), 0.0, (0.0, -5.0), pts)
    np.testing.assert_allclose(v[HEAD], (-1.0, 0.0), atol=1e-12)
    assert border_hot(v) == []


def test_batch_non_contiguous_out_and_empty_batch() -> None:
    rng = np.random.default_rng(11)
    poses, speeds, goal, points = _random_batch(rng, 6, 9, 1.0)
    ref = encode_batch(poses, speeds, goal, points)
    big = np.full((6, 42), -1.0)
    out = big[:, ::2]  # (6, 21), not C-contiguous
    assert encode_batch(poses, speeds, goal, points, out=out) is out
    assert np.array_equal(out, ref)
    np.testing.assert_array_equal(big[:, 1::2], -1.0)  # nothing written outside out
    fortran = np.asfortranarray(np.zeros((6, 21)))
    encode_batch(poses, speeds, goal, points, out=fortran)
    assert np.array_equal(fortran, ref)
    empty = encode_batch(np.zeros((0, 3)), np.zeros(0), goal, np.zeros((0, 4, 2)))
    assert empty.shape == (0, 21)


# --------------------------------------------------------------------------- validation


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"pose": (0.0, 0.0)}, "pose"),
        ({"pose": np.zeros((1, 3))}, "pose"),
        ({"speed": [0.1, 0.2]}, "speed"),
        ({"goal": (0.0, 0.0, 0.0)}, "goal"),
        ({"points": np.zeros((3, 3))}, "points"),
        ({"points": np.zeros((1, 3, 2))}, "points"),
        ({"points": [1.0, 2.0]}, "points"),
        ({"radius": 0.0}, "radius"),
        ({"radius": -1.0}, "radius"),
        ({"radius": math.nan}, "radius"),
        ({"v_max": 0.0}, "v_max"),
        ({"v_max": -0.3}, "v_max"),
        ({"pose": (0.0, math.nan, 0.0)}, "pose"),
        ({"goal": (math.inf, 0.0)}, "goal"),
    ],
)
def test_encode_validation(kwargs: dict, match: str) -> None:
    args = {"pose": (0.0, 0.0, 0.0), "speed": 0.1, "goal": (1.0, 0.0), "points": np.zeros((2, 2))}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        encode(**args)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"poses": np.zeros((4, 2))}, "poses"),
        ({"poses": np.zeros(3)}, "poses"),
        ({"speeds": np.zeros(3)}, "speeds"),
        ({"speeds": np.zeros((4, 1))}, "speeds"),
        ({"goal": np.zeros((4, 2))}, "goal"),
        ({"points": np.zeros((3, 5, 2))}, "points"),
        ({"points": np.zeros((4, 5, 3))}, "points"),
        ({"points": np.zeros((4, 2))}, "points"),
        ({"out": np.zeros((4, 20))}, "out"),
        ({"out": np.zeros((4, 21), dtype=np.float32)}, "out"),
        ({"out": [[0.0] * 21] * 4}, "out"),
        ({"radius": 0.0}, "radius"),
        ({"v_max": 0.0}, "v_max"),
        ({"speeds": np.array([0.0, np.nan, 0.0, 0.0])}, "speeds"),
    ],
)
def test_batch_validation(kwargs: dict, match: str) -> None:
    args = {
        "poses": np.zeros((4, 3)),
        "speeds": np.zeros(4),
        "goal": np.zeros(2),
        "points": np.zeros((4, 5, 2)),
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        encode_batch(**args)
