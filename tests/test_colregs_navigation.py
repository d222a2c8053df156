import numpy as np
import pytest

from rivernav.colregs import GIVE_WAY, HEAD_ON, STAND_ON
from rivernav.colregs_runs.imazu import designed_encounters, run_imazu_case
from rivernav.colregs_runs.navigation import RuleAwareFusion
from rivernav.env import ACTION_TURNS, EnvConfig
from rivernav.env.observation import observe
from rivernav.scenarios import imazu_case, open_water

SPEED, STEP, RANGE, VSCALE = 3.0, np.deg2rad(15.0), 500.0, 6.0
PORT_ACTION = int(np.flatnonzero(ACTION_TURNS == 2)[0])  # CCW is port
HARD_STARBOARD = int(np.flatnonzero(ACTION_TURNS == -2)[0])


class PortLovingFusion:
    """A stand-in RouteFusion: no land, no vessel shield, flat Q, the route bearing far to port."""

    margin, land_stop, vessel = 0.5, 0.0, None

    class follower:
        @staticmethod
        def turn_errors(obs):
            return np.abs(ACTION_TURNS - 2.0)  # the port-most action follows the "route" best

    def q_values(self, obs):
        return np.zeros(len(ACTION_TURNS))

    def land_range(self, obs):
        return np.full(len(ACTION_TURNS), 1e4)

    def __call__(self, obs):
        return PORT_ACTION


def observation(target_position, target_velocity):
    """Own ship at the centre of open water heading north at SPEED; one target (world frame)."""
    grid = open_water()
    own = np.array([4000.0, 4000.0])
    obs, _ = observe(grid, own, np.pi / 2, np.array([0.0, SPEED]), own + [0.0, 2000.0],
                     own + np.array([[0.0, 100.0 * k] for k in range(1, 6)]),
                     own + np.atleast_2d(target_position), np.atleast_2d(target_velocity), RANGE, VSCALE)
    return obs


def fusion():
    return RuleAwareFusion(PortLovingFusion(), SPEED, STEP, RANGE, VSCALE)


def test_head_on_target_makes_it_turn_hard_to_starboard():
    policy = fusion()
    action = policy(observation([0.0, 450.0], [0.0, -SPEED]))
    assert action == HARD_STARBOARD
    assert policy.last_rule.startswith("give-way")


def test_give_way_crossing_from_starboard_turns_to_starboard():
    policy = fusion()
    assert policy(observation([300.0, 300.0], [-SPEED, 0.0])) == HARD_STARBOARD


def test_stand_on_keeps_course_and_speed_while_the_give_way_vessel_is_far():
    policy = fusion()  # the route's fusion would turn hard to port
    action = policy(observation([-330.0, 330.0], [SPEED, 0.0]))  # crossing from port, 467 m off
    assert ACTION_TURNS[action] == 0 and policy.last_rule == "stand-on: keep course and speed"


def test_stand_on_never_turns_to_port_for_a_vessel_on_its_port_side():
    from rivernav.colregs_runs.navigation import HOLD_DOUBT_STEPS

    policy = fusion()
    obs = observation([-200.0, 200.0], [SPEED, 0.0])  # 283 m, on collision course, 43 s from 100 m: in extremis
    for _ in range(HOLD_DOUBT_STEPS - 1):  # one step's estimate is not yet enough to leave her course
        assert ACTION_TURNS[policy(obs)] == 0 and policy.last_rule == "stand-on: keep course and speed"
    action = policy(obs)
    assert ACTION_TURNS[action] <= 0  # the route's fusion wants hard port: Rule 17(c) forbids it
    assert policy.last_rule == "stand-on: in extremis"
    assert policy(observation([-190.0, 180.0], [SPEED, 0.0])) == action  # once acting, she keeps acting


def test_stand_on_holds_against_a_slow_overtaker_inside_the_range_while_she_is_minutes_away():
    from rivernav.colregs_runs.navigation import EXTREMIS_RANGE

    policy = fusion()
    for _ in range(3):  # dead astern at 280 m, gaining 1 m/s: 180 s from the extremis pass
        action = policy(observation([0.0, -280.0], [0.0, SPEED + 1.0]))
    assert ACTION_TURNS[action] == 0 and policy.last_rule == "stand-on: keep course and speed"
    for _ in range(3):  # within EXTREMIS_RANGE she is close enough to act on, however slowly she gains
        action = policy(observation([0.0, -(EXTREMIS_RANGE - 20.0)], [0.0, SPEED + 1.0]))
    assert policy.last_rule == "stand-on: in extremis"


def test_time_within_solves_for_the_first_time_inside_the_distance():
    from rivernav.colregs_runs.passing import time_within

    t = time_within([[300.0, 0.0], [50.0, 0.0], [300.0, 0.0], [300.0, 200.0]],
                    [[-6.0, 0.0], [-1.0, 0.0], [6.0, 0.0], [-6.0, 0.0]], 100.0)
    assert t[0] == pytest.approx(200.0 / 6.0) and t[1] == 0.0 and np.isinf(t[2]) and np.isinf(t[3])


def test_a_class_is_frozen_at_the_first_risk_and_held():
    policy = fusion()
    policy(observation([0.0, 450.0], [0.0, -SPEED]))  # head-on
    assert policy.duties.frozen == {0: HEAD_ON}
    policy(observation([60.0, 400.0], [-2.0, -SPEED]))  # the same vessel, now seen as crossing from starboard
    assert policy.duties.frozen == {0: HEAD_ON}


def test_with_speed_levels_the_actions_carry_the_speed_index():
    policy = RuleAwareFusion(PortLovingFusion(), SPEED, STEP, RANGE, VSCALE, speed_levels=(1.0, 0.5, 0.0))
    assert policy(observation([3000.0, 0.0], [0.0, 0.0])) == PORT_ACTION  # nothing near: full speed
    policy.level = 1
    assert policy.act("test", PORT_ACTION) == PORT_ACTION + len(ACTION_TURNS)


def test_without_traffic_the_fusion_decides():
    policy = fusion()
    assert policy(observation([3000.0, 0.0], [0.0, 0.0])) == PORT_ACTION  # out of sensor range
    assert policy.last_rule == "fusion"


def test_classes_seen_from_the_observation_match_the_world_frame():
    from rivernav.colregs_runs.duties import current_classes, observation_targets

    targets = observation_targets(observation([0.0, 450.0], [0.0, -SPEED]), RANGE, VSCALE, SPEED)
    assert list(current_classes(targets)) == [HEAD_ON]
    np.testing.assert_allclose(targets.positions, [[450.0, 0.0]], atol=1e-9)  # dead ahead in the body frame
    np.testing.assert_allclose(targets.velocities, [[-2 * SPEED, 0.0]], atol=1e-9)  # closing at twice our speed


# ----- the Imazu runner, with a navigator that holds its course -------------------------------------
class Straight:
    """Sails north at 3 m/s among the case's targets: the runner's plumbing without a planner or DQN."""

    class env:
        speed = 3.0
        config = EnvConfig()

    def navigate(self, grid, start, goal, traffic, seed, route=None):
        steps = 130
        t = np.arange(steps + 1)[:, None] * 5.0
        own = np.asarray(start) + t * [0.0, 3.0]
        targets = [traffic["positions"] + k * 5.0 * traffic["velocities"] for k in range(steps + 1)]
        gaps = [np.hypot(*(tg - p).T).min() for tg, p in zip(targets, own)]

        class Record:
            trajectory, traffic, success, outcome = own, targets, False, "vessel"
            min_clearance_vessel, path_length = float(min(gaps)), float(3.0 * 5.0 * steps)
        Record.steps = steps
        return Record


def test_runner_scores_a_course_holding_ship_as_non_compliant():
    run = run_imazu_case(Straight(), 1)
    (a,) = run.encounters
    assert a.kind == HEAD_ON and not a.checks["starboard"] and not a.compliant
    assert run.summary()["compliance"] == 0.0


def test_designed_encounters_name_each_target():
    assert designed_encounters(imazu_case(2)) == {0: GIVE_WAY}
    assert designed_encounters(imazu_case(13)) == {0: HEAD_ON, 1: STAND_ON, 2: STAND_ON}


# ----- the committed give-way manoeuvre -------------------------------------------------------------
def test_manoeuvre_separations_sail_each_course_change_forward():
    from rivernav.colregs_runs.passing import manoeuvre_separations

    ahead, closing = np.array([[450.0, 0.0]]), np.array([[-2 * SPEED, 0.0]])  # head-on, body frame
    sep, crossed, port = manoeuvre_separations(ahead, closing, SPEED, [0.0, -np.pi / 2, np.pi / 2],
                                               np.deg2rad(30), 5.0, 180.0)
    assert sep[0, 0] == pytest.approx(0.0, abs=1e-6)  # holding on: they meet
    assert sep[1, 0] > 150.0 and sep[2, 0] > 150.0  # a quarter turn either way opens the pass
    assert not crossed.any()  # a head-on target's course line is never crossed ahead of it here
    assert port[1, 0] and not port[2, 0]  # to starboard she passes on our port side (Rule 14), to port not


def test_manoeuvre_separations_see_a_crossing_ahead_of_the_target():
    from rivernav.colregs_runs.passing import manoeuvre_separations

    # A slow target 200 m to starboard, 100 m ahead, heading to our port side: holding course we pass its bow.
    position, relative = np.array([[100.0, -200.0]]), np.array([[-SPEED, 0.5]])
    _, crossed, _ = manoeuvre_separations(position, relative, SPEED, [0.0, np.pi / 2], np.deg2rad(30), 5.0, 180.0)
    assert crossed[0, 0] and not crossed[1, 0]  # turning to sail beside it never crosses its course line


def test_give_way_commits_to_one_course_and_resumes_the_route_when_clear():
    from rivernav.colregs_runs.navigation import MIN_HOLD_STEPS

    policy = fusion()
    head_on = observation([0.0, 450.0], [0.0, -SPEED])
    assert policy(head_on) == HARD_STARBOARD and policy.last_rule == "give-way: manoeuvre"
    course = policy.course
    assert course < np.pi / 2 - np.deg2rad(29)  # at least 30 deg to starboard of north (CCW radians)
    for _ in range(MIN_HOLD_STEPS - 1):  # the target still closing: the manoeuvre is held
        policy(head_on)
        assert policy.course == course
    clear = observation([3000.0, 0.0], [0.0, 0.0])  # nothing in range any more
    for _ in range(MIN_HOLD_STEPS):
        policy(clear)
    assert policy.course is None and policy.last_rule == "fusion"


def test_a_head_on_target_never_gets_a_port_manoeuvre():
    policy = fusion()
    policy(observation([0.0, 450.0], [0.0, -SPEED]))
    assert policy.course < np.pi / 2  # starboard of our north heading
    policy.reset()
    assert policy.course is None and policy.held == 0


# ----- the duty book: classes frozen per vessel -----------------------------------------------------------
def targets_at(positions, velocities, ids=None, age=5):
    from rivernav.colregs_runs.duties import Targets

    positions, velocities = np.atleast_2d(positions).astype(float), np.atleast_2d(velocities).astype(float)
    n = len(positions)
    return Targets(np.arange(n) if ids is None else np.asarray(ids), positions, velocities, np.full(n, age),
                   np.array([SPEED, 0.0]))


def test_a_young_track_is_pending_not_frozen():
    from rivernav.colregs_runs.duties import DutyBook

    book = DutyBook(200.0, 150.0)
    book.update(targets_at([[400.0, 0.0]], [[-2 * SPEED, 0.0]], age=1))  # head-on, first seen
    assert book.frozen == {} and book.pending.tolist() == [True]
    book.update(targets_at([[370.0, 0.0]], [[-2 * SPEED, 0.0]], age=3))
    assert book.frozen == {0: HEAD_ON} and not book.pending.any()


def test_an_overtaking_duty_lasts_until_own_ship_is_well_ahead_of_her():
    from rivernav.colregs import OVERTAKING
    from rivernav.colregs_runs.duties import OVERTAKE_CLEAR, RELEASE_STEPS, DutyBook

    book = DutyBook(200.0, 150.0)
    slow = [-SPEED * 0.6, 0.0]  # she sails our way at 0.4 x our speed: relative velocity -0.6 x ours
    book.update(targets_at([[300.0, 20.0]], [slow]))
    assert book.frozen == {0: OVERTAKING}
    book.update(targets_at([[-160.0, 150.0]], [slow]))  # abeam and opening, but only 160 m ahead of her
    assert book.frozen == {0: OVERTAKING}
    assert RELEASE_STEPS >= 2  # one estimate is never evidence enough to end a duty
    for _ in range(RELEASE_STEPS - 1):
        book.update(targets_at([[-OVERTAKE_CLEAR - 10.0, 150.0]], [slow]))
        assert book.frozen == {0: OVERTAKING}  # the end needs RELEASE_STEPS steps of evidence
    book.update(targets_at([[-OVERTAKE_CLEAR - 10.0, 150.0]], [slow]))
    assert book.frozen == {}


def test_a_vessel_out_of_sight_drops_its_duty():
    from rivernav.colregs_runs.duties import DutyBook

    book = DutyBook(200.0, 150.0)
    book.update(targets_at([[400.0, 0.0]], [[-2 * SPEED, 0.0]], ids=[7]))
    assert book.frozen == {7: HEAD_ON}
    book.update(targets_at(np.empty((0, 2)), np.empty((0, 2)), ids=np.array([], int)))
    assert book.frozen == {}


def test_a_vessel_that_closes_again_keeps_the_class_it_had():
    from rivernav.colregs_runs.duties import RELEASE_STEPS, DutyBook

    book = DutyBook(200.0, 150.0)
    book.update(targets_at([[400.0, 0.0]], [[-2 * SPEED, 0.0]]), heading=0.3)
    assert book.frozen == {0: HEAD_ON} and book.memory == {0: (HEAD_ON, 0.3)}
    for _ in range(RELEASE_STEPS):
        book.update(targets_at([[-200.0, 100.0]], [[-2 * SPEED, 0.0]]))  # past and clear: the duty ends
    assert book.frozen == {} and book.memory == {0: (HEAD_ON, 0.3)}
    # she is a risk again, seen now 18 deg on the starboard bow (a crossing read afresh); the class stays head-on
    book.update(targets_at([[300.0, -100.0]], [[-2 * SPEED, 0.0]]))
    assert book.frozen == {0: HEAD_ON}


def test_a_vessel_whose_course_swings_holds_no_class():
    from rivernav.colregs_runs.duties import RELEASE_STEPS, UNSTEADY_DEG, DutyBook

    book = DutyBook(200.0, 150.0)
    book.update(targets_at([[400.0, 0.0]], [[-2 * SPEED, 0.0]]))
    assert book.frozen == {0: HEAD_ON}
    swing = np.deg2rad(UNSTEADY_DEG + 10.0)  # her course over ground turns by more than the steady limit
    ground = SPEED * np.array([-np.cos(swing), -np.sin(swing)])
    for _ in range(RELEASE_STEPS):
        assert book.frozen == {0: HEAD_ON}  # one swung estimate does not end the duty
        book.update(targets_at([[380.0, 0.0]], [ground - [SPEED, 0.0]]))
    assert book.frozen == {} and book.memory == {}


def test_a_young_tracks_raw_course_does_not_count_as_a_swing():
    from rivernav.colregs_runs.duties import SETTLED_TRACK_STEPS, UNSTEADY_DEG, DutyBook

    book = DutyBook(200.0, 150.0)
    swing = np.deg2rad(UNSTEADY_DEG + 30.0)
    raw = SPEED * np.array([-np.cos(swing), -np.sin(swing)]) - [SPEED, 0.0]
    book.update(targets_at([[420.0, 0.0]], [raw], age=1))  # the first raw sample: course far off
    book.update(targets_at([[400.0, 0.0]], [[-2 * SPEED, 0.0]], age=SETTLED_TRACK_STEPS))
    assert book.frozen == {0: HEAD_ON}



def test_a_risk_seen_on_a_young_track_is_read_when_the_track_settles():
    from rivernav.colregs import OVERTAKEN
    from rivernav.colregs_runs.duties import DutyBook

    book = DutyBook(200.0, 150.0)
    overtaker = [[0.5, 0.0]]  # she comes up from astern half a metre a second faster
    book.update(targets_at([[-450.0, 150.0]], overtaker, age=1))  # a pass 150 m off: a risk, class not read
    assert book.frozen == {} and book.pending.tolist() == [True]
    book.update(targets_at([[-440.0, 230.0]], overtaker, age=3))  # settled estimate: a pass 230 m off
    assert book.frozen == {0: OVERTAKEN}  # Rule 7(a): the risk once seen is deemed to exist


def test_no_port_turn_past_the_course_at_first_risk_while_a_head_on_vessel_closes():
    policy = fusion()
    obs = observation([0.0, 450.0], [0.0, -SPEED])
    policy(obs)  # head-on: the class is frozen with own heading north
    targets = policy.targets_of(obs)
    limits = policy.encounter_limits(targets, np.pi / 2)
    assert limits.tolist() == (ACTION_TURNS <= 0).tolist()  # starboard or hold only
    turned = policy.encounter_limits(targets, np.pi / 2 - np.deg2rad(45))  # after a 45 deg starboard turn
    assert turned.all()  # turning back to port toward the course at first risk is allowed


def test_coasting_tracks_keep_a_vessel_whose_sample_fell_outside_the_range():
    from rivernav.colregs_runs.duties import env_targets
    from rivernav.env import RiverEnv
    env = RiverEnv(EnvConfig.from_settings({"n_obstacles": 40, "traffic": {"kind": "paper", "observation_noise": 0.1,
                                                                           "tracking": True}}))
    env.reset(seed=3)
    for _ in range(60):  # sail on until a vessel is in sight
        seen = env_targets(env)
        if len(seen):
            break
        env.step(int(np.flatnonzero(ACTION_TURNS == 0)[0]))
    assert len(seen) > 0
    env.sensor.tracker.detected[:] = False  # every sample fell outside the range this step: the tracks coast
    assert len(env.tracks().vessel) == 0  # what the other navigators see
    assert set(env_targets(env).ids) == set(seen.ids)  # the rule-aware navigator keeps its vessels
