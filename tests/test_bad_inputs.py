"""Bad inputs across rivernav, one table: each case must raise `RivernavError` with a phrase of its message.

Library calls, the command line (in-process `main(argv)`: exit code 2, one `error:` line, no traceback),
notebook parameters and files (map JSON, checkpoints). A case that fails here is a raw traceback or a
misleading message that a student would meet; the phrase is the part of the message that says what to fix.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from rivernav.errors import RivernavError

START, GOAL = (50.0, 1200.0), (1200.0, 50.0)  # river_bend's default start and goal: water at 50 m clearance


@pytest.fixture(scope="module")
def grid():
    from rivernav.maps import load_map

    return load_map("river_bend")


@pytest.fixture(scope="module")
def env():
    from rivernav.env import RiverEnv

    env = RiverEnv()
    env.reset(seed=0)
    return env


@pytest.fixture(scope="module")
def agent_file(tmp_path_factory):
    from rivernav.dqn import DQNAgent, DQNConfig

    path = tmp_path_factory.mktemp("agent") / "small.pt"
    DQNAgent(36, 5, DQNConfig(hidden_sizes=(8,))).save(path)
    return path


def _problem(grid, **kw):
    from rivernav.planning import PlanningProblem

    return PlanningProblem(grid, kw.pop("start", START), kw.pop("goal", GOAL), **kw)


def _planner(name, **kw):
    from rivernav import planning

    return getattr(planning, name)(**kw)


def _budget(**kw):
    from rivernav.planning import Budget

    return Budget(**kw)


def _plan_with(grid, budget):
    from rivernav.planning import BITStar

    return BITStar().plan(_problem(grid), budget)


def _flow(grid, **kw):
    from rivernav.flow import FlowField

    return FlowField.from_map(grid, **kw)


def _energy(grid, **kw):
    from rivernav.energy import EnergyCost

    return EnergyCost(**kw)


def _dqn_config(**kw):
    from rivernav.dqn import DQNConfig

    return DQNConfig(**kw)


def _agent(*args):
    from rivernav.dqn import DQNAgent

    return DQNAgent(*args)


def _env_config(**kw):
    from rivernav.env import EnvConfig

    return EnvConfig.from_settings(**kw)


def _random_policy(**kw):
    from rivernav.env import RandomPolicy

    return RandomPolicy(**kw)


def _reward_config(**kw):
    from rivernav.env import RewardConfig

    return RewardConfig(**kw)


def _waypoint_follower(step):
    from rivernav.env import WaypointFollower

    return WaypointFollower(step)


def _episode(seed=0, max_steps=None):
    from rivernav.env import RandomPolicy, RiverEnv, run_episode

    return run_episode(RiverEnv(), RandomPolicy(), seed, max_steps=max_steps)  # refused before the env is reset


def _nav_config(**kw):
    from rivernav.hybrid import NavigatorConfig

    return NavigatorConfig(**kw)


def _navigate(grid, **kw):
    from rivernav.env import WaypointFollower
    from rivernav.hybrid import HybridNavigator

    nav = HybridNavigator(WaypointFollower(0.2))
    return nav.navigate(kw.pop("map", grid), kw.pop("start", START), kw.pop("goal", GOAL), **kw)


# (id, call(grid), phrase): every call gets the river_bend map and must raise RivernavError naming the problem.
API_CASES = [
    # maps
    ("load_map unknown name", lambda g: __import__("rivernav.maps", fromlist=["x"]).load_map("nowhere"),
     "unknown map 'nowhere'"),
    ("load_map missing file", lambda g: __import__("rivernav.maps", fromlist=["x"]).load_map("/no/such/map.npz"),
     "does not exist"),
    ("GridMap 1-D occupancy", lambda g: type(g)(np.zeros(5, bool), 25.0), "2-D array"),
    ("GridMap resolution 0", lambda g: type(g)(np.zeros((4, 4), bool), 0.0), "resolution must be a positive"),
    ("GridMap all land", lambda g: type(g)(np.ones((4, 4), bool), 25.0), "no water cells"),
    ("GridMap resolution text", lambda g: type(g)(np.zeros((4, 4), bool), "25"), "resolution must be a positive"),
    # the planning problem
    ("start is text", lambda g: _problem(g, start="abc"), "start must be (x, y) in metres"),
    ("goal of three numbers", lambda g: _problem(g, goal=(1.0, 2.0, 3.0)), "goal must have shape"),
    ("start NaN", lambda g: _problem(g, start=(math.nan, 2000.0)), "one finite (x, y)"),
    ("start outside the map", lambda g: _problem(g, start=(-10.0, 2000.0)), "is outside map"),
    ("goal on land", lambda g: _problem(g, goal=(10.0, 10.0)), "on land"),
    ("clearance as text", lambda g: _problem(g, clearance="50"), "clearance must be a finite distance"),
    ("clearance negative", lambda g: _problem(g, clearance=-1.0), "clearance must be a finite distance"),
    ("clearance inf", lambda g: _problem(g, clearance=math.inf), "clearance must be a finite distance"),
    ("problem on a map name", lambda g: __import__("rivernav.planning", fromlist=["x"]).PlanningProblem(
        "river_bend", START, GOAL), "grid must be a GridMap, e.g. rivernav.load_map"),
    ("problem cost as text", lambda g: _problem(g, cost="energy"), "cost must be a segment cost"),
    # planners: seeds, budgets, options
    ("BITStar seed -1", lambda g: _planner("BITStar", seed=-1), "seed must be a whole number >= 0"),
    ("BITStar seed 'a'", lambda g: _planner("BITStar", seed="a"), "seed must be a whole number >= 0"),
    ("MEOBITStar seed 1.5", lambda g: _planner("MEOBITStar", seed=1.5), "seed must be a whole number >= 0"),
    ("RRTStar seed True", lambda g: _planner("RRTStar", seed=True), "seed must be a whole number >= 0"),
    ("BITStar max_batches=", lambda g: _planner("BITStar", max_batches=5), "max_batches"),
    ("Budget batches 0", lambda g: _budget(batches=0), "budget batches must be a positive whole number"),
    ("Budget batches 2.5", lambda g: _budget(batches=2.5), "budget batches must be a positive whole number"),
    ("Budget iterations '10'", lambda g: _budget(iterations="10"), "budget iterations must be a positive whole"),
    ("Budget seconds NaN", lambda g: _budget(seconds=math.nan), "budget seconds must be a positive finite"),
    ("Budget seconds 'fast'", lambda g: _budget(seconds="fast"), "budget seconds must be a positive finite"),
    ("Budget empty", lambda g: _budget(), "a budget needs work or time"),
    ("plan budget as text", lambda g: _plan_with(g, "1"), "budget must be a Budget"),
    ("RRT* budget of batches only", lambda g: _planner("RRTStar").plan(_problem(g), _budget(batches=3)),
     "counts its work in iterations"),
    # current and energy
    ("mean_current negative", lambda g: _flow(g, mean_current=-0.5), "mean_current must be a finite speed"),
    ("mean_current text", lambda g: _flow(g, mean_current="0.5"), "mean_current must be a finite speed"),
    ("mean_current NaN", lambda g: _flow(g, mean_current=math.nan), "mean_current must be a finite speed"),
    ("FlowField NaN u", lambda g: __import__("rivernav.flow", fromlist=["x"]).FlowField(
        g, np.full(g.shape, np.nan), np.zeros(g.shape)), "finite everywhere"),
    ("FlowField scaled by text", lambda g: __import__("rivernav.flow", fromlist=["x"]).FlowField.zero(g).scaled("2"),
     "factor must be a finite number"),
    ("FlowField wrong shape", lambda g: __import__("rivernav.flow", fromlist=["x"]).FlowField(
        g, np.zeros((3, 3)), np.zeros((3, 3))), "must have the map's shape"),
    ("EnergyCost speed 0", lambda g: _energy(g, speed=0.0), "speed through the water must be a positive"),
    ("EnergyCost speed text", lambda g: _energy(g, speed="fast"), "speed through the water must be a positive"),
    ("EnergyCost flow not a field", lambda g: _energy(g, flow="strong"), "flow must be a rivernav.flow.FlowField"),
    ("EnergyCost turn length negative", lambda g: _energy(g, turn_length_per_radian=-1.0),
     "turn_length_per_radian must be >= 0"),
    # DQN configuration
    ("DQNConfig learning_rate inf", lambda g: _dqn_config(learning_rate=math.inf), "learning_rate must be a finite"),
    ("DQNConfig init_std inf", lambda g: _dqn_config(init_std=math.inf), "init_std must be a finite"),
    ("DQNConfig buffer_size 1e6", lambda g: _dqn_config(buffer_size=1e6), "write 1_000_000"),
    ("DQNConfig batch_size 32.5", lambda g: _dqn_config(batch_size=32.5), "batch_size must be a whole number"),
    ("DQNConfig fused_adam 'yes'", lambda g: _dqn_config(fused_adam="yes"), "fused_adam must be a bool"),
    ("DQNConfig hidden_sizes text", lambda g: _dqn_config(hidden_sizes="256"), "hidden_sizes must be whole"),
    ("DQNConfig gamma above 1", lambda g: _dqn_config(gamma=1.5), "gamma"),
    ("DQNConfig unknown field", lambda g: __import__("rivernav.dqn", fromlist=["x"]).DQNConfig.from_dict(
        {"learnin_rate": 1e-3}), "has no fields ['learnin_rate']"),
    ("DQNAgent obs_dim 2.5", lambda g: _agent(2.5, 5), "obs_dim must be a whole number >= 1"),
    ("DQNConfig.from_dict of text", lambda g: __import__("rivernav.dqn", fromlist=["x"]).DQNConfig.from_dict(
        "gamma"), "takes a dict of fields"),
    ("agent on 35 values", lambda g: _agent(36, 5)(np.zeros(35)), "takes observations of 36 values"),
    ("agent act on 37 values", lambda g: _agent(36, 5).act(np.zeros(37)), "takes observations of 36 values"),
    ("agent act greedy on a scalar", lambda g: _agent(36, 5).act(0.0, greedy=True), "got shape ()"),
    ("agent q_values of a (2, 10) batch", lambda g: _agent(36, 5).q_values(np.zeros((2, 10))), "got shape (2, 10)"),
    ("EnvConfig mean_current 50", lambda g: _env_config(mean_current=50.0), "at most 10"),
    ("FlowField mean_current 1e300", lambda g: _flow(g, mean_current=1e300), "at most 10"),
    ("DQNAgent config as dict", lambda g: _agent(36, 5, {"gamma": 0.9}), "config must be a DQNConfig"),
    # the environment and its policies
    ("EnvConfig n_obstacles 2.5", lambda g: _env_config(n_obstacles=2.5), "n_obstacles must be a whole number"),
    ("EnvConfig mean_current text", lambda g: _env_config(mean_current="0.5"), "mean_current_m_s must be a finite"),
    ("EnvConfig dt NaN", lambda g: _env_config(dt=math.nan), "step_s must be a"),
    ("RandomPolicy seed -1", lambda g: _random_policy(seed=-1), "seed must be a whole number >= 0"),
    ("RewardConfig goal as text", lambda g: _reward_config(goal="50"), "RewardConfig.goal must be a finite number"),
    ("WaypointFollower heading step 0", lambda g: _waypoint_follower(0.0), "heading_step must be a positive angle"),
    ("run_episode seed 1.5", lambda g: _episode(seed=1.5), "seed must be a whole number >= 0"),
    ("run_episode max_steps -1", lambda g: _episode(max_steps=-1), "max_steps must be a whole number >= 0"),
    ("RandomPolicy no actions", lambda g: _random_policy(n_actions=0), "n_actions must be a whole number >= 1"),
    # hybrid navigator
    ("NavigatorConfig plan_batches 0", lambda g: _nav_config(plan_batches=0), "plan_batches must be a whole"),
    ("NavigatorConfig plan_batches 2.5", lambda g: _nav_config(plan_batches=2.5), "plan_batches must be a whole"),
    ("NavigatorConfig q_margin NaN", lambda g: _nav_config(q_margin=math.nan), "q_margin must be a finite"),
    ("NavigatorConfig route_check_m text", lambda g: _nav_config(route_check_m="far"),
     "route_check_m must be a finite"),
    ("NavigatorConfig energy_cost 1", lambda g: _nav_config(energy_cost=1), "energy_cost must be True or False"),
    ("HybridNavigator policy not callable", lambda g: __import__("rivernav.hybrid", fromlist=["x"]).HybridNavigator(
        "greedy"), "policy must be callable"),
    ("navigate unknown map name", lambda g: _navigate(g, map="nowhere"), "unknown map 'nowhere'"),
    ("navigate start on land", lambda g: _navigate(g, start=(10.0, 10.0)), "on land"),
    ("navigate start as text", lambda g: _navigate(g, start="abc"), "start must be"),
    ("navigate seed -1", lambda g: _navigate(g, seed=-1), "seed"),
]


@pytest.mark.parametrize("call, phrase", [c[1:] for c in API_CASES], ids=[c[0] for c in API_CASES])
def test_a_bad_api_input_is_one_clear_error(grid, call, phrase):
    with pytest.raises(RivernavError) as err:
        call(grid)
    assert phrase in str(err.value)


# RiverEnv.reset options: refused before anything changes, so the running episode goes on as it was.
RESET_CASES = [
    ("unknown option", {"heeding": 0.0}, "unknown reset option"),
    ("heading NaN", {"heading": math.nan}, "options['heading'] must be a finite angle"),
    ("heading text", {"heading": "north"}, "options['heading'] must be a finite angle"),
    ("traffic without velocities", {"traffic": {"positions": [[100.0, 100.0]]}}, "'velocities'"),
    ("traffic inf position", {"traffic": {"positions": [[np.inf, 0.0]], "velocities": [[0.0, 0.0]]}},
     "must be finite numbers"),
    ("path with NaN", {"path": [[17503.4, 8304.4], [np.nan, 0.0]]}, "NaN or infinite"),
    ("start without goal", {"start": (17503.4, 8304.4)}, "both 'start' and 'goal'"),
    ("start equals goal", {"start": (17503.4, 8304.4), "goal": (17503.4, 8304.4)}, "within the goal radius"),
    ("options not a dict", ["heading", 0.0], "reset options must be a dict"),
    ("heading True", {"heading": True}, "options['heading'] must be a finite angle"),
    ("traffic of 3-D points", {"traffic": {"positions": [[1.0, 2.0, 3.0]], "velocities": [[0.0, 0.0, 0.0]]}},
     "must be finite numbers ((K, 2)"),
    ("seed -1", {"seed": -1}, "seed must be a whole number >= 0"),
    ("seed 1.5", {"seed": 1.5}, "seed must be a whole number >= 0"),
]


@pytest.mark.parametrize("options, phrase", [c[1:] for c in RESET_CASES], ids=[c[0] for c in RESET_CASES])
def test_a_bad_reset_option_is_refused_and_changes_nothing(env, options, phrase):
    before = (env.position.copy(), env.heading, env.steps)
    seed, options = (options["seed"], {}) if isinstance(options, dict) and "seed" in options else (1, options)
    with pytest.raises(RivernavError) as err:
        env.reset(seed=seed, options=options)
    assert phrase in str(err.value)
    assert np.array_equal(env.position, before[0]) and (env.heading, env.steps) == before[1:]


# RiverEnv.step's action: refused before anything changes (issue 25).
STEP_CASES = [
    ("True", True), ("2.0", 2.0), ("inf", math.inf), ("NaN", math.nan), ("5", 5), ("-1", -1), ("text", "1"),
    ("numpy bool", np.bool_(True)), ("a list", [1]), ("None", None),
]


@pytest.mark.parametrize("action", [c[1] for c in STEP_CASES], ids=[c[0] for c in STEP_CASES])
def test_a_bad_action_is_refused_and_changes_nothing(env, action):
    before = (env.position.copy(), env.heading, env.steps)
    with pytest.raises(RivernavError, match=r"action must be an int in 0..4"):
        env.step(action)
    assert np.array_equal(env.position, before[0]) and (env.heading, env.steps) == before[1:]


def test_stepping_after_the_episode_ended_is_refused():
    from rivernav.env import RiverEnv

    env = RiverEnv()
    env.reset(seed=0)
    env.step(np.int64(2))  # numpy's integers (action_space.sample(), argmax) are actions
    env.step(np.array(2))
    done = False
    while not done:
        _, _, terminated, truncated, info = env.step(2)
        done = terminated or truncated
    before = (env.position.copy(), env.steps)
    with pytest.raises(RivernavError, match=f"the episode has ended \\({info['outcome']}\\); call reset"):
        env.step(2)
    assert np.array_equal(env.position, before[0]) and env.steps == before[1]


# ----- files ------------------------------------------------------------------------------------
def _map_pair(tmp_path, grid, change):
    """river_bend written to tmp_path, its JSON changed by `change(meta)` (returns the new JSON value)."""
    from rivernav.maps.library import write_map

    path = write_map(grid, tmp_path / "m.npz")
    meta_path = path.with_suffix(".json")
    meta_path.write_text(json.dumps(change(json.loads(meta_path.read_text()))))
    return path


def _drop(key):
    def change(meta):
        meta.pop(key)
        return meta

    return change


def _set(key, value):
    def change(meta):
        meta[key] = value
        return meta

    return change


MAP_FILE_CASES = [
    ("JSON is a list", lambda meta: [meta], "must be a JSON object"),
    ("resolution is text", _set("resolution_m", "25"), "resolution_m must be a positive number"),
    ("resolution negative", _set("resolution_m", -25.0), "resolution_m must be a positive number"),
    ("resolution missing", _drop("resolution_m"), "must give resolution_m"),
    ("checksum mismatch", _set("sha256", "0" * 64), "does not match the sha256"),
    ("shape mismatch", _set("shape", [3, 3]), "grid but"),
    ("default start is text", _set("default_start", "here"), "default_start must be (x, y) in metres"),
    ("resolution edited", _set("resolution_m", 12.5), "do not match its frame_sha256"),
    ("default goal moved", _set("default_goal", [60.0, 1200.0]), "do not match its frame_sha256"),
    ("frame checksum mismatch", _set("frame_sha256", "0" * 64), "do not match its frame_sha256"),
    ("shape of text", _set("shape", ["800", "800"]), "shape must be [rows, cols]"),
    ("shape of three numbers", _set("shape", [1, 2, 3]), "shape must be [rows, cols]"),
    ("shape of 1e6 x 1e6", _set("shape", [10**6, 10**6]), "declares a 1000000 x 1000000 grid"),
    ("both checksums deleted", lambda meta: _drop("frame_sha256")(_drop("sha256")(meta)),
     "lacks sha256 and frame_sha256"),
    ("frame checksum deleted", _drop("frame_sha256"), "lacks frame_sha256"),
    ("JSON nested 40 deep", lambda meta: {**meta, "notes": json.loads("[" * 40 + "]" * 40)}, "levels deep"),
]


@pytest.mark.parametrize("change, phrase", [c[1:] for c in MAP_FILE_CASES], ids=[c[0] for c in MAP_FILE_CASES])
def test_a_bad_map_file_is_one_clear_error(tmp_path, grid, change, phrase):
    from rivernav.maps import load_map

    path = _map_pair(tmp_path, grid, change)
    with pytest.raises(RivernavError) as err:
        load_map(path)
    assert phrase in str(err.value)


def test_every_bundled_map_file_records_its_frame_checksum():
    """The bundled maps carry frame_sha256 too, so an edited resolution or default route is refused."""
    from rivernav.maps.library import MAP_DIR, frame_sha256

    files = sorted(MAP_DIR.glob("*.json"))
    assert files
    for path in files:
        meta = json.loads(path.read_text())
        assert meta["frame_sha256"] == frame_sha256(meta), path.name


def test_a_map_without_its_json_and_a_truncated_grid_are_clear_errors(tmp_path, grid):
    from rivernav.maps import load_map

    path = _map_pair(tmp_path, grid, lambda meta: meta)
    path.write_bytes(path.read_bytes()[:40])
    with pytest.raises(RivernavError, match="is corrupt"):
        load_map(path)
    path.with_suffix(".json").unlink()
    with pytest.raises(RivernavError, match="needs its provenance file"):
        load_map(path)


# ----- crafted map files: refused from their headers, before anything is allocated (issue 25) ----------
def _npz(members: dict, method=None):
    """A change(path) that rewrites the map's .npz with `members` (name -> bytes of an .npy), zipped with `method`."""
    import zipfile

    def change(path):
        with zipfile.ZipFile(path, "w", method or zipfile.ZIP_DEFLATED) as archive:
            for name, data in members.items():
                archive.writestr(name, data)

    return change


def _npy(array=None, shape=None, dtype=np.uint8, data=b""):
    """The bytes of an .npy: `array`, or a header declaring `shape` and `dtype` followed by `data`."""
    import io

    out = io.BytesIO()
    if array is not None:
        np.save(out, array)
        return out.getvalue()
    header = {"descr": np.lib.format.dtype_to_descr(np.dtype(dtype)), "fortran_order": False, "shape": shape}
    np.lib.format.write_array_header_1_0(out, header)
    return out.getvalue() + data


def _json(text):
    return lambda path: path.with_suffix(".json").write_text(text)


BIG = 100_000
CRAFTED_MAP_CASES = [
    ("npz declares 100000 x 100000", _npz({"occupancy_bits.npy": _npy(np.zeros(8, np.uint8)),
                                           "shape.npy": _npy(np.array([BIG, BIG], np.int64))}),
     "declares a 100000 x 100000 grid"),
    ("bits header declares 1e10 bytes", _npz({"occupancy_bits.npy": _npy(shape=(10**10,)),
                                              "shape.npy": _npy(np.array([8, 8], np.int64))}),
     "expected uint8 of shape (8,)"),
    ("bits of another dtype", _npz({"occupancy_bits.npy": _npy(np.zeros(8, np.float64)),
                                    "shape.npy": _npy(np.array([8, 8], np.int64))}), "declares a float64 array"),
    ("zip bomb (bzip2)", _npz({"occupancy_bits.npy": _npy(shape=(8 << 20,), data=bytes(8 << 20)),
                               "shape.npy": _npy(np.array([8192, 8192], np.int64))}, method=12),
     "expands"),
    ("bits shorter than their header", _npz({"occupancy_bits.npy": _npy(shape=(8,), data=b"\0" * 3),
                                             "shape.npy": _npy(np.array([8, 8], np.int64))}), "is corrupt"),
    ("an extra member", _npz({"occupancy_bits.npy": _npy(np.zeros(8, np.uint8)),
                              "shape.npy": _npy(np.array([8, 8], np.int64)), "x.npy": _npy(np.zeros(1))}),
     "a rivernav map holds"),
    ("JSON nested 100,000 deep", _json("[" * BIG + "]" * BIG), "nests 100000 levels deep"),
    ("JSON of 2 MB", _json(json.dumps({"notes": "x" * (2 << 20)})), "a map's provenance file is at most"),
]


@pytest.mark.parametrize("spoil, phrase", [c[1:] for c in CRAFTED_MAP_CASES], ids=[c[0] for c in CRAFTED_MAP_CASES])
def test_a_crafted_map_file_is_refused_within_a_second_and_200_mb(tmp_path, grid, spoil, phrase):
    import time
    import tracemalloc

    from rivernav.maps import load_map

    path = _map_pair(tmp_path, grid, lambda meta: meta)
    spoil(path)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    tracemalloc.start()
    start = time.perf_counter()
    with pytest.raises(RivernavError) as err:
        load_map(path)
    seconds, (_, peak) = time.perf_counter() - start, tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert phrase in str(err.value) and "\n" not in str(err.value)
    assert seconds < 1.0 and peak < 200e6, (seconds, peak)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before  # nothing written or changed


def test_a_map_without_checksums_loads_only_when_the_user_says_so(tmp_path, grid):
    from rivernav.maps import load_map

    path = _map_pair(tmp_path, grid, lambda meta: _drop("frame_sha256")(_drop("sha256")(meta)))
    with pytest.raises(RivernavError, match="allow_missing_checksums=True"):
        load_map(path)
    assert np.array_equal(load_map(path, allow_missing_checksums=True).occupancy, grid.occupancy)


def test_a_plain_npy_map_is_checked_from_its_header(tmp_path, grid):
    from rivernav.maps import load_map

    path = _map_pair(tmp_path, grid, lambda meta: meta)
    npy = path.with_suffix(".npy")
    npy.write_bytes(_npy(shape=(BIG, BIG), dtype=bool))
    with pytest.raises(RivernavError, match="declares a 100000 x 100000 grid"):
        load_map(npy)
    npy.write_bytes(_npy(shape=grid.shape, dtype=bool, data=b"\0" * 10))
    with pytest.raises(RivernavError, match="truncated or corrupt"):
        load_map(npy)
    np.save(npy, grid.occupancy)
    assert np.array_equal(load_map(npy).occupancy, grid.occupancy)


def _rewrite(change):
    """A spoil(path) that loads the checkpoint's dict, applies `change` to it and saves it back with torch.save."""
    def spoil(path):
        import torch

        data = torch.load(path, weights_only=True)
        change(data)
        torch.save(data, path)

    return spoil


def _header(**kw):
    return _rewrite(lambda data: data.update(kw))


def _config(**kw):
    return _rewrite(lambda data: data["config"].update(kw))


CHECKPOINT_CASES = [
    ("header obs_dim 1e9", _header(obs_dim=10**9), {}, "does not match the weights it holds"),
    ("header n_actions 7", _header(n_actions=7), {}, "does not match the weights it holds"),
    ("header obs_dim text", _header(obs_dim="36"), {}, "obs_dim and n_actions must be whole numbers"),
    ("hidden sizes edited", _config(hidden_sizes=[4096, 4096]), {}, "does not match the weights it holds"),
    ("replay buffer of 1e12", _config(buffer_size=10**12), {}, "replay buffer"),
    ("config as text", _header(config="gamma"), {}, "DQNConfig.from_dict takes a dict"),
    ("config unknown field", _config(gama=0.9), {}, "has no fields ['gama']"),
    ("weights not a dict", _header(online=[1, 2]), {}, "does not match the weights it holds"),
    ("no obs_dim", _rewrite(lambda data: data.pop("obs_dim")), {}, "lacks ['obs_dim']"),
    ("truncated", lambda p: p.write_bytes(p.read_bytes()[:200]), {}, "is corrupt or not a rivernav DQN checkpoint"),
    ("not a checkpoint", lambda p: p.write_text("hello"), {}, "is corrupt or not a rivernav DQN checkpoint"),
    ("missing", lambda p: p.unlink(), {}, "does not exist"),
    ("for another env", lambda p: None, {"env": "seven actions"}, "network for 36 observation values and 5 actions"),
]


@pytest.mark.parametrize("spoil, kw, phrase", [c[1:] for c in CHECKPOINT_CASES], ids=[c[0] for c in CHECKPOINT_CASES])
def test_a_bad_checkpoint_is_refused_at_load(tmp_path, agent_file, spoil, kw, phrase):
    import gymnasium as gym

    from rivernav.dqn import DQNAgent

    path = tmp_path / "agent.pt"
    path.write_bytes(agent_file.read_bytes())
    spoil(path)
    if kw.get("env"):  # an env with 7 actions: the 5-action network cannot drive it
        kw = {"env": type("Env", (), {"observation_space": gym.spaces.Box(-1, 1, (36,)),
                                      "action_space": gym.spaces.Discrete(7)})()}
    import time
    import tracemalloc

    before = path.read_bytes() if path.exists() else None
    tracemalloc.start()
    start = time.perf_counter()
    with pytest.raises(RivernavError) as err:
        DQNAgent.load(path, **kw)
    seconds, (_, peak) = time.perf_counter() - start, tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert phrase in str(err.value)
    assert seconds < 1.0 and peak < 200e6, (seconds, peak)  # refused from the header, before a network is built
    assert (path.read_bytes() if path.exists() else None) == before


def test_a_checkpoint_with_nan_weights_is_refused(tmp_path):
    import torch

    from rivernav.dqn import DQNAgent, DQNConfig

    agent = DQNAgent(36, 5, DQNConfig(hidden_sizes=(8,)))
    with torch.no_grad():
        next(agent.online.parameters()).fill_(float("nan"))
    agent.save(tmp_path / "nan.pt")
    with pytest.raises(RivernavError, match="NaN or infinite weights"):
        DQNAgent.load(tmp_path / "nan.pt")


# ----- notebook parameters ----------------------------------------------------------------------
NOTEBOOK_PARAMETER_CASES = [
    ("unknown name", "00_quickstart", {"n_batchez": 40}, "has no parameter 'n_batchez'"),
    ("unknown notebook", "99_nowhere", {}, "no notebook '99_nowhere'"),
    ("a number as text", "00_quickstart", {"n_batches": "40"}, "parameter n_batches must be of type int"),
    ("a float for a count", "00_quickstart", {"n_batches": 40.0}, "parameter n_batches must be of type int"),
    # values (issue 25): ranges follow the defaults
    ("negative batches", "00_quickstart", {"n_batches": -5}, "parameter n_batches must be a whole number >= 1"),
    ("zero batches", "00_quickstart", {"n_batches": 0}, "parameter n_batches must be a whole number >= 1"),
    ("NaN current", "00_quickstart", {"mean_current": math.nan}, "parameter mean_current must be a finite number"),
    ("current of 50 m/s", "00_quickstart", {"mean_current": 50.0}, "must be at most 10"),
    ("current of 1e300", "02_energy_model", {"mean_current": 1e300}, "must be at most 10"),
    ("negative episodes", "06_dqn_environment", {"n_episodes": -1}, "parameter n_episodes must be a whole number"),
    ("negative seed", "00_quickstart", {"seed": -1}, "parameter seed must be >= 0"),
    ("inf budget", "03_bitstar", {"budget": math.inf}, "parameter budget must be a finite number"),
    ("negative clearance in a list", "01_waterway_map", {"clearances": [0.0, -50.0]}, "holds -50.0: each must be >= 0"),
    ("a share above 1", "05_core_scheduler", {"light_share": 2.0}, "is a share and must be at most 1"),
    ("a case 0", "10_colregs", {"imazu_cases": [0, 1]}, "holds 0: each must be a whole number >= 1"),
]


@pytest.mark.parametrize("stem, params, phrase", [c[1:] for c in NOTEBOOK_PARAMETER_CASES],
                         ids=[c[0] for c in NOTEBOOK_PARAMETER_CASES])
def test_bad_notebook_parameters_are_refused_before_the_run(stem, params, phrase):
    from rivernav.study.reproduce import check_parameters

    with pytest.raises(RivernavError) as err:
        check_parameters(stem, params)
    assert phrase in str(err.value)


class _Shell:
    """IPython's shell as check_injected_parameters sees it: the raw inputs so far, the current cell last."""

    def __init__(self, *cells):
        self.history_manager = type("History", (), {"input_hist_raw": ["", *cells, "check_injected_parameters(...)"]})


@pytest.mark.parametrize("previous, phrase", [
    ("# Parameters\nn_batchez = 4\n", "has no parameter 'n_batchez'"),  # papermill -p n_batchez 4
    ("# Parameters\nn_batches = -5\n", "must be a whole number >= 1"),
    ('# Parameters\nmean_current = float("nan")\n', None),  # not a literal: its type and range are the kernel's
    ("# Parameters\nn_batches = 4\nreport_dir = '/tmp/r'\n", None),
    ("n_batchez = 4", None),  # no injected cell before: an interactive session, nothing to check
], ids=["unknown name", "out of range", "expression", "good values", "interactive"])
def test_papermill_run_directly_checks_its_injected_values(monkeypatch, previous, phrase):
    import IPython

    from rivernav.study.reproduce import check_injected_parameters

    monkeypatch.setattr(IPython, "get_ipython", lambda: _Shell(previous))
    if phrase is None:
        check_injected_parameters("00_quickstart")
        return
    with pytest.raises(RivernavError, match=phrase):
        check_injected_parameters("00_quickstart")


def test_every_notebook_checks_its_injected_parameters_right_after_its_parameters_cell():
    import nbformat

    from rivernav.study.reproduce import NOTEBOOKS

    for path in sorted(NOTEBOOKS.glob("[0-9][0-9]_*.ipynb")):
        cells = nbformat.read(path, as_version=4).cells
        (i,) = [i for i, c in enumerate(cells) if "parameters" in c.metadata.get("tags", [])]
        assert f"check_injected_parameters({path.stem!r})" in cells[i + 1].source, path.name


def test_every_shipped_profile_passes_its_notebooks_parameter_check():
    from rivernav.study.profiles import NOTEBOOK_PROFILES
    from rivernav.study.reproduce import check_parameters

    files = sorted(NOTEBOOK_PROFILES.glob("*/*.json"))
    assert files
    for path in files:
        check_parameters(path.stem, json.loads(path.read_text()))


# ----- the command line -------------------------------------------------------------------------
CLI_CASES = [
    ("plan seed -1", ["plan", "--map", "river_bend", "--seed", "-1"], "--seed must be a whole number >= 0"),
    ("plan seed text", ["plan", "--seed", "a"], "argument --seed: invalid int value: 'a'"),
    ("plan start text", ["plan", "--map", "river_bend", "--start", "abc", "--goal", "1,1"], "a point is 'x,y'"),
    ("plan clearance text", ["plan", "--clearance", "wide"], "argument --clearance: invalid float value"),
    ("plan clearance negative", ["plan", "--map", "river_bend", "--clearance", "-5"],
     "clearance must be a finite distance"),
    ("plan batches 0", ["plan", "--batches", "0"], "expected a positive int"),
    ("plan mean current NaN", ["plan", "--mean-current", "nan"], "--mean-current must be a finite speed"),
    ("plan unknown map", ["plan", "--map", "nowhere"], "unknown map 'nowhere'"),
    ("plan out folder missing", ["plan", "--map", "river_bend", "--out", "/no/such/dir/route.csv"],
     "does not exist"),
    ("plan unknown planner", ["plan", "--planner", "dijkstra"], "argument --planner: invalid choice"),
    ("navigate episodes 0", ["navigate", "--episodes", "0"], "--episodes must be >= 1"),
    ("navigate missing checkpoint", ["navigate", "--checkpoint", "/no/such.pt"], "does not exist"),
    ("train unknown profile", ["train", "--profile", "huge"], "argument --profile: invalid choice"),
    ("reproduce unknown profile", ["reproduce", "--profile", "huge", "--only", "00_quickstart"],
     "unknown profile 'huge'"),
    ("reproduce unknown notebook", ["reproduce", "--profile", "quick", "--only", "99_nowhere"], "unknown notebooks"),
    ("reproduce jobs superscript", ["reproduce", "--jobs", "²"], "--jobs takes a whole number >= 1, got '²'"),
    ("reproduce out is a file", ["reproduce", "--profile", "quick", "--only", "00_quickstart", "--out",
                                 "/etc/hostname"], "is a file, not a folder"),
    ("reproduce out not writable", ["reproduce", "--profile", "quick", "--only", "00_quickstart", "--out",
                                    "/proc/1/report"], "is not a folder you can write to"),
    ("plan out not writable", ["plan", "--map", "river_bend", "--out", "/proc/1/route.csv"], "is not writable"),
    ("train out not writable", ["train", "--out", "/proc/1/agent.pt"], "is not a folder you can write to"),
    ("plan mean current 50", ["plan", "--mean-current", "50"], "--mean-current must be a finite speed"),
    ("plan map without checksums", ["plan", "--map", "MAPFILE"], "lacks sha256 and frame_sha256"),
    ("navigate checkpoint header obs_dim 1e9", ["navigate", "--checkpoint", "BADAGENT"],
     "does not match the weights it holds"),
    # --scheduler: malformed addresses, a port where nothing listens, an unknown host (issue 25)
    ("sweep scheduler [::1", ["sweep", "quick", "--scheduler", "tcp://[::1"], "an IPv6 host in brackets"),
    ("sweep scheduler without port", ["sweep", "quick", "--scheduler", "tcp://127.0.0.1"], "missing port number"),
    ("sweep scheduler port 99999", ["sweep", "quick", "--scheduler", "tcp://127.0.0.1:99999"], "outside 1-65535"),
    ("sweep scheduler nothing there", ["sweep", "quick", "--scheduler", "tcp://127.0.0.1:9"],
     "nothing answers on port 9"),
    ("sweep scheduler unknown host", ["sweep", "quick", "--scheduler", "tcp://no-such-host.invalid:8786"],
     "unknown host 'no-such-host.invalid'"),
    ("reproduce scheduler without port", ["reproduce", "--profile", "quick", "--only", "09_reproduction",
                                          "--scheduler", "tcp://127.0.0.1"], "missing port number"),
    ("reproduce scheduler [::1", ["reproduce", "--profile", "quick", "--only", "09_reproduction",
                                  "--scheduler", "tcp://[::1"], "an IPv6 host in brackets"),
]


@pytest.mark.parametrize("argv, phrase", [c[1:] for c in CLI_CASES], ids=[c[0] for c in CLI_CASES])
def test_a_bad_cli_option_exits_2_with_one_clear_line(argv, phrase, capsys, tmp_path):
    from rivernav.__main__ import main

    if argv[0] in ("reproduce", "sweep") and "--out" not in argv:
        argv = [*argv, "--out", str(tmp_path / "out")]
    if "MAPFILE" in argv or "BADAGENT" in argv:  # files made beside the test folder (it must stay empty)
        argv = [_spoilt_file(tmp_path.parent / f"{tmp_path.name}-in", arg) if arg in ("MAPFILE", "BADAGENT")
                else arg for arg in argv]
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own refusals
        code = exc.code
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if "error:" in line]
    assert code == 2 and "Traceback" not in err
    assert len(errors) == 1 and phrase in errors[0], err
    assert list(tmp_path.iterdir()) == []  # nothing written


def _spoilt_file(folder, kind: str) -> str:
    """A map file without its checksums (MAPFILE) or an agent whose header claims obs_dim 1e9 (BADAGENT)."""
    import torch

    from rivernav.dqn import DQNAgent, DQNConfig
    from rivernav.maps import load_map
    from rivernav.maps.library import write_map

    folder.mkdir(exist_ok=True)
    if kind == "MAPFILE":
        path = write_map(load_map("river_bend"), folder / "m.npz", overwrite=True)
        meta = json.loads(path.with_suffix(".json").read_text())
        path.with_suffix(".json").write_text(json.dumps({k: v for k, v in meta.items() if "sha256" not in k}))
        return str(path)
    path = DQNAgent(36, 5, DQNConfig(hidden_sizes=(8,))).save(folder / "agent.pt", overwrite=True)
    data = torch.load(path, weights_only=True)
    torch.save({**data, "obs_dim": 10**9}, path)
    return str(path)


@pytest.fixture
def silent_port():
    """A TCP port that accepts connections and never says a word (a web server waiting for its request, the
    dashboard's port, any service that is not Dask): distributed's own handshake would wait on it forever."""
    import socket
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    held = []
    threading.Thread(target=lambda: [held.append(server.accept()) for _ in range(8)], daemon=True).start()
    yield server.getsockname()[1]
    server.close()


@pytest.mark.parametrize("command", [["sweep", "quick"], ["reproduce", "--profile", "quick", "--only",
                                                            "09_reproduction"]], ids=["sweep", "reproduce"])
def test_a_scheduler_that_does_not_speak_dask_is_one_line_within_seconds(command, silent_port, tmp_path, capsys,
                                                                         monkeypatch):
    import time

    from rivernav.__main__ import main
    from rivernav.sweeps import engine

    monkeypatch.setattr(engine, "HANDSHAKE_SECONDS", 1.0)
    start = time.perf_counter()
    code = main([*command, "--scheduler", f"tcp://127.0.0.1:{silent_port}", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and time.perf_counter() - start < 10
    assert len(err) == 1 and f"cannot reach the Dask scheduler at tcp://127.0.0.1:{silent_port} within 1 s" in err[0]
    assert "8786" in err[0] and not (tmp_path / "out").exists()


def test_the_real_entry_point_gives_one_line_and_no_traceback():
    """`python -m rivernav` itself (not only main()): exit code 2 and one error line for a bad option."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "rivernav", "plan", "--map", "river_bend", "--seed", "-1"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.strip().splitlines() == [
        "error: --seed must be a whole number >= 0 (numpy's seeds), got -1; e.g. --seed 0"]


@pytest.mark.parametrize("failure, code, phrase", [
    (PermissionError(13, "Permission denied", "/data/route.csv"), 2,
     "error: cannot use /data/route.csv: Permission denied; choose a folder you can write to"),
    (OSError(28, "No space left on device", "/data/x"), 2, "free some disk space"),
    (ValueError("shapes (3,) and (4,)\nnot aligned"), 2, "error: ValueError: shapes (3,) and (4,) not aligned"),
    (KeyboardInterrupt(), 130, "interrupted; nothing half-written was kept"),
], ids=["read-only", "disk full", "unchecked value", "Ctrl-C"])
def test_every_failure_of_a_command_is_one_line(monkeypatch, capsys, failure, code, phrase):
    """What no check foresaw still ends as one line and a documented exit code, never a traceback."""
    from rivernav import commands
    from rivernav.__main__ import main

    def fail(args):
        raise failure

    monkeypatch.setattr(commands, "run_plan", fail)
    assert main(["plan"]) == code
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and phrase in err[0] and "Traceback" not in err[0]


def test_plan_reads_a_map_without_checksums_only_when_told(tmp_path, capsys):
    from rivernav.__main__ import main

    path = _spoilt_file(tmp_path, "MAPFILE")
    argv = ["plan", "--map", path, "--planner", "bitstar", "--batches", "1"]
    assert main(argv) == 2
    assert "(CLI: plan --allow-missing-checksums)" in capsys.readouterr().err
    assert main([*argv, "--allow-missing-checksums"]) in (0, 1)  # solved or not within one batch: it ran
    assert "on river_bend:" in capsys.readouterr().out


def test_a_damaged_sweep_cell_is_one_line_from_the_command(tmp_path, capsys):
    """`sweep quick` over a folder whose first cell holds `"rows": []`: exit 2, the cell named, nothing changed."""
    from rivernav.__main__ import main
    from rivernav.study.episode_sweeps import agent_identity
    from rivernav.study.named_sweeps import SWEEPS
    from rivernav.sweeps.engine import CellCache, cell_record, kit_version

    spec = SWEEPS["quick"]
    task_id = {"kind": "navigation", "agent": agent_identity(spec.agent)}
    record = cell_record(task_id, spec.cells()[0], kit_version())
    path = CellCache(tmp_path).path(record)
    path.write_text(json.dumps({**record, "row_count": 2, "rows_sha256": "0" * 64, "rows": []}))
    assert main(["sweep", "quick", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: sweep cell {path} is damaged (it holds 0 rows, it was written with 2); delete it "
                   f"(rm {path}) and rerun the sweep to compute that cell again"]
    assert [p.name for p in tmp_path.iterdir()] == [path.name]
