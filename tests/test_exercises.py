"""Every reference solution passes its check; plausible wrong answers fail it; the notebooks run headless.

The notebooks run in one shared `rivernav` kernel (reset between notebooks), once as shipped (every check
says "not attempted yet") and once with the reference solution swapped into the answer cell, so the
cells that only run after an answer are exercised too.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import nbformat
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rivernav.exercises import EXERCISES
from rivernav.exercises import ex1_informed_sampler as ex1
from rivernav.exercises import ex2_current_route as ex2
from rivernav.exercises import ex3_reward_term as ex3
from rivernav.exercises import ex5_scheduling as ex5
from rivernav.exercises.hints import LADDER
from rivernav.exercises.solutions import ex1_informed_sampler as sol1
from rivernav.exercises.solutions import ex2_current_route as sol2
from rivernav.exercises.solutions import ex3_reward_term as sol3
from rivernav.exercises.solutions import ex5_scheduling as sol5

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks" / "exercises"


@pytest.fixture(autouse=True)
def fresh_hints():
    """Every test starts at the first hint tier, as a student's first run does."""
    LADDER.reset()


def stub(*args, **kwargs):
    raise NotImplementedError


# ----- exercise 1: informed sampler ---------------------------------------------------------------

def _ellipse_sampler(radius, semi_minor=lambda c, d: np.sqrt(max(c * c - d * d, 0)) / 2, rotate=True, check_cost=True):
    """Variants of the textbook sampler, to build the wrong answers students write."""

    def sample(start, goal, c_best, n, rng):
        start, goal = np.asarray(start, float), np.asarray(goal, float)
        d = float(np.hypot(*(goal - start)))
        if check_cost and c_best < d:
            raise ValueError("c_best below the straight line")
        r, a = radius(rng.random(n)), rng.uniform(0, 2 * np.pi, n)
        disc = np.column_stack((r * np.cos(a), r * np.sin(a))) * [c_best / 2, semi_minor(c_best, d)]
        m = (goal - start) / d if rotate else np.array([1.0, 0.0])
        return disc @ np.column_stack((m, [-m[1], m[0]])).T + (start + goal) / 2

    return sample


def _rejection_sampler(start, goal, c_best, n, rng):
    """Another correct answer: uniform in the bounding square, keep what lies inside."""
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    if c_best < np.hypot(*(goal - start)):
        raise ValueError("c_best below the straight line")
    centre, half = (start + goal) / 2, c_best / 2
    out = np.empty((0, 2))
    while len(out) < n:
        p = centre + rng.uniform(-half, half, (4 * n, 2))
        out = np.vstack((out, p[np.hypot(*(p - start).T) + np.hypot(*(p - goal).T) <= c_best]))
    return out[:n]


def _global_rng_sampler(start, goal, c_best, n, rng):
    return sol1.sample_informed(start, goal, c_best, n, np.random.default_rng(np.random.randint(1 << 30)))  # noqa: NPY002 (the bug)


def test_ex1_solution_and_another_correct_answer_pass():
    assert ex1.check(sol1.sample_informed).passed
    assert ex1.check(_rejection_sampler).passed


@pytest.mark.parametrize("wrong, expect", [
    (_ellipse_sampler(lambda u: u), "r = sqrt(u)"),  # radius uniform: crowds the centre
    (_ellipse_sampler(np.sqrt, rotate=False), "> c_best"),  # forgets to rotate
    (_ellipse_sampler(np.sqrt, semi_minor=lambda c, d: np.sqrt(c * c - d * d)), "> c_best"),  # no /2
    (_ellipse_sampler(np.sqrt, semi_minor=lambda c, d: (c - d) / 2), "not uniform"),  # too thin: misses the edge
    (_ellipse_sampler(np.sqrt, check_cost=False), "ValueError"),
    (_global_rng_sampler, "same `rng` seed"),
])
def test_ex1_wrong_answers_fail_with_a_hint(wrong, expect):
    feedback = ex1.check(wrong, n=2000)
    assert feedback.attempted and not feedback.passed
    assert any(expect in message for message in feedback.failures), feedback


def test_ex1_stub_is_not_attempted():
    feedback = ex1.check(stub)
    assert not feedback.attempted and not feedback.passed and "not attempted" in str(feedback)


@settings(max_examples=25, deadline=None)
@given(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3), st.floats(1.0, 1e3), st.floats(0, 2 * np.pi),
       st.floats(1.001, 5.0))
def test_ex1_unit_disc_map_inverts_the_ellipse(x, y, d, angle, ratio):
    start = np.array([x, y])
    goal = start + d * np.array([np.cos(angle), np.sin(angle)])
    c_best = ratio * d
    pts = sol1.sample_informed(start, goal, c_best, 64, np.random.default_rng(0))
    unit = ex1.to_unit_disc(pts, start, goal, c_best)
    # Inside the ellipse <=> inside the unit disc, up to rounding.
    assert (np.einsum("ij,ij->i", unit, unit) <= 1 + 1e-9).all()


# ----- exercise 2: predict the route --------------------------------------------------------------

def _ex2_energy(formula):
    """A student's passage_energy from a formula of (L, c, V, P), infinite where the vessel never arrives."""
    def passage_energy(length, current, speed, power):
        with np.errstate(divide="ignore"):
            return formula(length, current, speed, power) if speed + current > 0 else np.inf
    return passage_energy


EX2_WRONG_MODELS = {
    "head and following swapped": _ex2_energy(lambda L, c, V, P: P * L / (V - c)),
    "time only, no power": _ex2_energy(lambda L, c, V, P: L / (V + c)),
    "current ignored": _ex2_energy(lambda L, c, V, P: P * L / V),
    "this river's 3 m/s hard-coded": _ex2_energy(lambda L, c, V, P: P * L / (3.0 + c)),
    "current scales the power": _ex2_energy(lambda L, c, V, P: P * (1 - c / V) * L / V),
}


def test_ex2_reference_answer_passes_and_each_inconsistent_side_fails():
    assert ex2.check(sol2.passage_energy, sol2.prediction).passed
    for case in ex2.CASES:
        flipped = {**sol2.prediction, case: "south" if sol2.prediction[case] == "north" else "north"}
        feedback = ex2.check(sol2.passage_energy, flipped)
        assert not feedback.passed and len(feedback.failures) == 1 and case in feedback.failures[0]
        assert "your energies" in feedback.failures[0] and "planner" not in feedback.failures[0]


@pytest.mark.parametrize("name", EX2_WRONG_MODELS)
def test_ex2_wrong_energy_models_fail_and_the_predictions_stay_unjudged(name):
    """A wrong model fails; then every one of the 8 possible predictions gets the same feedback, so the
    first feedback cannot be probed for the answer."""
    import itertools

    texts = set()
    for sides in itertools.product(ex2.PASSAGES, repeat=len(ex2.CASES)):
        LADDER.reset()  # each prediction as a first try
        feedback = ex2.check(EX2_WRONG_MODELS[name], dict(zip(ex2.CASES, sides)))
        assert feedback.attempted and not feedback.passed, name
        texts.add(str(feedback))
    assert len(texts) == 1, f"{name}: the feedback depends on the prediction"
    assert "not looked at" in texts.pop()


def test_ex2_the_check_does_not_plan_and_the_reveal_agrees_with_the_centre_line_model():
    ex2._solve.cache_clear()
    ex2.check(sol2.passage_energy, sol2.prediction)
    assert ex2._solve.cache_info().misses == 0, "check() consulted the planner"
    shown = ex2.reveal(sol2.prediction, sol2.first_guess)
    assert shown.passed, shown  # at the default current the centre-line model predicts the planner's sides
    assert any("planned" in message for _, message in shown.items)


def test_ex2_placeholders_are_not_attempted_and_bad_sides_fail():
    assert not ex2.check(stub, dict.fromkeys(ex2.CASES, "?")).attempted
    feedback = ex2.check(stub, sol2.prediction)
    assert feedback.attempted and not feedback.passed and "NotImplementedError" in feedback.failures[0]
    west = ex2.check(sol2.passage_energy, {**sol2.prediction, "slack water": "west"})
    assert not west.passed and "'north' or 'south'" in west.failures[0]


def test_ex2_passage_table_matches_the_centre_lines():
    table = ex2.passage_table()
    for passage, row in table.items():
        line = ex2.centre_line(passage)
        assert row["length"] == pytest.approx(np.hypot(*np.diff(line, axis=0).T).sum())
    # the narrow channel is shorter and slower: the trade-off the exercise is about
    assert table["north"]["length"] < table["south"]["length"]
    assert 0 < table["north"]["current"] < table["south"]["current"]


def test_ex2_the_open_river_plan_agrees_with_the_closed_passage_plans():
    """Planning on the open river takes the passage the check declares optimal, at (nearly) its cost."""
    from rivernav.planning import AStar, PlanningProblem

    case = "with the stream"
    result = ex2.solve(ex2.MEAN_CURRENT)[case]
    flow = ex2.flows(ex2.island_reach(), ex2.MEAN_CURRENT)[case]
    problem = PlanningProblem(ex2.island_reach(), ex2.START, ex2.GOAL, ex2.EnergyCost(flow), ex2.CLEARANCE)
    route = AStar().plan(problem)
    assert ex2.passage_of(route.path) == result["passage"]
    assert route.cost == pytest.approx(result["route"].cost, rel=0.01)


def test_ex2_passage_of_reads_the_side_of_the_island():
    cx, cy = ex2.ISLAND[:2]
    assert ex2.passage_of(np.array([[0, cy], [cx - 10, cy + 300], [cx + 10, cy + 300], [3000, cy]])) == "north"
    assert ex2.passage_of(np.array([[0, cy], [cx + 50, cy - 300], [3000, cy]])) == "south"
    assert ex2.passage_of(np.array([[0, cy], [cx - 100, cy]])) == "none"


# ----- exercise 3: reward term --------------------------------------------------------------------

def test_ex3_solution_passes_and_a_cliff_passes_with_a_note():
    assert ex3.check(sol3.proximity_penalty, sol3.shaping).passed
    cliff = ex3.check(lambda g, s, c: np.where(np.asarray(g) < c, -1.0, 0.0))
    assert cliff.passed and any(kind == "NOTE" and "jumps" in m for kind, m in cliff.items)


@pytest.mark.parametrize("wrong, expect", [
    (lambda g, s, c: -10 * np.clip((c - g) / (c - s), 0, 1), "too harsh"),
    (lambda g, s, c: -np.exp(-np.asarray(g) / 50), "open water"),
    (lambda g, s, c: np.clip((c - g) / (c - s), 0, 1), "positive"),
    (lambda g, s, c: -np.clip((150 - g) / 100, 0, 1), "caution"),  # hard-coded 50 / 150 m radii
    (lambda g, s, c: -np.sin(np.pi * np.clip((g - s) / (c - s), 0, 1)), "worse as the gap"),
    (lambda g, s, c: -np.clip((s + 0.1 * (c - s) - g) / (c - s), 0, 1), "well before"),  # felt too late
    (lambda g, s, c: -1.0, "finite array"),
])
def test_ex3_wrong_terms_fail_with_a_hint(wrong, expect):
    feedback = ex3.check(wrong)
    assert not feedback.passed
    assert any(expect in message for message in feedback.failures), feedback


def test_ex3_shaping_without_discount_is_not_potential_based():
    def undiscounted(before, after, gamma):
        return sol3.proximity_penalty(after, 50.0, 150.0) - sol3.proximity_penalty(before, 50.0, 150.0)

    feedback = ex3.check(sol3.proximity_penalty, undiscounted)
    assert not feedback.passed and "telescope" in feedback.failures[0]


def test_ex3_wrapper_adds_exactly_the_term_to_the_env_reward():
    from rivernav.env import EnvConfig, EpisodeConfig, RiverEnv, WorldConfig

    config = EnvConfig(world=WorldConfig(map_name="river_bend"), episode=EpisodeConfig(route_distance_m=(1000.0,
                                                                                                         1500.0)))
    plain, shaped = RiverEnv(config), ex3.ProximityShaping(RiverEnv(config), sol3.proximity_penalty)
    plain.reset(seed=0)  # seed 0 meets traffic within 60 steps (if the env changes, pick a seed that does)
    shaped.reset(seed=0)
    seen_negative = False
    for _ in range(60):
        action = ex3._follow_path(plain)
        _, r_plain, done, cut, _ = plain.step(action)
        _, r_shaped, done_s, cut_s, info = shaped.step(action)
        term = info["reward_terms"]["proximity"]
        assert r_shaped == pytest.approx(r_plain + term, abs=1e-12)
        assert term == pytest.approx(float(sol3.proximity_penalty(info["traffic_gap"], 50.0, 150.0)))
        seen_negative |= term < 0
        assert (done, cut) == (done_s, cut_s)
        if done or cut:
            break
    assert seen_negative, "no step came within the caution radius: the term was never exercised"


# ----- exercise 4: epsilon ------------------------------------------------------------------------

def test_ex4_solution_passes_and_agrees_with_the_config():
    from rivernav.dqn import DQNConfig
    from rivernav.exercises import ex4_epsilon as ex4
    from rivernav.exercises.solutions import ex4_epsilon as sol4

    feedback = ex4.check(sol4.epsilon_at, sol4.decays_to_floor, sol4.floor_episode, sol4.random_actions)
    assert feedback.passed, feedback
    assert ex4.agent_floor_step(*ex4.PAPER) == DQNConfig().epsilon_floor_after == 439
    np.testing.assert_allclose(ex4.agent_epsilons(*ex4.PAPER, 500), [DQNConfig().epsilon_after(t) for t in range(500)])
    assert 2000 < ex4.agent_random_actions(20_000, *ex4.PAPER) < 2250  # the sampled count, near its mean 2,116


def _ex4_solution_with(**wrong):
    from rivernav.exercises.solutions import ex4_epsilon as sol4

    parts = {name: getattr(sol4, name) for name in ("epsilon_at", "decays_to_floor", "floor_episode", "random_actions")}
    return {**parts, **wrong}


@pytest.mark.parametrize("wrong, expect", [
    ({"epsilon_at": lambda t, s, d, m: max(m, s * d ** (t + 1))}, "off by one step"),
    ({"epsilon_at": lambda t, s, d, m: s * d**t}, "stops at the floor"),  # no floor
    ({"epsilon_at": lambda t, s, d, m: max(m, s - (s - m) * t / 439)}, "compounds"),  # linear
    ({"decays_to_floor": lambda s, d, m: int(math.log(m / s) / math.log(d))}, "round up"),  # rounds down
    ({"floor_episode": lambda L, s, d, m: math.ceil(439 / L)}, "episode"),  # off by one at 439 steps
    ({"floor_episode": lambda L, s, d, m: 439}, "however long an episode is"),  # episodes counted as decays
    ({"random_actions": lambda T, s, d, m: m * T}, "geometric series"),  # floor from the start
    ({"random_actions": lambda T, s, d, m: s * (1 - d**T) / (1 - d)}, "geometric series"),  # no floor
])
def test_ex4_wrong_answers_fail_with_a_hint(wrong, expect):
    from rivernav.exercises import ex4_epsilon as ex4

    feedback = ex4.check(**_ex4_solution_with(**wrong))
    assert feedback.attempted and not feedback.passed, feedback
    assert any(expect in m for m in feedback.failures), feedback
    assert all(name in " ".join(feedback.failures) for name in wrong)  # the failure names the part


def test_ex4_partial_and_unattempted_answers():
    from rivernav.exercises import ex4_epsilon as ex4
    from rivernav.exercises.solutions import ex4_epsilon as sol4

    assert ex4.check(sol4.epsilon_at).passed  # the later parts are optional
    partial = ex4.check(sol4.epsilon_at, stub, stub, stub)
    assert partial.attempted and not partial.passed
    assert not ex4.check(stub, stub, stub, stub).attempted


# ----- exercise 5: scheduling ---------------------------------------------------------------------

def test_ex5_solution_passes():
    assert ex5.check(sol5.place).passed


@pytest.mark.parametrize("wrong, expect", [
    (lambda tasks, topo: [i % topo.n_workers for i in range(len(tasks))], "round-robin"),
    (lambda tasks, topo: [i % topo.n_p for i in range(len(tasks))], "round-robin"),  # all on P
    (lambda tasks, topo: [topo.n_p + i % topo.n_e for i in range(len(tasks))], "round-robin"),  # all on E
    (lambda tasks, topo: [topo.n_workers] * len(tasks), "core index"),
    (lambda tasks, topo: [0.5] * len(tasks), "core index"),
])
def test_ex5_wrong_placements_fail(wrong, expect):
    feedback = ex5.check(wrong)
    assert not feedback.passed and any(expect in m for m in feedback.failures), feedback


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.floats(0.0, 5.0), st.sampled_from(["compute", "light"])), min_size=1, max_size=30))
def test_ex5_evaluator_matches_the_simulator_on_round_robin(tasks):
    """The check's static evaluator is the scheduler's own accounting: equal for the same placement."""
    from rivernav.scheduler import simulate_schedule

    topology = ex5.teaching_topology()
    mine = ex5.evaluate_placement(tasks, [i % topology.n_workers for i in range(len(tasks))], topology)
    theirs = simulate_schedule(tasks, topology, "round_robin")
    assert mine["makespan"] == pytest.approx(theirs.makespan)
    assert mine["energy"] == pytest.approx(theirs.energy)


# ----- the notebooks ------------------------------------------------------------------------------

def _notebooks():
    return [NOTEBOOKS / f"{name}.ipynb" for name in EXERCISES]


def test_every_exercise_has_a_notebook_with_one_parameters_cell_and_one_answer_cell():
    for path in _notebooks():
        nb = nbformat.read(path, as_version=4)
        tags = [c.metadata.get("tags", []) for c in nb.cells]
        assert sum("parameters" in t for t in tags) == 1, path.name
        assert sum("exercise-answer" in t for t in tags) == 1, path.name
        params = next(c for c, t in zip(nb.cells, tags) if "parameters" in t)
        assert 'report_dir = ""' in params.source, path.name
        assert nb.metadata["kernelspec"]["name"] == "rivernav", path.name
        assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), f"{path.name} has outputs"


def _run_cells(client, nb, first: int = 0) -> str:
    """Execute the code cells of `nb` from index `first` in the shared kernel; the text they printed."""
    client.nb = nb
    texts = []
    for index, cell in enumerate(nb.cells[first:], start=first):
        if cell.cell_type == "code":
            client.execute_cell(cell, index)
            texts.append("".join(o.get("text", "") for o in cell.outputs if o.get("output_type") == "stream"))
    return "\n".join(texts)


@pytest.fixture(scope="module")
def kernel():
    from jupyter_client.manager import start_new_kernel

    km, kc = start_new_kernel(kernel_name="rivernav", cwd=str(NOTEBOOKS))
    yield km, kc
    kc.stop_channels()
    km.shutdown_kernel(now=True)


@pytest.mark.parametrize("name", EXERCISES)
def test_notebook_runs_headless_as_shipped_and_with_the_solution(kernel, name, tmp_path):
    """As shipped every check says "not attempted yet"; with the reference answer swapped into the answer cell
    (re-run from there on) it passes, and the cells that only run after an answer save into report_dir."""
    from nbclient import NotebookClient
    from papermill.iorw import load_notebook_node
    from papermill.parameterize import parameterize_notebook

    km, kc = kernel
    nb = parameterize_notebook(load_notebook_node(str(NOTEBOOKS / f"{name}.ipynb")),
                               {"report_dir": str(tmp_path)})  # as papermill injects them
    client = NotebookClient(nb, km=km, kernel_name="rivernav", timeout=120, allow_errors=False)
    client.kc = kc
    reset = nbformat.v4.new_code_cell("%reset -f\nimport matplotlib\nmatplotlib.use('Agg')")
    reset.metadata["tags"] = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        client.execute_cell(reset, 0)  # nothing may leak from the previous notebook
        assert "not attempted yet" in _run_cells(client, nb), name
        answer = next(i for i, c in enumerate(nb.cells) if "exercise-answer" in c.metadata.get("tags", []))
        nb.cells[answer].source = f"from rivernav.exercises.solutions.{name} import *  # noqa: F403"
        printed = _run_cells(client, nb, first=answer)
    assert "all checks passed" in printed, printed
    assert any(tmp_path.iterdir()), f"{name} saved no figure or table into report_dir"
