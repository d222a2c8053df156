"""BIT*'s explicit setup phase (`BITStar.setup`, OMPL's `setup()` before `solve()`): it draws nothing, `setup` then
`plan` plans what `plan` alone plans, and another problem gets a search of its own."""

from __future__ import annotations

import numpy as np
import pytest

from rivernav import GridMap, load_map
from rivernav.energy import LengthCost
from rivernav.errors import RivernavError
from rivernav.planning import BITStar, Budget, PlanningProblem, Status
from rivernav.planning.meo_bitstar import MEOBITStar
from rivernav.planning.sampling import InformedSampler, first_draws

MAPS = ("achao", "chonchi", "calbuco")


@pytest.fixture(scope="module")
def problems():
    out = {}
    for name in MAPS:
        grid = load_map(name)
        out[name] = PlanningProblem(grid, grid.default_start, grid.default_goal)
    return out


def same_plan(a, b):
    assert a.solved and a.cost == b.cost and a.edges_checked == b.edges_checked and a.samples == b.samples
    np.testing.assert_array_equal(a.path, b.path)
    assert [c for _, c in a.cost_history] == [c for _, c in b.cost_history]


@pytest.mark.parametrize("name", MAPS)
@pytest.mark.parametrize("seed", [0, 1, 7])
def test_setup_then_plan_plans_what_plan_alone_plans(problems, name, seed):
    problem, budget = problems[name], Budget(batches=7)  # calbuco seed 1 routes in its 6th batch
    alone = BITStar(seed=seed).plan(problem, budget)
    planner = BITStar(seed=seed)
    planner.setup(problem)
    same_plan(planner.plan(problem, budget), alone)


def test_setup_then_plan_on_meo_bitstar_plans_what_plan_alone_plans(problems):
    problem = problems["calbuco"]
    alone = MEOBITStar(seed=2, workers=1).plan(problem, Budget(batches=4))
    planner = MEOBITStar(seed=2, workers=1)
    planner.setup(problem)
    same_plan(planner.plan(problem, Budget(batches=4)), alone)


def test_setup_draws_nothing_and_plan_builds_no_second_search(problems, monkeypatch):
    """The generator's state is untouched by setup (random draws belong to the planning clock), and plan after
    setup searches the search setup made."""
    problem = problems["chonchi"]
    rng = np.random.default_rng(4)
    before = rng.bit_generator.state
    planner = BITStar(seed=rng)
    planner.setup(problem)
    assert rng.bit_generator.state == before and planner.is_setup_for(problem)
    search = planner._search
    monkeypatch.setattr(planner, "_new_search", lambda p: pytest.fail("plan built a second search"))
    planner.setup(problem)  # again for the same problem: a no-op
    assert planner.plan(problem, Budget(batches=1)).solved and planner._search is search
    assert rng.bit_generator.state != before


def test_setup_for_one_problem_then_planning_another_sets_up_the_other(problems):
    """Planning a problem the planner was not set up for replaces the search (a re-setup): the result is a new
    planner's with that seed, and the first problem's setup is gone."""
    a, b = problems["achao"], problems["chonchi"]
    planner = BITStar(seed=5)
    planner.setup(a)
    same_plan(planner.plan(b, Budget(batches=2)), BITStar(seed=5).plan(b, Budget(batches=2)))
    assert planner.is_setup_for(b) and not planner.is_setup_for(a)
    planner.setup(a)  # and back: a fresh search of a, the seed's stream from its start
    same_plan(planner.plan(a, Budget(batches=2)), BITStar(seed=5).plan(a, Budget(batches=2)))


def test_setup_after_plan_keeps_the_search_so_plan_resumes_it(problems):
    problem = problems["achao"]
    planner = BITStar(seed=3)
    planner.plan(problem, Budget(batches=2))
    planner.setup(problem)
    resumed = planner.plan(problem, Budget(batches=2))
    assert resumed.batches == 4
    same_plan(resumed, BITStar(seed=3).plan(problem, Budget(batches=4)))


def test_setup_of_trivial_and_unreachable_problems_leaves_plan_to_answer(bend):
    """Neither needs a search: setup makes none, and plan answers as it does without setup."""
    occ = np.ones((20, 30), dtype=bool)
    occ[2:18, 2:13] = False
    occ[2:18, 17:28] = False
    ponds = GridMap.from_array(occ, 10.0, name="ponds")  # two ponds behind a land wall
    for problem, status in ((PlanningProblem(bend, bend.default_start, bend.default_start), Status.SOLVED),
                            (PlanningProblem(ponds, (50.0, 100.0), (220.0, 100.0)), Status.UNREACHABLE)):
        planner = BITStar(seed=0)
        planner.setup(problem)
        assert not planner.is_setup_for(problem) and planner.plan(problem, Budget(batches=1)).status is status


def test_sampler_without_a_generator_draws_its_probes_first_at_its_first_sample(bend):
    """rng=None at construction: the probe cells come from the first sample's generator, before its points, so
    the stream and the points equal those of a sampler given the generator when made."""
    args = (bend, 0.0, LengthCost(), bend.default_start, bend.default_goal)
    rng_a, rng_b = np.random.default_rng(9), np.random.default_rng(9)
    made_with = InformedSampler(*args, rng_a)
    later = InformedSampler(*args, None)
    with pytest.raises(RivernavError, match="probe cells"):
        later.prefilter()
    np.testing.assert_array_equal(later.sample(50, rng_b), made_with.sample(50, rng_a))
    np.testing.assert_array_equal(later._probe_cells, made_with._probe_cells)
    np.testing.assert_array_equal(later.prefilter(), made_with.prefilter())
    assert rng_a.bit_generator.state == rng_b.bit_generator.state


@pytest.mark.parametrize("water", [1, 2, 5, 31, 32, 33, 100, 1500])
def test_first_sample_draws_what_choice_then_the_sampling_round_draws(water):
    """A sampler made without a generator draws its probe cells and first points from one `rng.integers` call
    (`InformedSampler._first_sample`): the same probe cells, points and generator state as `rng.choice` for the
    probes followed by the sampling round, over seeds, sample sizes, water areas and generator states (a 32-bit
    half left over or not)."""
    occ = np.ones((40, 40), bool)
    occ.flat[np.random.default_rng(water).choice(occ.size, water, replace=False)] = False
    grid = GridMap.from_array(occ, 10.0, name="specks")
    free = grid.free_cells()
    start = goal = tuple(grid.cell_to_world(np.array([divmod(int(free[0]), 40)]))[0])
    for seed in range(40):
        for n in (1, 7, 200):
            rng_a, rng_b = np.random.default_rng(seed), np.random.default_rng(seed)
            for rng in (rng_a, rng_b):  # a used stream: after an odd number of 32-bit draws, or none
                rng.integers(0, 1000, size=seed % 3)
            made_with = InformedSampler(grid, 0.0, LengthCost(), start, goal, rng_a)  # rng.choice, then the round
            later = InformedSampler(grid, 0.0, LengthCost(), start, goal, None)
            np.testing.assert_array_equal(later.sample(n, rng_b), made_with.sample(n, rng_a))
            np.testing.assert_array_equal(later._probe_cells, made_with._probe_cells)
            assert rng_a.bit_generator.state == rng_b.bit_generator.state


@pytest.mark.parametrize("cells", [33, 100, 234_699, 2**31 + 1, 3 * 2**30, 2**32 - 2])
def test_first_draws_are_numpys_bounded_integers_from_the_same_stream(cells):
    """`sampling.first_draws` (Lemire's method on one call's 32-bit draws, drawing more after rejections) gives
    `rng.integers(0, highs)` for the first sample's bounds and leaves the generator where it leaves it; near
    2^31 cells about half of the 32-bit draws are rejected, so the refills are exercised."""
    for seed in range(60):
        rng_a, rng_b = np.random.default_rng(seed), np.random.default_rng(seed)
        for rng in (rng_a, rng_b):
            rng.integers(0, 1000, size=seed % 3)
        draw = 1 + seed % 50
        highs = np.concatenate((np.arange(cells - 31, cells + 1), np.arange(32, 1, -1), np.full(draw, cells)))
        np.testing.assert_array_equal(first_draws(rng_b, cells, draw), rng_a.integers(0, highs))
        assert rng_a.bit_generator.state == rng_b.bit_generator.state
