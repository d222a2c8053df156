"""The helpers notebooks 01-07 and 10 call instead of defining their own (rivernav.teaching.map_figures,
energy_reading, meo_runs, scheduler_timing, env_tables, colregs_tables), on hand-made inputs."""

from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from rivernav.maps import load_map
from rivernav.teaching import colregs_tables as ct
from rivernav.teaching import env_tables as et
from rivernav.teaching import meo_runs
from rivernav.teaching.energy_reading import power_exponent
from rivernav.teaching.map_figures import draw_land, map_numbers
from rivernav.teaching.scheduler_timing import wall_seconds


def test_map_numbers_measure_the_map_they_name():
    grid = load_map("chonchi")
    row = map_numbers("chonchi", 50.0)
    start, goal = np.array(grid.default_start), np.array(grid.default_goal)
    assert row["water_%"] == round(100 * grid.water_fraction, 1)
    assert row["free_at_50m_%"] == round(100 * (~grid.blocked(50.0)).mean(), 1) < row["water_%"]
    assert row["start_goal_km"] == round(np.hypot(*(goal - start)) / 1000, 2)
    assert row["cells"] == f"{grid.shape[0]}x{grid.shape[1]}"
    fig, ax = plt.subplots()
    draw_land(ax, grid)
    assert ax.get_title() == grid.name and ax.images[0].get_extent()[1] == pytest.approx(grid.extent[1] / 1000)
    plt.close(fig)


def test_power_exponent_reads_the_power_law_between_two_speeds():
    speeds = np.array([1.0, 2.0, 4.0])
    assert power_exponent(speeds, 7.0 * speeds ** 3, 0, 1) == pytest.approx(3.0)
    assert power_exponent(speeds, np.array([1.0, 2.0, 16.0]), 1, 2) == pytest.approx(3.0)


def test_points_along_a_route_include_every_corner_and_are_about_a_step_apart():
    path = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 3.0]])
    points = meo_runs.points_along(path, step_m=10.0)
    assert len(points) == 10 + 2 and points[0].tolist() == [0, 0] and points[-1].tolist() == [100, 3]
    assert np.diff(points[:10, 0]) == pytest.approx(np.full(9, 100 / 9))

    class Flow:  # a current of 0.3 m/s east and 0.4 north everywhere
        def velocity(self, p):
            return np.tile([0.3, 0.4], (len(p), 1))
    assert meo_runs.mean_current_on(Flow(), path) == pytest.approx(0.5)
    table = pd.DataFrame({"direction": ["upstream", "upstream", "downstream"],
                          "mean current on route [m/s]": [0.2, 0.1, 0.6]})
    assert meo_runs.route_current(table, "upstream", 1) == 0.1 and meo_runs.route_current(table, "downstream", 0) == 0.6


def test_timed_plan_builds_the_planner_it_is_asked_for(monkeypatch):
    made = []

    class Planner:
        def __init__(self, **kwargs):
            made.append(kwargs)

        def plan(self, problem, budget):
            return (problem, budget)
    monkeypatch.setattr(meo_runs, "MEOBITStar", Planner)
    result, seconds = meo_runs.timed_plan("problem", "budget", seed=3, batch_size=50, workers=2, lookahead=True)
    assert result == ("problem", "budget") and seconds >= 0
    assert made == [{"seed": 3, "workers": 2, "batch_size": 50, "lookahead": True}]


def test_wall_seconds_warms_up_once_then_takes_the_median_of_the_repeats():
    calls = []

    class Executor:
        def map(self, fn, *columns):
            calls.append(columns)
            return map(fn, *columns)
    assert wall_seconds(Executor(), lambda a, b: a + b, [(1, 2), (3, 4)], repeats=3) >= 0
    assert calls == [((1, 3), (2, 4))] * 4


def test_env_tables_read_configs_encounters_snapshots_and_failures(monkeypatch):
    @dataclass
    class Config:
        speed: float = 3.0
        name: str = "x"
    assert et.fields_table(Config()).values.tolist() == [["speed", 3.0], ["name", "x"]]
    own = np.array([[0.0, float(k)] for k in range(5)])
    encounter = {"own": own, "yields": {"giving_way": np.array([0, 0, 1, 1, 0], bool),
                                        "track": own + [30.0, 40.0], "closest": 120.4},
                 "holds on": {"closest": 12.0}}
    assert et.encounter_summary("crossing", encounter) == (
        "crossing: the yielding vessel turns at step 2, 50 m from us, and passes 120 m off; the non-yielding one "
        "comes within 12 m")
    snap = {"sigma": 0.1, "step": 7, "position": np.zeros(2), "sensor_range": 1000.0, "velocity_scale": 6.0,
            "true_positions": np.array([[300.0, 400.0], [2000.0, 0.0]]), "sensed_positions": np.array([[306.0, 408.0],
                                                                                                      [0.0, 0.0]]),
            "true_velocities": np.zeros((2, 2)), "sensed_velocities": np.array([[0.3, 0.4], [9.0, 9.0]])}
    row = et.sensing_row(snap)
    assert row["vessels in range"] == 1 and row["mean position error here (m)"] == 10.0  # the far one is not read
    assert row["mean velocity error here (m/s)"] == 0.5 and row["position sd per axis (m)"] == 100.0
    assert et.failure_text({"land %": 40.0, "vessel %": 0.0, "timeout %": 10.0}) == "40 % land, 10 % timeout"
    assert et.failure_text({"land %": 0, "vessel %": 0, "timeout %": 0}) == "none"
    monkeypatch.setattr(et, "noise_runs", lambda agent, map_name, seeds: pd.DataFrame({"seed": list(seeds)}))
    table, cpu = et.timed_noise_runs("agent", "river_bend", range(3))
    assert table.seed.tolist() == [0, 1, 2] and cpu >= 0


def _summary():
    return pd.DataFrame({"navigator": ["hybrid", "hybrid", "rule-aware hybrid"], "case": [1, 2, 1],
                         "success": [True, False, True], "min_distance": [80.0, 20.0, 150.0], "encounters": [2, 3, 1],
                         "compliant": [1, 3, 1], "path_length": [1000.0, 2000.0, 1200.0]})


def test_imazu_rates_stack_per_test_and_navigator_with_the_compliance_share():
    rates = ct.imazu_rates(_summary(), "the Imazu cases")
    hybrid = rates.loc[("the Imazu cases", "hybrid")]
    assert (hybrid.episodes, hybrid.passed, hybrid.min_separation_m, hybrid.encounters) == (2, 1, 20.0, 5)
    assert hybrid.compliance == pytest.approx(4 / 5) and hybrid.mean_path_m == 1500.0
    assert list(rates.index) == [("the Imazu cases", "hybrid"), ("the Imazu cases", "rule-aware hybrid")]


def test_duty_and_training_summaries():
    duty = pd.DataFrame({"agent": ["paper", "paper", "colregs"], "seed": [1, 2, 1],
                         "outcome": ["success", "vessel", "success"], "steps": [100, 50, 90],
                         "duty_steps": [10, 10, 8], "breaches": [5, 1, 2]})
    table = ct.duty_summary(duty)
    assert table.loc["paper"].success == 0.5 and table.loc["paper"].breach_share == pytest.approx(6 / 20)
    assert list(table.index) == ["paper", "colregs"]
    shipped = {"paper": {"policies": {"dqn": {"success_rate": 0.9, "episodes": 100}}, "steps": 200000,
                         "best_step": 150000, "train_minutes": 61.4}}
    assert ct.training_summary(shipped) == ("paper: 90% success over 100 evaluation episodes, 200,000 steps, best "
                                            "validation at step 150,000, 61 min")


def test_the_agents_line_and_figure_show_both_agents_in_both_navigators():
    agents = pd.DataFrame({"test": ["imazu"] * 4, "agent": ["paper", "paper", "colregs", "colregs"],
                           "navigator": ["hybrid", "rule-aware hybrid"] * 2, "episodes": [4] * 4,
                           "success": [1.0, 0.75, 0.5, 1.0], "compliance": [0.5, 1.0, 0.25, 0.8],
                           "path_length": [1000.0, 1100.0, 1200.0, 1300.0]})
    assert ct.agents_line(agents, "imazu", "paper") == (
        "**imazu** (4 per navigator): in the hybrid, the paper's agent 100% success, 50% compliant, 1000 m, the "
        "colregs agent 50% success, 25% compliant, 1200 m; in the rule-aware hybrid 75% success, 100% compliant, "
        "1100 m and 100% success, 80% compliant, 1300 m.")
    assert ct.agents_line(agents, "fairway", "paper") == ""
    fig = ct.draw_agents_comparison(agents)
    (ax,) = fig.axes
    assert [round(p.get_height(), 2) for p in ax.patches] == [1.0, 0.75, 0.5, 1.0, 0.5, 1.0, 0.25, 0.8]
    plt.close(fig)


def test_notebook_11s_sentences_count_winners_and_pairings_from_the_tables():
    import pandas as pd

    from rivernav.teaching.avoider_prose import plain_values, winner_lines

    won = pd.DataFrame({"regime": ["paper", "dense"], "dynamics": ["kinematic", "nomoto"], "winner": [None, "VO"],
                        "top_success": [1.0, 0.7], "leaders": ["hybrid, VO", "VO"], "episodes": [20, 20]})
    verdicts = pd.DataFrame({"regime": ["paper", "dense", "dense"], "dynamics": ["kinematic", "nomoto", "nomoto"],
                             "other": ["VO", "VO", "SB-MPC"], "verdict": ["tie", "worse", "better"]})
    values = plain_values(won, verdicts)
    counts = (values["cells"], values["winners"], values["pairings"], values["better"], values["worse"])
    assert counts == (2, 1, 3, 1, 1)
    assert values["winners_where"] == " (VO in dense, nomoto)" and values["worse_where"] == " (VO in dense, nomoto)"
    assert values["better_where"] == " (SB-MPC in dense, nomoto)" and values["per_arm"] == 20
    lines = winner_lines(won).splitlines()
    assert lines[0].startswith("- **paper, kinematic**: no winner") and "VO wins (70%)" in lines[1]
