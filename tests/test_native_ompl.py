"""The native OMPL worker's C++ grid checker agrees with the kit's GridMap (benchmarks/native_ompl.py).

Points: the worker's state check must equal `GridMap.is_free` exactly (same cell rule, same clearance).
Motions: by default the worker samples every 0.1 cell (OMPL's DiscreteMotionValidator), so it must pass every
segment the kit's exact supercover check passes, and give the verdict of that sampling rule evaluated
on `GridMap.is_free`; segments that clip a land corner by less than a sample step show where the two
checks part. Its "exact" motion check must equal `GridMap.segments_free`. Skipped where the worker is not built.
"""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("native_ompl", ROOT / "benchmarks" / "native_ompl.py")
native_ompl = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(native_ompl)

pytestmark = pytest.mark.skipif(not native_ompl.worker_built(),
                                reason=f"native OMPL worker not built: {native_ompl.BUILD_HINT}")


@pytest.fixture(scope="module", params=[0.0, 60.0], ids=["clearance0", "clearance60"])
def problem_and_file(request, tmp_path_factory):
    problem = native_ompl.problem_for("chonchi", clearance=request.param)
    path = tmp_path_factory.mktemp("grid") / "chonchi.grid"
    return problem, native_ompl.write_grid(problem, path)


def sampled_motion_free(grid, clearance, a, b):
    """OMPL's discrete motion check on the kit's point rule: b, then a + (b - a) j / n for j = 1..n-1."""
    step = 0.1 * grid.resolution
    out = np.empty(len(a), dtype=bool)
    for i, (p, q) in enumerate(zip(a, b)):
        n = max(int(np.ceil(np.hypot(*(q - p)) / step)), 1)
        pts = np.vstack([p, q, p + (q - p) * (np.arange(1, n)[:, None] / n)])
        out[i] = grid.is_free(pts, clearance).all()
    return out


def test_points_agree_with_is_free(problem_and_file):
    problem, grid_file = problem_and_file
    grid, rng = problem.grid, np.random.default_rng(1)
    inside = rng.random((3000, 2)) * (grid.width, grid.height)
    edges = rng.integers(0, grid.shape[1], (500, 2)) * grid.resolution  # exactly on cell corners
    outside = np.array([[-1e-6, 5000.0], [grid.width, 5000.0], [5000.0, grid.height], [5000.0, -0.5]])
    points = np.vstack([inside, edges, outside])
    native, _ = native_ompl.native_check(grid_file, points=points)
    expected = grid.is_free(points, problem.clearance)
    assert expected.any() and not expected.all()  # the sample sees both water and land
    np.testing.assert_array_equal(native, expected)


def test_motions_agree_with_the_sampling_rule_and_the_exact_check(problem_and_file):
    problem, grid_file = problem_and_file
    grid, rng = problem.grid, np.random.default_rng(2)
    a = grid.sample_free(2500, rng, problem.clearance)
    b = a + rng.normal(scale=4 * grid.resolution, size=a.shape)  # short motions, many crossing a shore
    _, native = native_ompl.native_check(grid_file, segments=np.hstack([a, b]))
    exact = grid.segments_free(a, b, problem.clearance)
    assert 0.2 < exact.mean() < 0.98  # both verdicts occur often
    assert native[exact].all(), "a segment free by the exact supercover check must pass the sampled check"
    np.testing.assert_array_equal(native, sampled_motion_free(grid, problem.clearance, a, b))


def corner_cuts(grid, clearance, rng, n=300):
    """Segments from a blocked cell's west neighbour to its north neighbour that clip the cell's north-west
    corner by d < 0.05 cell: the exact check refuses them all; samples 0.1 cell apart mostly miss the clip."""
    b = grid.blocked(clearance)
    corner = b[1:, 1:] & ~b[1:, :-1] & ~b[:-1, 1:] & ~b[:-1, :-1]  # cell (r, c) blocked, W, N and NW free
    rows, cols = np.nonzero(corner)
    pick = rng.choice(len(rows), size=min(n, len(rows)), replace=False)
    r, c = rows[pick] + 1, cols[pick] + 1
    res = grid.resolution
    x0, top = c * res, (grid.shape[0] - r) * res  # the cell's west edge and north edge in metres
    d = rng.uniform(0.005, 0.05, len(r)) * res
    a = np.column_stack([x0 + d - 0.5 * res, top - 0.5 * res])
    return a, a + 1.0 * res


def test_corner_cuts_pass_the_sampled_check_only_where_the_samples_miss(problem_and_file):
    problem, grid_file = problem_and_file
    grid, rng = problem.grid, np.random.default_rng(3)
    a, b = corner_cuts(grid, problem.clearance, rng)
    _, native = native_ompl.native_check(grid_file, segments=np.hstack([a, b]))
    assert not grid.segments_free(a, b, problem.clearance).any()
    assert grid.is_free(a, problem.clearance).all() and grid.is_free(b, problem.clearance).all()
    np.testing.assert_array_equal(native, sampled_motion_free(grid, problem.clearance, a, b))
    assert 0.5 < native.mean() < 1.0  # the sampled check lets most corner cuts through, not all


def test_exact_motion_check_equals_segments_free(problem_and_file):
    problem, grid_file = problem_and_file
    grid, rng = problem.grid, np.random.default_rng(4)
    a = grid.sample_free(2000, rng, problem.clearance)
    b = a + rng.normal(scale=12 * grid.resolution, size=a.shape)
    ca, cb = corner_cuts(grid, problem.clearance, rng)
    grid_line = np.round(a / grid.resolution)[:200] * grid.resolution  # start exactly on grid corners
    a, b = np.vstack([a, ca, grid_line]), np.vstack([b, cb, grid_line + (3 * grid.resolution, grid.resolution)])
    _, native = native_ompl.native_check(grid_file, segments=np.hstack([a, b]), motion="exact")
    expected = grid.segments_free(a, b, problem.clearance) & grid.is_free(a, problem.clearance)
    assert 0.2 < expected.mean() < 0.98
    np.testing.assert_array_equal(native, expected)


@pytest.mark.parametrize("planner", ["BITstar", "ABITstar"])
def test_a_block_of_seeds_in_one_process_routes_each_seed_as_its_own_process(tmp_path, planner):
    """`worker plans` (the benchmark's blocks: one process, a discarded warm-up, then the seeds) reseeds OMPL for
    every run: each seed's first route is the one a process of its own finds, and differs between seeds."""
    problem = native_ompl.problem_for("chonchi")
    grid_file = native_ompl.write_grid(problem, tmp_path / "chonchi.grid")
    seeds = [0, 1, 2, 3]
    block = native_ompl.run_native_block(grid_file, planner, seeds, 0.02, warm_up=9)
    alone = [native_ompl.run_native(grid_file, planner, seed, 0.02) for seed in seeds]
    assert len(block) == len(seeds) and all(run["seed"] == seed for run, seed in zip(block, seeds))
    firsts = [run["history"][0] for run in block]
    assert [c for _, c in firsts] == [run["history"][0][1] for run in alone]
    assert len({c for _, c in firsts}) > 1  # the seeds' routes differ
