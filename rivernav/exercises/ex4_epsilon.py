"""Exercise 4: the epsilon-greedy schedule, per step. When does exploration stop, and how much of it is there?

The paper's Table 1 gives epsilon 0.9, decay 0.995, floor 0.1, but not *per what* it decays. The kit's
`DQNConfig` decays it once per environment step (`epsilon_schedule="step"`, the default; notebook 07 says
why). The student writes four small functions of that per-step schedule:

- `epsilon_at(t, epsilon_start, epsilon_decay, epsilon_min)`: the epsilon the agent uses for its action
  at step t (t = 0 is the first action): eps_t = max(eps_min, eps_start * decay**t);
- `decays_to_floor(epsilon_start, epsilon_decay, epsilon_min)`: the first step whose action uses the
  floor, the smallest n with eps_start * decay**n <= eps_min (0 if already there);
- `floor_episode(steps_per_episode, epsilon_start, epsilon_decay, epsilon_min)`: the episode (counting
  from 1) whose actions first use the floor, with episodes of a fixed length;
- `random_actions(total_steps, epsilon_start, epsilon_decay, epsilon_min)`: the expected number of
  random (exploratory) actions among the first `total_steps`, the sum of eps_t: a geometric series up
  to the floor, then eps_min per step.

The check has no formula of its own: it runs the kit's own `DQNAgent.act` and `DQNAgent.observe` on the
agent's exploration state and reads the epsilon it uses at every step, and counts its random actions.
"""

from __future__ import annotations

from functools import lru_cache
from types import SimpleNamespace

import numpy as np

from rivernav.dqn import DQNAgent, DQNConfig, ReplayBuffer
from rivernav.exercises.feedback import Feedback, NotAttempted, call_student

NAME = "Exercise 4 (the epsilon schedule)"
PAPER = (0.9, 0.995, 0.1)  # paper Table 1: epsilon start, multiplicative decay, floor
# (start, decay, floor): the paper's; another common one; already at the floor; a slow decay; an exact power of 2.
FLOOR_CASES = (PAPER, (1.0, 0.99, 0.05), (0.5, 0.9, 0.5), (0.9, 0.999, 0.01), (1.0, 0.5, 0.125))
STEPS = (0, 1, 2, 10, 100, 438, 439, 440, 5000)  # around the paper's floor at 439, and far beyond it
# Steps per episode: a short river, one that ends just before the floor, exactly at it, a long one.
STEP_CASES = (50, 200, 439, 440, 1000)
TOTALS = (100, 439, 1000, 20_000)  # before, at and after the floor; the replay buffer's size
TOLERANCE = 1e-9  # relative: epsilon counts as at the floor within rounding of repeated multiplication


class ExplorationState(SimpleNamespace):
    """The part of a `DQNAgent` that explores, run by the agent's own `act` and `observe`.

    Building a real agent's networks and Adam plays no part in epsilon; `q_values` here stands in for
    the network and counts the greedy actions, so every other action was a random one.
    """

    greedy_actions: int = 0

    def act(self, obs, greedy: bool = False) -> int:
        return DQNAgent.act(self, obs, greedy)

    def observe(self, *transition) -> None:
        DQNAgent.observe(self, *transition)

    def end_episode(self) -> None:
        DQNAgent.end_episode(self)

    def decay_epsilon(self) -> None:
        DQNAgent.decay_epsilon(self)

    def __call__(self, obs) -> int:
        return DQNAgent.__call__(self, obs)  # the greedy action, through q_values below

    def numpy_greedy(self, obs) -> int:
        return self(obs)  # the agent's fast greedy path while exploring: here the same counted action

    def q_values(self, obs) -> np.ndarray:
        self.greedy_actions += 1
        return np.zeros(self.n_actions)


def _agent(start: float, decay: float, floor: float, seed: int = 0) -> ExplorationState:
    config = DQNConfig(epsilon_start=start, epsilon_decay=decay, epsilon_min=floor, epsilon_schedule="step",
                       buffer_size=64, batch_size=1)
    return ExplorationState(config=config, epsilon=config.epsilon_start, buffer=ReplayBuffer(64, 2), n_actions=5,
                            rng=np.random.default_rng(seed))


@lru_cache(maxsize=64)
def agent_epsilons(start: float, decay: float, floor: float, total_steps: int) -> np.ndarray:
    """The epsilon the kit's DQNAgent uses for its action at each step 0..total_steps-1 (per-step schedule)."""
    agent = _agent(start, decay, floor)
    obs = np.zeros(2, np.float32)
    used = np.empty(total_steps)
    for t in range(total_steps):
        used[t] = agent.epsilon  # act() at step t draws against this value
        agent.observe(obs, 0, 0.0, obs, False, False)
    return used


def agent_floor_step(start: float, decay: float, floor: float, limit: int = 10_000) -> int:
    """The first step whose action the kit's DQNAgent chooses with epsilon at the floor."""
    at_floor = np.flatnonzero(agent_epsilons(start, decay, floor, limit) <= floor * (1 + TOLERANCE))
    return int(at_floor[0]) if len(at_floor) else limit


def agent_random_actions(total_steps: int, start: float, decay: float, floor: float, seed: int = 0) -> int:
    """Random actions the kit's DQNAgent actually takes in `total_steps` seeded steps (one sample of the sum)."""
    agent = _agent(start, decay, floor, seed)
    obs = np.zeros(2, np.float32)
    for _ in range(total_steps):
        agent.observe(obs, agent.act(obs), 0.0, obs, False, False)
    return total_steps - agent.greedy_actions


def check(epsilon_at, decays_to_floor=None, floor_episode=None, random_actions=None) -> Feedback:
    """Check each part given against the kit's DQNAgent; a part left as a stub is reported as not attempted."""
    fb = Feedback(NAME)
    parts = (("epsilon_at", epsilon_at, _check_epsilon), ("decays_to_floor", decays_to_floor, _check_floor),
             ("floor_episode", floor_episode, _check_episode), ("random_actions", random_actions, _check_random))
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


def _check_epsilon(fb: Feedback, epsilon_at) -> None:
    for start, decay, floor in FLOOR_CASES:
        used = agent_epsilons(start, decay, floor, max(STEPS) + 2)
        got = [call_student(fb, "epsilon_at", epsilon_at, t, start, decay, floor) for t in STEPS]
        bad = [(t, g, used[t]) for t, g in zip(STEPS, got, strict=True)
               if not isinstance(g, (int, float, np.floating)) or not np.isclose(g, used[t], rtol=1e-9, atol=0)]
        shifted = all(isinstance(g, (int, float, np.floating)) and np.isclose(g, used[t + 1])
                      for t, g in zip(STEPS, got, strict=True))
        hint = ("off by one step: the first action (t = 0) uses epsilon_start, the decay comes after it"
                if shifted else "eps_t = max(floor, start * decay**t): the decay compounds and stops at the floor")
        fb.ok(not bad, f"epsilon_at({start}, {decay}, {floor}) matches the agent at steps {STEPS[0]}..{STEPS[-1]}",
              f"epsilon_at(t, {start}, {decay}, {floor}): " + "; ".join(
                  f"t={t}: yours {g!r}, the agent's {w:.6g}" for t, g, w in bad[:3]) + f". {hint}")


def _check_floor(fb: Feedback, decays_to_floor) -> None:
    for start, decay, floor in FLOOR_CASES:
        got = call_student(fb, "decays_to_floor", decays_to_floor, start, decay, floor)
        want = agent_floor_step(start, decay, floor)
        fb.ok(got == want, f"decays_to_floor({start}, {decay}, {floor}) = {want}",
              f"decays_to_floor({start}, {decay}, {floor}) returned {got!r}, but the kit's DQNAgent first acts at "
              f"the floor at step {want}. Solve start * decay**n <= floor for the smallest whole n "
              "(logarithms, then round up; 0 if already there)")


def _check_episode(fb: Feedback, floor_episode) -> None:
    start, decay, floor = PAPER
    n = agent_floor_step(*PAPER)
    for steps in STEP_CASES:
        got = call_student(fb, "floor_episode", floor_episode, steps, start, decay, floor)
        want = n // steps + 1  # the episode that holds step n, episodes of `steps` steps counted from 1
        fb.ok(got == want, f"floor_episode({steps} steps/episode, paper values) = {want}",
              f"floor_episode({steps}, {start}, {decay}, {floor}) returned {got!r}; the agent first acts at the "
              f"floor at step {n} (counting from 0), which falls in episode {want} (counting from 1). The floor "
              "comes after a fixed number of *steps*, however long an episode is")


def _check_random(fb: Feedback, random_actions) -> None:
    start, decay, floor = PAPER
    for total in TOTALS:
        got = call_student(fb, "random_actions", random_actions, total, start, decay, floor)
        want = float(agent_epsilons(start, decay, floor, total).sum())
        ok = isinstance(got, (int, float, np.floating)) and np.isclose(got, want, rtol=1e-6)
        fb.ok(ok, f"random_actions({total:,}) = {want:,.2f}",
              f"random_actions({total}, paper values) returned {got!r}, expected {want:,.2f}: the expected count "
              "is the sum over steps of the chance of a random action, sum_t eps_t (a geometric series "
              "start (1 - decay**n) / (1 - decay) up to the floor step n, then floor per step)")
    sampled = agent_random_actions(TOTALS[-1], *PAPER)
    fb.note(f"The kit's DQNAgent.act, run for {TOTALS[-1]:,} seeded steps, took {sampled:,} random actions; the "
            f"expectation is {agent_epsilons(*PAPER, TOTALS[-1]).sum():,.1f}.")


def _explain(fb: Feedback) -> None:
    n = agent_floor_step(*PAPER)
    fb.note(f"With the paper's 0.9 x 0.995^t and floor 0.1, the agent first acts at the floor at step {n}: "
            "within its first two or three voyages. From then on one action in ten is random. DQNConfig decays "
            "per step because, measured on RiverEnv, that learnt faster than decaying per episode, which would "
            "explore for as many *episodes* (notebook 07, section 3).")
