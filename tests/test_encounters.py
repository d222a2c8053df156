"""The encounter sets (rivernav.encounters): specs as data, the shipped split, and scripted targets in the env."""

import json

import numpy as np
import pytest

from rivernav.colregs import GIVE_WAY, OVERTAKEN, STAND_ON
from rivernav.colregs_runs.imazu import designed_encounters
from rivernav.encounters import REAL_DCPA_M, EncounterSpec, TargetSpec, build, load_set, sets
from rivernav.encounters import imazu_variants as iv
from rivernav.encounters.maps import CHANNEL, MapSpec
from rivernav.env import EnvConfig, RiverEnv, WorldConfig
from rivernav.env.scripted_traffic import Behaviour, ScriptedTraffic
from rivernav.env.traffic import Traffic
from rivernav.errors import RivernavError
from rivernav.scenarios import IMAZU_CASES, imazu_case, open_water


def _env():
    """An env that starts on open water (no river current to solve for the default map)."""
    return RiverEnv(EnvConfig(world=WorldConfig(map_name=open_water())))


@pytest.fixture(scope="module")
def shipped():
    return {name: load_set(name) for name in sets.SETS}


def _all(shipped):
    return [s for specs in shipped.values() for s in specs]


# ----- specs as data ---------------------------------------------------------------------------------
def test_every_shipped_spec_round_trips_through_json_exactly(shipped):
    for spec in _all(shipped):
        again = EncounterSpec.from_dict(json.loads(json.dumps(spec.to_dict())))
        assert again == spec, spec.id
    assert sets.loads(sets.dumps("tuning", shipped["tuning"]), "tuning") == shipped["tuning"]


def test_the_shipped_files_are_what_the_build_makes_byte_for_byte():
    for name in sets.SETS:
        assert sets.dumps(name, build.build_set(name)) == sets.set_path(name).read_text(), name


def test_sets_are_of_the_asked_size_and_hold_the_asked_families(shipped):
    tuning, evaluation = shipped["tuning"], shipped["evaluation"]
    assert 150 <= len(tuning) <= 250 and 150 <= len(evaluation) <= 250
    families = {name: {s.family for s in specs} for name, specs in shipped.items()}
    assert {"imazu", "imazu-mirrored"} <= families["evaluation"]
    assert not {"imazu", "imazu-mirrored"} & families["tuning"]  # the deterministic variants are held out
    assert {"imazu-rotated", "imazu-speed", "imazu-shifted", "imazu-combined", "generated-open",
            "generated-channel"} <= families["tuning"] & families["evaluation"]
    assert len({s.id for s in _all(shipped)}) == len(tuning) + len(evaluation)
    assert all(s.set == name for name, specs in shipped.items() for s in specs)


def _state(spec):
    return np.concatenate([spec.start, spec.goal, *[t.position + t.velocity for t in spec.targets]])


def test_tuning_and_evaluation_share_no_encounter(shipped):
    """No evaluation encounter is (to a metre and a cm/s) any tuning one, on the same water."""
    for e in shipped["evaluation"]:
        for t in shipped["tuning"]:
            if e.map == t.map and len(e.targets) == len(t.targets):
                assert np.abs(_state(e) - _state(t)).max() > 1.0, (e.id, t.id)
    speeds = {s.param["speed_factor"] for s in shipped["tuning"] if s.family.startswith("imazu")} - {1.0}
    assert min(abs(a - b) for a in speeds for b in (*iv.SPEED_FACTORS, 1.0)) >= 0.1 - 1e-9
    for family, key, apart in (("imazu-shifted", "shift_m", 300.0), ("imazu-rotated", "rotation_deg", 5.0)):
        tuning = {s.param["case"]: s.param[key] for s in shipped["tuning"] if s.family == family}
        for s in (s for s in shipped["evaluation"] if s.family == family):
            assert abs(s.param[key] - tuning[s.param["case"]]) >= apart - 1e-9, s.id
    assert build.SET_SEEDS["tuning"] != build.SET_SEEDS["evaluation"]
    seeds = {name: [s.param.get("seed") for s in specs] for name, specs in shipped.items()}
    assert None not in seeds["tuning"] and not set(seeds["tuning"]) & set(seeds["evaluation"])


def test_every_encounter_is_a_real_one(shipped):
    for spec in _all(shipped):
        dcpa, tcpa, seen = spec.straight_cpa()
        real = (dcpa < REAL_DCPA_M) & (seen < tcpa)
        assert real.any(), spec.id
        if spec.family.startswith("generated"):
            assert real.all(), spec.id  # every generated target is on a collision course
        assert iv.start_distance(spec) >= iv.MIN_OWN_START_DISTANCE_M, spec.id  # no target on own ship
        grid = spec.grid()
        assert grid.is_free(np.array([spec.start, spec.goal]), 50.0).all(), spec.id
        assert grid.is_free(np.array([t.position for t in spec.targets])).all(), spec.id


def test_the_sets_cover_being_overtaken_channels_several_targets_and_every_behaviour(shipped):
    for specs in shipped.values():
        generated = [s for s in specs if s.family.startswith("generated")]
        overtaken = [s for s in generated if any(t.encounter == OVERTAKEN for t in s.targets)]
        assert {s.map.kind for s in overtaken} == {"open", CHANNEL} and len(overtaken) >= 20
        assert any(len(s.targets) == 3 for s in generated)
        assert any(s.map.kind == CHANNEL and s.map.bend_deg for s in generated)
        kinds = [t.behaviour.kind for s in generated for t in s.targets]
        for kind, (lo, hi) in {"no-give-way": (0.1, 0.3), "manoeuvre": (0.1, 0.3), "give-way": (0.2, 0.45)}.items():
            assert lo <= kinds.count(kind) / len(kinds) <= hi, kind


def test_a_no_give_way_target_is_a_give_way_vessel_that_holds(shipped):
    for spec in _all(shipped):
        _, theirs, _ = spec.sighted_classes()
        for target, their in zip(spec.targets, theirs):
            if target.behaviour.kind == "no-give-way":
                assert their in ("head-on", GIVE_WAY, "overtaking"), spec.id


# ----- Imazu variants ------------------------------------------------------------------------------
def test_canonical_imazu_specs_are_the_kits_cases(shipped):
    canonical = [s for s in shipped["evaluation"] if s.family == "imazu"]
    assert [s.param["case"] for s in canonical] == list(IMAZU_CASES)
    for spec in canonical:
        case = imazu_case(spec.param["case"])
        designed = designed_encounters(case)
        assert [t.encounter for t in spec.targets] == [designed[k] for k in range(len(designed))]
        np.testing.assert_allclose(spec.traffic()["positions"], case.positions, atol=1e-3)
        np.testing.assert_allclose(spec.traffic()["velocities"], case.velocities, atol=1e-6)
        assert spec.start == tuple(case.start) and spec.goal == tuple(case.goal) and spec.course_deg == 0.0


def test_mirroring_swaps_the_crossing_side_and_rotation_keeps_every_class():
    plain, mirrored = iv.imazu_spec(2, "evaluation", "imazu", 0), iv.imazu_spec(2, "evaluation", "imazu", 0,
                                                                                mirrored=True)
    assert (plain.targets[0].encounter, mirrored.targets[0].encounter) == (GIVE_WAY, STAND_ON)
    assert mirrored.targets[0].velocity == (3.0, 0.0)  # from the west, heading east: on own port side
    for n in (5, 13, 22):
        base, turned = iv.imazu_spec(n, "tuning", "imazu", 0), iv.imazu_spec(n, "tuning", "imazu", 0, rotation_deg=100)
        assert [t.encounter for t in base.targets] == [t.encounter for t in turned.targets]
        assert turned.course_deg == 100.0 and np.isclose(turned.heading, np.deg2rad(-10.0))


def test_speed_scaling_keeps_the_common_point_and_shifting_moves_own_ship_along_track():
    spec = iv.imazu_spec(12, "evaluation", "imazu-speed", 0, speed_factor=1.5)
    dcpa, tcpa, _ = spec.straight_cpa()
    assert np.allclose(dcpa, 0.0, atol=1e-2) and np.allclose(tcpa, 300.0)
    assert np.allclose(np.hypot(*spec.traffic()["velocities"].T), [4.5, 4.5, 4.5])
    shifted = iv.imazu_spec(1, "evaluation", "imazu-shifted", 0, shift_m=-200.0)
    assert shifted.start == (4000.0, 2900.0) and shifted.goal == (4000.0, 4700.0)


def test_a_shift_that_leaves_no_risk_is_drawn_again():
    rng = np.random.default_rng(0)
    for _ in range(5):
        shift, spec = iv.drawn_shift(2, rng, set_name="tuning", family="imazu-shifted", index=0)
        assert 150 <= abs(shift) <= 300 and spec.is_real()  # a 90 deg crossing: only |shift| < ~212 m stays real


# ----- the channel --------------------------------------------------------------------------------
def test_a_channel_map_is_water_of_the_stated_width_round_its_centre_line():
    spec = MapSpec(kind=CHANNEL, width_m=400.0, legs_m=(3000.0, 3000.0), bend_deg=30.0, course_deg=10.0)
    grid = spec.grid()
    assert spec.grid() is grid  # cached
    points, tangent = spec.point_at([500.0, 4500.0])
    normal = np.column_stack((-tangent[:, 1], tangent[:, 0]))
    assert grid.is_free(points + 175.0 * normal).all() and grid.is_free(points - 175.0 * normal).all()
    assert not grid.is_free(points + 230.0 * normal).any() and not grid.is_free(points - 230.0 * normal).any()
    assert np.isclose(np.rad2deg(np.arctan2(*tangent[1][::-1]) - np.arctan2(*tangent[0][::-1])), -30.0)


# ----- scripted traffic in the env --------------------------------------------------------------------
def _case_spec(n, *behaviours):
    spec = iv.imazu_spec(n, "tuning", "imazu", 0)
    targets = tuple(TargetSpec(t.position, t.velocity, b) for t, b in zip(spec.targets, behaviours))
    return EncounterSpec(id="probe", set="tuning", family="imazu", map=spec.map, start=spec.start, goal=spec.goal,
                         course_deg=0.0, speed_mps=3.0, targets=targets)


def _sail(spec, steps, env=None):
    """Own ship holds its course (action 2); the targets' headings (env deg) and states per step."""
    env = env or _env()
    env.reset(seed=0, options=spec.reset_options())
    headings, giving, env.stood_down, env.speeds = [], [], [], []
    for _ in range(steps):
        env.step(2)
        state = env.traffic.state()
        headings.append(np.rad2deg(state["headings"]))
        giving.append(state["giving_way"])
        env.stood_down.append(state["stood_down"])
        env.speeds.append(np.hypot(*state["velocities"].T))
    return env, np.array(headings), np.array(giving)


def test_a_give_way_target_turns_to_starboard_and_a_no_give_way_one_holds():
    # Imazu case 4: the target crosses from own port side, so it is the give-way vessel.
    env, headings, giving = _sail(_case_spec(4, Behaviour("give-way", alteration_deg=35.0)), 40)
    assert isinstance(env.traffic, ScriptedTraffic)
    assert giving.any() and np.isclose(headings.min(), 45.0 - 35.0)  # clockwise: starboard
    first = int(np.argmax(giving[:, 0]))
    assert np.all(np.diff(headings[first:first + 3, 0]) <= 0)  # turning at most 15 deg a step
    assert np.diff(headings[:, 0]).min() >= -15.0 - 1e-9
    _, held, _ = _sail(_case_spec(4, Behaviour("no-give-way")), 40)
    assert np.allclose(held, 45.0)


def test_a_stand_on_target_with_a_give_way_behaviour_holds_and_a_give_way_target_resumes_its_course():
    _, headings, giving = _sail(_case_spec(2, Behaviour("give-way")), 40)  # case 2: own ship gives way
    assert not giving.any() and np.allclose(np.abs(headings), 180.0)
    _, headings, giving = _sail(_case_spec(4, Behaviour("give-way")), 110)
    assert giving.any() and not giving[-1].any() and np.isclose(headings[-1, 0], 45.0)


def test_a_manoeuvre_changes_course_and_speed_at_its_time():
    env, headings, _ = _sail(_case_spec(1, Behaviour("manoeuvre", at_s=50.0, course_change_deg=20.0,
                                                     speed_factor=0.5)), 20)
    assert np.allclose(headings[:9], -90.0) and np.isclose(headings[-1, 0], -110.0)
    assert np.isclose(np.hypot(*env.traffic.velocities[0]), 1.5)


def test_hold_targets_move_exactly_and_the_env_gets_its_own_traffic_back():
    spec = _case_spec(5, Behaviour(), Behaviour("no-give-way"))
    env = _env()
    plain = {"map": spec.grid(), "start": np.array(spec.start), "goal": np.array(spec.goal),
             "traffic": {k: v for k, v in spec.traffic().items() if k != "behaviours"}}
    env.reset(seed=3, options=plain)
    before = [env.step(2)[0] for _ in range(5)]
    assert type(env.traffic) is Traffic
    env, _, _ = _sail(spec, 10, env)
    expected = spec.traffic()["positions"] + 50.0 * spec.traffic()["velocities"]
    np.testing.assert_allclose(env.traffic.positions, expected, atol=1e-9)
    env.reset(seed=3, options=plain)
    assert type(env.traffic) is Traffic
    np.testing.assert_array_equal(np.array([env.step(2)[0] for _ in range(5)]), np.array(before))


def test_a_give_way_target_at_a_bank_stands_down_and_sails_on():
    channel = MapSpec(kind=CHANNEL, width_m=200.0, legs_m=(3000.0, 3000.0))  # straight, heading north
    (own, far, goal), _ = channel.point_at([1000.0, 2200.0, 2500.0])
    west = np.array([-40.0, 0.0])  # southbound, its starboard side is west: 60 m from the bank; head-on
    target = TargetSpec(tuple(far + west), (0.0, -3.0), Behaviour("give-way"))
    spec = EncounterSpec(id="probe", set="tuning", family="generated-channel", map=channel, start=tuple(own),
                         goal=tuple(goal), course_deg=0.0, speed_mps=3.0, targets=(target,))
    env, headings, giving = _sail(spec, 45)
    stood, speeds = np.array(env.stood_down)[:, 0], np.array(env.speeds)[:, 0]
    assert giving.any() and stood.any()  # it began to give way, and gave up at the bank
    blocked = np.flatnonzero(speeds == 0.0)
    assert len(blocked) and stood[blocked].all() and not giving[blocked[0]:].any()  # no new alteration
    assert (speeds[blocked[-1] + 1:] == 3.0).all() and np.isclose(headings[-1, 0], -90.0)  # it sails on
    assert np.hypot(*env.traffic.velocities[0]) == 3.0 and spec.grid().is_free(env.traffic.positions).all()


def test_a_channel_spec_resets_the_env_along_its_channel(shipped):
    spec = next(s for s in shipped["tuning"] if s.map.kind == CHANNEL and s.map.bend_deg)
    env = _env()
    spec.check_speed(env.speed)
    env.reset(seed=0, options=spec.reset_options())
    assert env.grid is spec.grid() and np.isclose(env.heading, spec.heading)
    assert isinstance(env.traffic, ScriptedTraffic) and len(env.traffic.positions) == len(spec.targets)


def test_bad_behaviours_are_refused_and_leave_the_env_as_it_was():
    env = _env()
    spec = _case_spec(5, Behaviour(), Behaviour())
    options = spec.reset_options()
    env.reset(seed=0, options=options)
    for bad, words in (([{"kind": "hold"}], "2 targets"), ([{"kind": "wander"}] * 2, "behaviour must be"),
                       ([{"kind": "hold", "speed": 1}] * 2, "unknown behaviour setting"),
                       ({"kind": "hold"}, "must be a list")):
        options["traffic"]["behaviours"] = bad
        with pytest.raises(RivernavError, match=words):
            env.reset(seed=0, options=options)
        assert isinstance(env.traffic, ScriptedTraffic) and len(env.traffic.positions) == 2
    with pytest.raises(RivernavError, match="timed for own ship"):
        spec.check_speed(2.5)
    with pytest.raises(RivernavError, match="never spawned"):
        ScriptedTraffic(spec.grid(), []).spawn()
    with pytest.raises(RivernavError, match="not an encounter spec"):
        EncounterSpec.from_dict({"id": "x"})
