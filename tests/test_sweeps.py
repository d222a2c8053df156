"""The sweep engine: cells, cache, resume, identical tables with 1 and 2 workers, a killed worker, the CLI."""

from __future__ import annotations

import json
import os
import signal
import threading
import time

import nbformat
import pandas as pd
import pytest

from rivernav.errors import RivernavError
from rivernav.study.episode_sweeps import EpisodeSweep, run_sweep
from rivernav.sweeps.engine import Cell, CellCache, RunOptions, cell_key, cell_record, run_cells
from rivernav.sweeps.notebooks import run_notebook_sweep

# Planner-only (no torch) on short episodes with a small plan: the engine's behaviour, not the navigation.
TINY = dict(fixed={"max_episode_steps": 12, "plan_batches": 2, "replan_batches": 2}, per_task=1)


@pytest.fixture(scope="module")
def threads_client():
    """An in-process Dask cluster (threads): the engine without process start-up costs."""
    from distributed import Client

    with Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=":0") as client:
        yield client


CALLS = []


def square_task(condition, seeds):
    CALLS.append(seeds)
    if condition.get("fail"):
        raise RuntimeError("this cell fails")
    return [{"seed": s, "value": condition["x"] * s} for s in seeds]


# ----- cells and the cache ------------------------------------------------------------------------
def test_cell_chunks_keep_seed_order():
    assert Cell({}, (1, 2, 3, 4, 5)).chunks(2) == [(1, 2), (3, 4), (5,)]
    assert Cell({}).chunks(3) == [()]  # one unseeded run


def test_key_changes_with_condition_seeds_and_version():
    base = cell_key(cell_record({"kind": "t"}, Cell({"x": 1}, (1, 2)), "v1"))
    assert base == cell_key(cell_record({"kind": "t"}, Cell({"x": 1}, (1, 2)), "v1"))
    others = [cell_record({"kind": "t"}, Cell({"x": 2}, (1, 2)), "v1"),
              cell_record({"kind": "t"}, Cell({"x": 1}, (1, 3)), "v1"),
              cell_record({"kind": "t"}, Cell({"x": 1}, (1, 2)), "v2"),
              cell_record({"kind": "u"}, Cell({"x": 1}, (1, 2)), "v1")]
    assert len({base, *map(cell_key, others)}) == 5


def test_cache_refuses_to_overwrite_a_different_result(tmp_path):
    record = cell_record({"kind": "t"}, Cell({"x": 1}, (1,)), "v")
    cache = CellCache(tmp_path / "c")
    assert cache.load(record) is None and not (tmp_path / "c").exists()  # nothing written before a result
    cache.save(record, [{"a": 1}])
    cache.save(record, [{"a": 1}])  # the same result again: fine
    with pytest.raises(RivernavError, match="different result"):
        cache.save(record, [{"a": 2}])
    assert cache.load(record) == [{"a": 1}]
    CellCache(tmp_path / "c", overwrite=True).save(record, [{"a": 2}])
    assert cache.load(record) == [{"a": 2}]


def test_cache_refuses_a_file_for_another_cell(tmp_path):
    record = cell_record({"kind": "t"}, Cell({"x": 1}, (1,)), "v")
    cache = CellCache(tmp_path)
    path = cache.save(record, [{"a": 1}])
    stored = json.loads(path.read_text())
    path.write_text(json.dumps({**stored, "seeds": [9]}))
    with pytest.raises(RivernavError, match="another cell"):
        cache.load(record)
    path.write_text("not json")
    with pytest.raises(RivernavError, match="not a sweep cell file"):
        cache.load(record)
    (tmp_path / "file").write_text("")
    with pytest.raises(RivernavError, match="is a file"):
        CellCache(tmp_path / "file")


# ----- the engine ---------------------------------------------------------------------------------
def test_run_cells_resumes_from_the_cache(tmp_path, threads_client):
    cells = [Cell({"x": x}, (1, 2, 3)) for x in (1, 2)]
    CALLS.clear()
    first = run_cells(square_task, {"kind": "square"}, cells, tmp_path, per_task=2,
                      how=RunOptions(client=threads_client, progress=False))
    assert first == [[{"seed": s, "value": x * s} for s in (1, 2, 3)] for x in (1, 2)]
    assert sorted(CALLS) == [(1, 2), (1, 2), (3,), (3,)]
    CALLS.clear()
    again = run_cells(square_task, {"kind": "square"}, cells, tmp_path, per_task=2,
                      how=RunOptions(progress=False))  # no client
    assert again == first and CALLS == []  # every cell read back: no task, no cluster


def test_run_cells_on_a_scheduler_address(tmp_path, threads_client):
    cells = [Cell({"x": 3}, (1, 2))]
    address = threads_client.scheduler.address  # what --scheduler tcp://HOST:PORT gives for a class cluster
    assert run_cells(square_task, {"kind": "square"}, cells, tmp_path,
                     how=RunOptions(progress=False, scheduler=address)) == [
        [{"seed": 1, "value": 3}, {"seed": 2, "value": 6}]]
    with pytest.raises(RivernavError, match="tcp://HOST:PORT"):
        run_cells(square_task, {"kind": "square"}, cells, tmp_path,
                  how=RunOptions(progress=False, scheduler="localhost:8786"))


def test_a_failing_cell_keeps_the_finished_ones(tmp_path, threads_client):
    cells = [Cell({"x": 1}, (1,)), Cell({"x": 2, "fail": True}, (1,))]
    with pytest.raises(RuntimeError, match="this cell fails"):
        run_cells(square_task, {"kind": "square"}, cells, tmp_path,
                  how=RunOptions(client=threads_client, progress=False, retries=0))
    assert len(list(tmp_path.glob("*.json"))) == 1  # the good cell is saved: a rerun computes only the other
    CALLS.clear()
    done = run_cells(square_task, {"kind": "square"}, cells[:1], tmp_path, how=RunOptions(progress=False))
    assert done == [[{"seed": 1, "value": 1}]] and CALLS == []


def test_sweep_settings_are_checked_before_any_work():
    with pytest.raises(RivernavError, match="unknown setting 'vessels'"):
        EpisodeSweep("bad", grid={"vessels": [5]}, episodes=1)
    with pytest.raises(RivernavError, match="non-empty list"):
        EpisodeSweep("bad", grid={"n_obstacles": []}, episodes=1)
    with pytest.raises(RivernavError, match="unknown navigator"):
        EpisodeSweep("bad", grid={"navigator": ["hybrid", "autopilot"]}, episodes=1)
    with pytest.raises(RivernavError, match="NavigatorConfig.plan_batches"):
        EpisodeSweep("bad", grid={"plan_batches": [0]}, episodes=1)
    with pytest.raises(RivernavError, match="episodes"):
        EpisodeSweep("bad", grid={"n_obstacles": [5]}, episodes=0)
    sweep = EpisodeSweep("ok", grid={"navigator": ["hybrid", "DQN-only"], "n_obstacles": [5, 9]}, episodes=3)
    assert [(c["navigator"], c["n_obstacles"]) for c in sweep.conditions()] == [
        ("hybrid", 5), ("hybrid", 9), ("DQN-only", 5), ("DQN-only", 9)]  # first setting slowest
    assert sweep.size == 12
    traffic = EpisodeSweep("ok", grid={"traffic": [None, {"kind": "fairway", "observation_noise": 0.1}]}, episodes=1)
    assert traffic.conditions()[1]["traffic"]["kind"] == "fairway"  # a traffic model is a setting, as its dict
    with pytest.raises(RivernavError, match="n_workers"):
        run_sweep(sweep, "unused", n_workers=0, progress=False)


def test_navigation_cells_differ_by_their_settings(tmp_path, threads_client):
    sweep = EpisodeSweep("tiny", grid={"navigator": ["planner-only"], "n_obstacles": [0, 30]}, episodes=2, **TINY)
    table = run_sweep(sweep, tmp_path, client=threads_client, progress=False)
    assert list(table.columns[:3]) == ["navigator", "n_obstacles", "seed"]
    assert len(table) == 4 and set(table.outcome) <= {"success", "land", "vessel", "timeout"}
    assert "decision_latency" not in table  # wall time would make reruns differ
    by_count = table.groupby("n_obstacles").min_clearance_vessel.min()
    assert by_count[0] == float("inf") and by_count[30] < float("inf")  # the vessel count reached the env


def _kill_a_busy_worker(client, folder, total_cells, report):
    """Once the first cell is saved, SIGKILL a worker process that is running a task."""
    pids = client.run(os.getpid)
    deadline = time.time() + 240
    while time.time() < deadline and not list(folder.glob("*.json")):
        time.sleep(0.05)
    busy = [addr for addr, keys in client.processing().items() if keys]
    if busy:
        os.kill(pids[busy[0]], signal.SIGKILL)
        report["killed"] = pids[busy[0]]
    report["cells_done"] = len(list(folder.glob("*.json")))


def test_one_worker_and_two_with_one_killed_give_the_same_table(tmp_path):
    from distributed import Client, LocalCluster

    sweep = EpisodeSweep("kill", grid={"navigator": ["planner-only"], "n_obstacles": [1, 3, 5, 7]}, episodes=3,
                         **TINY)
    with Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=":0") as single:
        one = run_sweep(sweep, tmp_path / "one", client=single, progress=False)  # one worker, in this process
    report = {}
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=":0") as cluster, Client(cluster) as client:
        killer = threading.Thread(target=_kill_a_busy_worker, args=(client, tmp_path / "two", 4, report))
        killer.start()
        two = run_sweep(sweep, tmp_path / "two", client=client, progress=False)
        killer.join()
    assert "killed" in report and report["cells_done"] < 4  # a worker died with work left in the sweep
    pd.testing.assert_frame_equal(one, two)
    assert len(one) == 12 and one.seed.tolist() == sorted(set(one.seed)) * 4


# ----- notebook sweeps and the command line -------------------------------------------------------
def test_notebook_sweep_runs_one_notebook_per_value(tmp_path, threads_client):
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x = 1", metadata={"tags": ["parameters"]}),
                                         nbformat.v4.new_code_cell("print(x * 7)")])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    source = tmp_path / "times7.ipynb"
    nbformat.write(nb, source)
    table = run_notebook_sweep(source, "x", [2, 3], tmp_path / "out", kernel="python3", cwd=None,
                               how=RunOptions(client=threads_client, progress=False))
    assert table.x.tolist() == [2, 3]
    for value, path in zip(table.x, table.notebook):
        done = nbformat.read(path, as_version=4)
        assert done.cells[-1].outputs[0]["text"].strip() == str(7 * value)


def test_sweep_command_reads_a_finished_sweep_from_its_folder(tmp_path, threads_client, monkeypatch, capsys):
    from rivernav.__main__ import main
    from rivernav.study import named_sweeps

    tiny = EpisodeSweep("tiny", grid={"navigator": ["planner-only"], "n_obstacles": [2]}, episodes=2, **TINY)
    run_sweep(tiny, tmp_path, client=threads_client, progress=False)  # the cells are cached: no cluster below
    monkeypatch.setitem(named_sweeps.SWEEPS, "tiny", tiny)
    assert main(["sweep", "tiny", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "planner-only" in out and (tmp_path / "tiny.csv").is_file()
    assert len(pd.read_csv(tmp_path / "tiny.csv")) == 2
    assert main(["sweep", "tiny", "--scheduler", "localhost:1"]) == 2  # not an address: a clear error
    assert "tcp://HOST:PORT" in capsys.readouterr().err


# ----- comparisons that can say "no" --------------------------------------------------------------
def test_two_proportion_test_matches_the_textbook_value():
    from rivernav.stats import two_proportion_test

    diff, p = two_proportion_test(90, 100, 80, 100)  # pooled 0.85: z = 0.1 / 0.0505 = 1.98
    assert diff == pytest.approx(0.1) and p == pytest.approx(0.0477, abs=5e-4)
    assert two_proportion_test(20, 20, 20, 20) == (0.0, 1.0)  # both 100 %: no evidence either way
    with pytest.raises(RivernavError, match="episodes on both sides"):
        two_proportion_test(0, 0, 1, 2)


def test_compare_navigators_counts_only_significant_leads():
    from rivernav.study.compare import compare_navigators

    def cell(count, hybrid_wins, planner_wins, n=100):
        return [{"n_obstacles": count, "navigator": nav, "success": i < wins}
                for nav, wins in (("hybrid", hybrid_wins), ("planner-only", planner_wins)) for i in range(n)]

    table = pd.DataFrame(cell(5, 90, 80) + cell(10, 85, 80) + cell(20, 60, 80) + cell(40, 100, 100))
    verdicts = compare_navigators(table, ["n_obstacles"]).set_index("n_obstacles").verdict
    assert verdicts.to_dict() == {5: "better", 10: "tied", 20: "worse", 40: "tied"}  # a tie is not a lead


def test_verdict_heat_map_marks_each_regime():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rivernav.study.compare import compare_navigators, draw_verdicts, verdict_grid

    def cell(speed, count, hybrid_wins, planner_wins, n=100):
        return [{"obstacle_speed_ratio": speed, "n_obstacles": count, "navigator": nav, "success": i < wins}
                for nav, wins in (("hybrid", hybrid_wins), ("planner-only", planner_wins)) for i in range(n)]

    table = pd.DataFrame(cell(0.3, 5, 95, 95) + cell(0.3, 40, 90, 70) + cell(1.2, 5, 80, 95) + cell(1.2, 40, 85, 80))
    comparison = compare_navigators(table, ["obstacle_speed_ratio", "n_obstacles"])
    grid = verdict_grid(comparison, "obstacle_speed_ratio", "n_obstacles")
    assert grid.loc[5].tolist() == [0, -1] and grid.loc[40].tolist() == [1, 0]  # rows: counts, columns: speeds
    ax = draw_verdicts(comparison, "obstacle_speed_ratio", "n_obstacles")
    assert ax.images[0].get_array().tolist() == grid.to_numpy().tolist()
    texts = sorted(t.get_text() for t in ax.texts)
    assert texts[:4] == ["+0", "+20", "+5", "-15"]
    assert texts[4:] == sorted(f"res {100 * r:.0f}" for r in comparison.resolvable)  # what each cell resolves
    assert not ax.patches  # nothing marked
    plt.close(ax.figure)
    marked = comparison.assign(big=comparison.n_obstacles == 40)
    ax = draw_verdicts(marked, "obstacle_speed_ratio", "n_obstacles", mark="big", mark_label="hatched: big")
    hatched = sorted((p.get_x() + 0.5, p.get_y() + 0.5) for p in ax.patches)
    assert hatched == [(0, 1), (1, 1)] and all(p.get_hatch() for p in ax.patches)  # the 40-vessel row
    assert "hatched: big" in ax.get_title()
    plt.close(ax.figure)
    with pytest.raises(RivernavError, match="mark='large' is not a column"):
        draw_verdicts(comparison, "obstacle_speed_ratio", "n_obstacles", mark="large")
    with pytest.raises(RivernavError, match="not a column"):
        verdict_grid(comparison, "mean_current", "n_obstacles")


# ----- the ablations, regimes, the energy sweep and the claims' verdicts -----------------------------
def test_the_ablations_are_the_halves_with_what_the_hybrid_adds():
    import numpy as np

    from rivernav.env import RiverEnv, WaypointFollower
    from rivernav.hybrid import NavigatorConfig, RouteFusion
    from rivernav.study.episode_sweeps import _navigator
    from rivernav.study.profiles import shipped_agent_path

    env, cfg, agent = RiverEnv(), NavigatorConfig(), str(shipped_agent_path())
    unshielded = _navigator("hybrid-unshielded", agent, env, cfg).policy
    assert isinstance(unshielded, RouteFusion) and unshielded.land_stop == 0 and unshielded.vessel is None
    assert unshielded.margin == cfg.q_margin  # the hybrid's fusion, only the shields gone
    route_fed = _navigator("DQN-route", agent, env, cfg)
    assert route_fed.use_path and not isinstance(route_fed.policy, RouteFusion)  # greedy DQN on the real route
    assert not _navigator("DQN-only", agent, env, cfg).use_path
    shielded = _navigator("planner-shielded", agent, env, cfg).policy
    assert shielded.vessel is not None
    assert shielded.vessel.stop == cfg.vessel_stop_radii * env.config.world.safe_radius_m
    follower, rng = WaypointFollower(env.config.world.heading_step_rad), np.random.default_rng(0)
    plain = _navigator("planner-shielded", agent, env, NavigatorConfig(vessel_stop_radii=0.0)).policy
    obs, _ = env.reset(seed=3)
    for _ in range(60):  # without its shield it is the waypoint follower, step by step
        assert plain(obs) == follower(obs)
        obs, *_ = env.step(int(rng.integers(5)))
    kept = shielded.vessel.keep(obs, np.ones(5, bool))
    assert kept[shielded(obs)]  # with it, a heading the vessel shield keeps


def test_regimes_cross_the_grid_and_name_their_rows():
    sweep = EpisodeSweep("r", grid={"navigator": ["hybrid", "planner-only"]}, episodes=1,
                         regimes={"calm": {"n_obstacles": 2}, "busy": {"n_obstacles": 30, "mean_current": 1.0}})
    assert [(label, c["navigator"], c["n_obstacles"]) for label, c in sweep.labelled_conditions()] == [
        ("calm", "hybrid", 2), ("calm", "planner-only", 2), ("busy", "hybrid", 30), ("busy", "planner-only", 30)]
    assert sweep.columns() == ["regime", "n_obstacles", "mean_current", "navigator"]
    with pytest.raises(RivernavError, match="regime 'x' sets"):
        EpisodeSweep("bad", grid={"n_obstacles": [1]}, episodes=1, regimes={"x": {"n_obstacles": 2}})
    with pytest.raises(RivernavError, match="unknown setting 'vessels'"):
        EpisodeSweep("bad", grid={"n_obstacles": [1]}, episodes=1, regimes={"x": {"vessels": 2}})


def test_fairway_traffic_episodes_sail_the_fairway():
    from rivernav.colregs_runs.traffic_runs import fairway_routes
    from rivernav.env import EnvConfig, RiverEnv
    from rivernav.maps import load_map
    from rivernav.study.episode_sweeps import sweep_routes

    grid = load_map("achao")
    fairway = sweep_routes(grid, [4, 5], RiverEnv(EnvConfig.from_settings(traffic={"kind": "fairway"})))
    assert [(s, tuple(a), tuple(b)) for s, a, b in fairway] == [
        (s, tuple(a), tuple(b)) for s, a, b in fairway_routes(grid, [4, 5])]  # where its vessels sail
    paper = sweep_routes(grid, [4], RiverEnv())
    assert tuple(paper[0][1]) != tuple(fairway[0][1])


def test_energy_sweep_pairs_and_its_verdict():
    from rivernav.study.claims import energy_verdict
    from rivernav.study.energy_sweeps import EnergySweep, energy_task, saving_summary

    with pytest.raises(RivernavError, match="pairs"):
        EnergySweep("bad", maps=("achao",), currents=(0.5,), pairs=0)
    sweep = EnergySweep("e", maps=("achao", "chonchi"), currents=(0.25, 1.0), pairs=3)
    cells = sweep.cells()
    assert len(cells) == 4 and len({c.seeds for c in cells}) == 1  # the same pairs at every current
    (row,) = energy_task({"map_name": "achao", "mean_current": 0.5, "batches": 2, "clearance": 50.0}, (0,))
    assert row["saving_pct"] == pytest.approx(100 * (1 - row["meo_energy_MJ"] / row["bit_energy_MJ"]))

    def group(m, c, savings):
        return [{"map": m, "mean_current": c, "saving_pct": s} for s in savings]

    good = group("a", 0.5, [1.0] * 18 + [-1.0] * 2)
    summary = saving_summary(pd.DataFrame(good + group("b", 0.5, [0.5] * 19 + [0.0])))
    assert summary.saved.tolist() == [18, 19] and summary.lost.tolist() == [2, 0]
    assert energy_verdict(summary)[0] == "reproduced"
    assert energy_verdict(saving_summary(pd.DataFrame(good + group("b", 1.0, [1, -1] * 10))))[0] == "partly"
    assert energy_verdict(saving_summary(pd.DataFrame(good + group("b", 1.0, [-1.0] * 20))))[0] == "not reproduced"


def test_robustness_verdict_needs_a_significant_lead_in_a_paper_regime():
    from rivernav.study.claims import regimes_beating, robustness_verdict
    from rivernav.study.compare import compare_against

    def regime(name, wins, n=100):
        return [{"regime": name, "navigator": nav, "success": i < k} for nav, k in wins.items() for i in range(n)]

    others = ("planner-only", "DQN-only", "planner-shielded", "DQN-route")
    lead = {"hybrid": 95, **dict.fromkeys(others, 75)}
    tie = {"hybrid": 95, **dict.fromkeys(others, 93)}
    table = pd.DataFrame(regime("paper", tie) + regime("dense", lead) + regime("fast", lead))
    comparison = compare_against(table, ["regime"])
    assert set(comparison.versus) == {f"hybrid vs {o}" for o in others}
    assert regimes_beating(comparison, others) == ["dense", "fast"]
    assert robustness_verdict(comparison, ["paper", "dense"])[0] == "reproduced"
    assert robustness_verdict(comparison, ["paper"]) == (
        "not reproduced", "tied with every half in every paper regime (a tie is not a lead)")
    fair_win = {"hybrid": 95, "planner-only": 75, "DQN-only": 75, "planner-shielded": 94, "DQN-route": 94}
    partly = compare_against(pd.DataFrame(regime("paper", fair_win)), ["regime"])
    assert robustness_verdict(partly, ["paper"])[0] == "partly"
    behind = compare_against(pd.DataFrame(regime("paper", {**lead, "planner-shielded": 100})), ["regime"])
    assert robustness_verdict(behind, ["paper"])[0] == "not reproduced"


def test_convergence_verdict_needs_three_seeds_and_a_narrow_spread():
    from rivernav.study.claims import convergence_verdict

    with pytest.raises(RivernavError, match=">= 3 training seeds"):
        convergence_verdict(True, pd.Series({0: 0.9, 1: 0.9}))
    assert convergence_verdict(True, pd.Series({0: 0.89, 1: 0.84, 2: 0.93}))[0] == "reproduced"
    assert convergence_verdict(True, pd.Series({0: 0.89, 1: 0.60, 2: 0.93}))[0] == "partly"  # one seed falls short
    assert convergence_verdict(True, pd.Series({0: 0.5, 1: 0.6, 2: 0.93}))[0] == "not reproduced"
    assert convergence_verdict(False, pd.Series({0: 0.9, 1: 0.9, 2: 0.9}))[0] == "not reproduced"
