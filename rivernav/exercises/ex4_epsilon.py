"""Exercise 4: tune epsilon. When does 0.9 x 0.995^n hit the 0.1 floor, per episode and per step?

The paper's Table 1 gives epsilon 0.9, decay 0.995, floor 0.1, but not *per what* it decays. The
student writes three small functions:

- `decays_to_floor(epsilon_start, epsilon_decay, epsilon_min)`: how many decays until the floor;
- `decay_for(epsilon_start, epsilon_min, n)`: the decay that reaches the floor after exactly n decays;
- `floor_episode(steps_per_episode, epsilon_start, epsilon_decay, epsilon_min)`: with the per-step
  schedule, the (1-based) episode during which epsilon reaches its floor.

The check does not use a formula of its own: it runs the kit's own `DQNAgent.end_episode` (per episode)
and `DQNAgent.observe` (per step) under `DQNConfig.epsilon_schedule` "episode" or "step", and counts.
"""

from __future__ import annotations

from functools import lru_cache
from types import SimpleNamespace

import numpy as np

from rivernav.dqn import DQNAgent, DQNConfig, ReplayBuffer
from rivernav.exercises.feedback import Feedback, NotAttempted, call_student

NAME = "Exercise 4 (tune epsilon)"
PAPER = (0.9, 0.995, 0.1)  # paper Table 1: epsilon start, multiplicative decay, floor
# (start, decay, floor): the paper's; another common one; already at the floor; a slow decay; an exact power of 2.
FLOOR_CASES = (PAPER, (1.0, 0.99, 0.05), (0.5, 0.9, 0.5), (0.9, 0.999, 0.01), (1.0, 0.5, 0.125))
# (start, floor, n): explore for 500 or 200 episodes, or drop to the floor at the first decay.
DECAY_CASES = ((0.9, 0.1, 500), (1.0, 0.05, 200), (0.9, 0.1, 1))
# Steps per episode under the per-step schedule: a short river, exactly the floor, a long one (paper values).
STEP_CASES = (50, 200, 439, 1000)
TOLERANCE = 1e-9  # relative: epsilon counts as at the floor within rounding of repeated multiplication


class ExplorationState(SimpleNamespace):
    """The part of a `DQNAgent` that explores: its config, epsilon and buffer, run by the agent's own methods.

    Building a real agent's networks and Adam costs seconds (torch's first optimiser import) and plays
    no part in epsilon; `DQNAgent.end_episode` / `observe` are called on this state instead.
    """

    def end_episode(self) -> None:
        DQNAgent.end_episode(self)

    def observe(self, *transition) -> None:
        DQNAgent.observe(self, *transition)

    def _decay_epsilon(self) -> None:
        DQNAgent._decay_epsilon(self)


def _agent(start: float, decay: float, floor: float, schedule: str) -> ExplorationState:
    config = DQNConfig(epsilon_start=start, epsilon_decay=decay, epsilon_min=floor, epsilon_schedule=schedule,
                       buffer_size=64, batch_size=1)
    return ExplorationState(config=config, epsilon=config.epsilon_start, buffer=ReplayBuffer(64, 2))


@lru_cache(maxsize=64)
def agent_decays_to_floor(start: float, decay: float, floor: float, limit: int = 100_000) -> int:
    """Episodes the kit's DQNAgent (per-episode schedule) needs to reach the floor."""
    agent = _agent(start, decay, floor, "episode")
    n = 0
    while agent.epsilon > floor * (1 + TOLERANCE) and n < limit:
        agent.end_episode()
        n += 1
    return n


@lru_cache(maxsize=64)
def agent_floor_episode(steps_per_episode: int, start: float, decay: float, floor: float) -> int:
    """The episode (1-based) in which the kit's DQNAgent with the per-step schedule reaches the floor."""
    agent = _agent(start, decay, floor, "step")
    obs = np.zeros(2, np.float32)
    episode = 0
    while agent.epsilon > floor * (1 + TOLERANCE):
        episode += 1
        for _ in range(steps_per_episode):
            agent.observe(obs, 0, 0.0, obs, False, False)
            if agent.epsilon <= floor * (1 + TOLERANCE):
                break
        agent.end_episode()
    return episode


def check(decays_to_floor, decay_for=None, floor_episode=None) -> Feedback:
    """Check the three parts against the kit's DQNAgent; parts left as stubs are reported as not attempted."""
    fb = Feedback(NAME)
    parts = (("decays_to_floor", decays_to_floor, _check_floor), ("decay_for", decay_for, _check_decay),
             ("floor_episode", floor_episode, _check_episode))
    attempted = 0
    for name, fn, part in parts:
        if fn is None:
            continue
        try:
            part(fb, fn)
            attempted += 1
        except NotAttempted:
            fb.ok(False, "", f"{name}: not attempted yet (still raises NotImplementedError)")
    fb.attempted = attempted > 0
    if fb.attempted:
        _explain(fb)
    return fb


def _check_floor(fb: Feedback, decays_to_floor) -> None:
    for start, decay, floor in FLOOR_CASES:
        got = call_student(fb, "decays_to_floor", decays_to_floor, start, decay, floor)
        want = agent_decays_to_floor(start, decay, floor)
        fb.ok(got == want, f"decays_to_floor({start}, {decay}, {floor}) = {want}",
              f"decays_to_floor({start}, {decay}, {floor}) returned {got!r}, but the kit's DQNAgent reaches the "
              f"floor after {want} decays. Solve start * decay**n <= floor for the smallest whole n "
              "(logarithms, then round up; 0 if already there)")


def _check_decay(fb: Feedback, decay_for) -> None:
    for start, floor, n in DECAY_CASES:
        d = call_student(fb, "decay_for", decay_for, start, floor, n)
        if d is None:
            continue
        valid = isinstance(d, (float, int, np.floating)) and 0 < float(d) < 1
        got = agent_decays_to_floor(start, float(d), floor, limit=10 * n + 10) if valid else None
        fb.ok(got == n, f"decay_for({start}, {floor}, {n}) = {float(d):.6f}: the agent reaches the floor after "
              f"exactly {n} episodes",
              f"decay_for({start}, {floor}, {n}) returned {d!r}: with it the kit's agent reaches the floor after "
              f"{got} episodes, not {n}. The decay is a ratio per episode: solve start * d**n = floor for d")


def _check_episode(fb: Feedback, floor_episode) -> None:
    start, decay, floor = PAPER
    for steps in STEP_CASES:
        got = call_student(fb, "floor_episode", floor_episode, steps, start, decay, floor)
        want = agent_floor_episode(steps, start, decay, floor)
        fb.ok(got == want, f"floor_episode({steps} steps/episode, paper values) = {want}",
              f"floor_episode({steps}, {start}, {decay}, {floor}) returned {got!r}; the kit's agent with "
              f"epsilon_schedule='step' reaches the floor during episode {want} (episodes count from 1): the "
              "floor comes after a fixed number of *steps*, however long an episode is")


def _explain(fb: Feedback) -> None:
    steps = agent_decays_to_floor(*PAPER)
    fb.note(f"With the paper's 0.9 x 0.995^n and floor 0.1, epsilon floors after {steps} decays. Per step that "
            f"is {steps} steps, about two episodes of a 200-400 step river route, while the replay buffer "
            f"(20,000 transitions) is not yet a tenth full: the agent stops exploring before it has seen the "
            "river. Per episode it explores for ~440 episodes, which is why DQNConfig decays per episode.")
