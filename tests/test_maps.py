"""GridMap: frame, exact segment checks, rays, sampling, connectivity, file round trips, errors."""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rivernav import GridMap, RivernavError, load_map
from rivernav.maps import bundled_map_names, read_map, write_map


def random_island_map(seed: int, size: int = 40, resolution: float = 5.0) -> GridMap:
    """A small map with scattered rectangular islands: many corners for segments to clip."""
    rng = np.random.default_rng(seed)
    occ = np.zeros((size, size), dtype=bool)
    for _ in range(12):
        r, c = rng.integers(0, size, 2)
        h, w = rng.integers(1, 6, 2)
        occ[r : r + h, c : c + w] = True
    occ[size // 2, size // 2] = False
    return GridMap.from_array(occ, resolution, name=f"islands{seed}")


def fine_sampler_free(grid: GridMap, a: np.ndarray, b: np.ndarray, clearance: float, step: float) -> np.ndarray:
    """Independent check: is_free at points every `step` metres along each segment."""
    out = np.empty(len(a), dtype=bool)
    for i in range(len(a)):
        n = max(2, int(np.ceil(np.linalg.norm(b[i] - a[i]) / step)) + 1)
        pts = a[i] + np.linspace(0, 1, n)[:, None] * (b[i] - a[i])
        out[i] = grid.is_free(pts, clearance).all()
    return out


def test_frame_round_trip_and_orientation():
    occ = np.zeros((4, 6), dtype=bool)
    occ[0, 0] = True  # north-west corner cell
    grid = GridMap.from_array(occ, 10.0)
    assert grid.width == 60 and grid.height == 40
    np.testing.assert_allclose(grid.cell_to_world([(0, 0)]), [[5.0, 35.0]])
    assert not grid.is_free([(5.0, 35.0)])[0] and grid.is_free([(5.0, 5.0)])[0]
    cells = np.array([(r, c) for r in range(4) for c in range(6)])
    np.testing.assert_array_equal(grid.world_to_cell(grid.cell_to_world(cells)), cells)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), clearance=st.sampled_from([0.0, 4.0, 7.5, 12.0]))
def test_segment_reported_free_is_never_blocked_under_fine_sampling(seed, clearance):
    grid = random_island_map(seed % 50)
    rng = np.random.default_rng(seed)
    a = rng.uniform(0, grid.width, (300, 2))
    b = a + rng.normal(0, 40, (300, 2))
    free = grid.segments_free(a, b, clearance)
    sampled = fine_sampler_free(grid, a, b, clearance, step=grid.resolution / 50)
    # Exact supercover: whatever a fine sampler finds blocked must be reported blocked...
    assert not np.any(free & ~sampled)
    # ...and it is not a trivially pessimistic check: it agrees with the sampler almost everywhere.
    assert np.mean(free == sampled) > 0.97


def test_segment_grazing_a_land_corner_is_blocked():
    occ = np.zeros((10, 10), dtype=bool)
    occ[4, 4] = True  # cell spans x in [40, 50), y in [50, 60)
    grid = GridMap.from_array(occ, 10.0)
    # Passes through the cell's corner point (40, 50) exactly, and one just inside it.
    a, b = np.array([[30.0, 40.0], [30.0, 41.0]]), np.array([[50.0, 60.0], [50.0, 61.0]])
    assert not grid.segments_free(a, b).any()
    # Parallel to the cell's west edge, 1 mm outside it: free.
    assert grid.segments_free([(39.999, 0.0)], [(39.999, 99.0)])[0]


def test_clearance_inflates_by_distance():
    occ = np.zeros((20, 20), dtype=bool)
    occ[:, 0] = True  # a western bank
    grid = GridMap.from_array(occ, 10.0)
    x = np.arange(5.0, 200.0, 10.0)
    pts = np.column_stack((x, np.full_like(x, 100.0)))
    np.testing.assert_allclose(grid.clearance(pts), np.maximum(0, np.arange(20) * 10.0))
    assert list(grid.is_free(pts, clearance=30.0)[:5]) == [False, False, False, False, True]


def brute_ray(grid: GridMap, p, heading, max_range, step=0.01):
    ts = np.arange(0, max_range, step)
    pts = p + ts[:, None] * np.array([np.cos(heading), np.sin(heading)])
    hit = ~grid.is_free(pts)
    return ts[np.argmax(hit)] if hit.any() else max_range


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_rays_equal_brute_force_marching(seed):
    grid = random_island_map(seed % 50)
    rng = np.random.default_rng(seed)
    pts = grid.sample_free(10, rng)
    heads = rng.uniform(-np.pi, np.pi, (10, 8))
    got = grid.ray_distances(pts, heads, max_range=60.0)
    want = np.array([[brute_ray(grid, pts[i], h, 60.0) for h in heads[i]] for i in range(10)])
    np.testing.assert_allclose(got, want, atol=0.011)


def test_ray_from_land_is_zero_and_open_water_is_capped():
    occ = np.zeros((50, 50), dtype=bool)
    occ[:, 40:] = True
    grid = GridMap.from_array(occ, 1.0)
    d = grid.ray_distances([(10.5, 25.0), (45.0, 25.0)], [[0.0, np.pi / 2], [0.0, 0.0]], max_range=20.0)
    np.testing.assert_allclose(d, [[20.0, 20.0], [0.0, 0.0]])
    np.testing.assert_allclose(grid.ray_distances([(30.5, 25.0)], [0.0], max_range=20.0), [9.5])


def test_sample_free_is_uniform_over_water_and_seeded():
    grid = load_map("river_bend")
    a = grid.sample_free(20_000, np.random.default_rng(1), clearance=20.0)
    b = grid.sample_free(20_000, np.random.default_rng(1), clearance=20.0)
    np.testing.assert_array_equal(a, b)
    assert grid.is_free(a, clearance=20.0).all()
    # Uniform over water: the share landing in the west half matches the west half's share of free cells.
    free = ~grid.blocked(20.0)
    west_share = free[:, : grid.shape[1] // 2].sum() / free.sum()
    assert abs(np.mean(a[:, 0] < grid.width / 2) - west_share) < 0.02


def test_connected_respects_barriers_and_clearance():
    occ = np.zeros((30, 30), dtype=bool)
    occ[:, 15] = True
    occ[14:16, 15] = False  # a 2-cell gap in the wall
    grid = GridMap.from_array(occ, 10.0)
    west, east = (50.0, 150.0), (250.0, 150.0)
    assert grid.connected([west], [east])[0]
    assert not grid.connected([west], [east], clearance=15.0)[0]  # the gap is too narrow for 15 m


@pytest.mark.parametrize("name", ["river_bend", "meander"])
def test_synthetic_maps_have_connected_default_endpoints(name):
    grid = load_map(name)
    assert grid.connected([grid.default_start], [grid.default_goal], clearance=2 * grid.resolution)[0]
    assert np.hypot(*np.subtract(grid.default_goal, grid.default_start)) > 0.5 * grid.width


def test_file_round_trip_and_no_silent_overwrite(tmp_path):
    grid = random_island_map(3)
    path = write_map(grid, tmp_path / "isl.npz", source="test")
    again = load_map(path)
    np.testing.assert_array_equal(again.occupancy, grid.occupancy)
    assert again.resolution == grid.resolution and again.provenance["source"] == "test"
    with pytest.raises(RivernavError, match="overwrite=True"):
        write_map(grid, path)


def test_corrupt_and_mismatched_files_are_refused(tmp_path):
    path = write_map(random_island_map(4), tmp_path / "m.npz")
    meta = json.loads(path.with_suffix(".json").read_text())
    meta["shape"] = [41, 40]
    path.with_suffix(".json").write_text(json.dumps(meta))
    with pytest.raises(RivernavError, match="says"):
        read_map(path)
    meta["shape"] = [40, 40]
    meta["sha256"] = "0" * 64
    path.with_suffix(".json").write_text(json.dumps(meta))
    with pytest.raises(RivernavError, match="sha256"):
        read_map(path)
    path.write_bytes(path.read_bytes()[:30])
    with pytest.raises(RivernavError, match="corrupt"):
        read_map(path)


def test_bad_input_errors_name_the_problem():
    grid = load_map("river_bend")
    with pytest.raises(RivernavError, match="river_bend"):
        load_map("no_such_river")
    assert "river_bend" in bundled_map_names()
    with pytest.raises(RivernavError, match="outside"):
        grid.validate_point((-5.0, 10.0), "start")
    with pytest.raises(RivernavError, match="on land"):
        grid.validate_point((1990.0, 1990.0), "goal")
    with pytest.raises(RivernavError, match="clearance"):
        grid.is_free([(50.0, 1200.0)], clearance=-1.0)
    with pytest.raises(RivernavError, match="same number"):
        grid.segments_free(np.zeros((3, 2)), np.zeros((2, 2)))
    with pytest.raises(RivernavError, match="2-D"):
        GridMap.from_array(np.zeros(10), 1.0)
    with pytest.raises(RivernavError, match="resolution"):
        GridMap.from_array(np.zeros((5, 5)), -1.0)


@pytest.mark.parametrize("clearance", [0.0, 25.0, 50.0, 120.0])
def test_extra_land_blocks_exactly_the_cells_of_the_merged_map(clearance):
    """A replan's map (vessels stamped in) blocks what a map built from the merged occupancy blocks."""
    from rivernav.maps import load_map

    grid = load_map("achao")
    rng = np.random.default_rng(int(clearance))
    for _ in range(4):
        extra = np.zeros(grid.shape, dtype=bool)
        for r, c in zip(rng.integers(0, grid.shape[0], 6), rng.integers(0, grid.shape[1], 6)):
            extra[max(r - 2, 0): r + 3, max(c - 2, 0): c + 3] = True  # discs near the edges too
        fast = grid.with_extra_land(extra)
        slow = GridMap(grid.occupancy | extra, grid.resolution)
        np.testing.assert_array_equal(fast.occupancy, slow.occupancy)
        np.testing.assert_array_equal(fast.blocked(clearance), slow.blocked(clearance))
        np.testing.assert_array_equal(fast.distance_field, slow.distance_field)  # still exact if asked for


@pytest.mark.parametrize("clearance", [0.0, 25.0, 50.0, 120.0])
def test_a_few_points_on_a_replan_map_are_judged_as_its_blocked_cells_judge_them(clearance):
    """`is_free` of a few points on a map with extra land (asked per point, no whole-map mask) equals the mask's
    answer, for points in, beside and far from the extra cells, on land and off the map."""
    from rivernav.maps import load_map

    grid = load_map("achao")
    rng = np.random.default_rng(7 + int(clearance))
    for _ in range(6):
        extra = np.zeros(grid.shape, dtype=bool)
        centres = list(zip(rng.integers(0, grid.shape[0], 5), rng.integers(0, grid.shape[1], 5)))
        for r, c in centres:
            extra[max(r - 2, 0): r + 3, max(c - 2, 0): c + 3] = True
        offsets = ((1, -1), (0, 4), (3, 3), (-5, 0))  # inside a disc, beside it, off its corner, farther
        near = [grid.cell_to_world([[r + dr, c + dc]])[0] for r, c in centres for dr, dc in offsets]
        points = np.vstack([near, rng.uniform(-200, grid.width + 200, (6, 2))])
        for chunk in np.array_split(points, 2):  # 13 points each: both per point (<= 16)
            pointwise = grid.with_extra_land(extra).is_free(chunk, clearance)
            whole = ~grid.with_extra_land(extra).blocked(clearance)[tuple(np.clip(grid.world_to_cell(chunk), 0,
                                                                                  np.array(grid.shape) - 1).T)]
            whole &= grid.inside(chunk)
            np.testing.assert_array_equal(pointwise, whole)
        assert grid.with_extra_land(extra).is_free(points, clearance).any()  # not vacuous: some points are free


def test_extra_land_of_another_shape_is_one_clear_error():
    from rivernav.maps import load_map

    grid = load_map("achao")
    with pytest.raises(RivernavError, match="the map's shape"):
        grid.with_extra_land(np.zeros((3, 3), dtype=bool))
    assert grid.with_extra_land(np.zeros(grid.shape, dtype=bool)).blocked(50.0).sum() == grid.blocked(50.0).sum()
