"""Exercise 3: design a reward term that keeps the vessel away from traffic, and make it potential-based.

The student writes `proximity_penalty(gap, safe_radius, caution_radius)`: a per-step reward (<= 0) from
the distance `gap` (m, array) to the nearest moving vessel. `RiverEnv` ends an episode with
`RewardConfig.vessel_collision` (-50) inside `WorldConfig.safe_radius_m` (50 m) and its own safe-navigation
bonus starts outside `RewardConfig.caution_radius_m` (150 m); the new term fills the gap in between. The
check tests the properties such a term needs (with the env's radii and with others, so nothing is
hard-coded):

- vectorised, finite, and exactly 0 at or beyond the caution radius (open water is not punished);
- never positive, and never better closer in (monotone in the gap);
- felt early: negative already halfway between the safe and the caution radius;
- bounded: lingering at the worst value forever, p / (1 - gamma), must still beat colliding, or the
  agent learns that crashing ends the pain sooner.

Optionally `shaping(gap_before, gap_after, gamma)`: the potential-based form F = gamma Phi(s') - Phi(s)
with Phi = the penalty (Ng, Harada & Russell, ICML 1999). Its discounted sum over any trajectory
telescopes to gamma^T Phi(s_T) - Phi(s_0), so it cannot change which policy is optimal; the check
verifies exactly that on random trajectories. `ProximityShaping` adds the term to a real `RiverEnv`.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from rivernav.env import EnvConfig, EpisodeConfig, RewardConfig, WorldConfig
from rivernav.exercises.feedback import Feedback, call_student, run_check
from rivernav.exercises.hints import Hint

NAME = "Exercise 3 (design a reward term)"
# (safe_radius, caution_radius): the env's defaults, and two others to catch hard-coded numbers.
RADII = ((WorldConfig.safe_radius_m, RewardConfig.caution_radius_m), (30.0, 300.0), (100.0, 120.0))
EARLY = 0.5  # the term must be negative this far (as a fraction) from the safe towards the caution radius


def check(proximity_penalty, shaping=None) -> Feedback:
    """Property tests of `proximity_penalty(gap, safe_radius, caution_radius)` and, if given, of `shaping`."""
    return run_check(NAME, lambda fb: _check(fb, proximity_penalty, shaping))


def _check(fb: Feedback, penalty, shaping) -> None:
    rewards = RewardConfig()
    for safe, caution in RADII:
        gaps = np.concatenate((np.linspace(0.0, 2 * caution, 4001), [np.inf]))
        values = call_student(fb, "proximity_penalty", penalty, gaps.copy(), safe, caution)
        if values is None:
            return
        _check_properties(fb, np.asarray(values, dtype=float), gaps, safe, caution, rewards)
    if shaping is not None:
        _check_shaping(fb, penalty, shaping, rewards.gamma)


def _check_properties(fb: Feedback, values, gaps, safe, caution, rewards) -> None:
    label = f"safe {safe:g} m, caution {caution:g} m"
    if not fb.ok(values.shape == gaps.shape and np.isfinite(values).all(), "",
                 f"{label}: expected a finite array of shape {gaps.shape} for an array of gaps (np.inf = no "
                 f"traffic in range), got shape {values.shape}; work with NumPy, no Python if on the array"):
        return
    problems = []
    far = gaps >= caution
    if np.abs(values[far]).max() > 1e-12:
        problems.append(f"not 0 at or beyond the caution radius (e.g. {values[far][0]:.3g} at {caution:g} m): "
                        "open water must cost nothing")
    if values.max() > 1e-12:
        problems.append(f"positive somewhere ({values.max():.3g}): a penalty is <= 0")
    drops = np.flatnonzero(np.diff(values) < -1e-12)
    if drops.size:
        g = gaps[drops[0]]
        problems.append(f"gets worse as the gap grows near {g:.0f} m: closer must never be better")
    early = (gaps >= safe) & (gaps <= safe + EARLY * (caution - safe))
    if (values[early] >= 0).any():
        problems.append(f"zero somewhere between {safe:g} and {safe + EARLY * (caution - safe):g} m: the agent "
                        "should feel an approaching vessel well before the safe radius")
    worst = values[gaps >= safe].min()
    lingering = worst / (1 - rewards.gamma)
    if lingering <= rewards.vessel_collision:
        problems.append(f"too harsh: {worst:.3g} per step forever is worth {lingering:.3g} with gamma "
                        f"{rewards.gamma:g}, worse than the collision's {rewards.vessel_collision:g}")
    fb.hint(not problems, f"{label}: zero in open water, <= 0, monotone, felt early, worst step {worst:.3g} "
            f"(lingering {lingering:.3g} > collision {rewards.vessel_collision:g})", "shape",
            f"{label}: " + "; ".join(problems) + ".",
            Hint("A proximity penalty costs nothing beyond the caution radius, grows as the gap closes, and even "
                 "kept up for ever stays milder than a collision.",
                 "For example -k * clip((caution - gap) / (caution - safe), 0, 1), with k small enough that "
                 "k / (1 - gamma) < |collision reward|.",
                 f"Keep the worst step above {rewards.vessel_collision * (1 - rewards.gamma):g} (with gamma "
                 f"{rewards.gamma:g} and a collision worth {rewards.vessel_collision:g})."))
    jump = np.abs(np.diff(values)).max()
    if jump > 0.2 * max(abs(worst), 1e-12):
        fb.note(f"{label}: the term jumps by {jump:.3g} between gaps {gaps[1] - gaps[0]:.2f} m apart; a smooth "
                "term gives the Q-network a gradient to follow instead of a cliff")


def _check_shaping(fb: Feedback, penalty, shaping, gamma: float, n_paths: int = 20, steps: int = 30) -> None:
    safe, caution = RADII[0]
    rng = np.random.default_rng(0)
    gaps = np.abs(caution + np.cumsum(rng.normal(0, 20, (n_paths, steps + 1)), axis=1))  # random encounters
    before, after = gaps[:, :-1].ravel(), gaps[:, 1:].ravel()
    f = call_student(fb, "shaping", shaping, before.copy(), after.copy(), gamma)
    if f is None:
        return
    f = np.asarray(f, dtype=float).reshape(n_paths, steps)
    phi = np.asarray(penalty(gaps.ravel(), safe, caution), dtype=float).reshape(gaps.shape)
    discounted = (f * gamma ** np.arange(steps)).sum(axis=1)
    telescoped = gamma**steps * phi[:, -1] - phi[:, 0]
    error = np.abs(discounted - telescoped).max()
    fb.ok(error < 1e-9, "shaping is potential-based: its discounted sum telescopes to "
          "gamma^T Phi(s_T) - Phi(s_0) on every trajectory, so optimal policies stay optimal",
          f"shaping does not telescope (largest error {error:.3g}): with Phi = proximity_penalty(gap, "
          f"{safe:g}, {caution:g}) the potential-based term is gamma * Phi(gap_after) - Phi(gap_before)")
    fb.note("A potential-based term cannot change the optimal policy, only how fast it is learnt; the plain "
            "penalty does change it, towards wider berths. Which one you want is the design choice.")


class ProximityShaping(gym.Wrapper):
    """Adds `penalty(gap, safe_radius, caution_radius)` to each `RiverEnv` reward (gap: to the nearest vessel).

    The added term is reported as `info["reward_terms"]["proximity"]` with the gap in `info["traffic_gap"]`.
    """

    def __init__(self, env: gym.Env, penalty):
        super().__init__(env)
        self.penalty = penalty

    def gap(self) -> float:
        river = self.env.unwrapped
        positions = river.traffic.positions
        return float(np.hypot(*(positions - river.position).T).min()) if len(positions) else np.inf

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        cfg = self.env.unwrapped.config
        gap = self.gap()
        term = float(np.asarray(self.penalty(np.array([gap]), cfg.world.safe_radius_m,
                                             cfg.reward.caution_radius_m)).ravel()[0])
        info = {**info, "traffic_gap": gap, "reward_terms": {**info.get("reward_terms", {}), "proximity": term}}
        return obs, reward + term, terminated, truncated, info


def demo_episode(penalty, seed: int = 0, map_name: str = "river_bend", max_steps: int = 150):
    """One seeded episode that steers along the planned path, with the term added: a per-step DataFrame."""
    import pandas as pd

    from rivernav.env import RiverEnv

    config = EnvConfig(world=WorldConfig(map_name=map_name), episode=EpisodeConfig(route_distance_m=(1000.0, 1500.0)))
    env = ProximityShaping(RiverEnv(config), penalty)
    obs, info = env.reset(seed=seed)
    rows = []
    for _ in range(max_steps):
        obs, reward, terminated, truncated, info = env.step(_follow_path(env.unwrapped))
        rows.append({"step": info["steps"], "traffic_gap_m": info["traffic_gap"], "reward": reward,
                     "proximity": info["reward_terms"]["proximity"]})
        if terminated or truncated:
            break
    env.close()
    return pd.DataFrame(rows), info


def _follow_path(river) -> int:
    """The action whose new heading points closest at the next observed waypoint (a simple line follower)."""
    target = river.guide.next_waypoints(river.progress, 1)[0]
    want = np.arctan2(*(target - river.position)[::-1])
    turns = river.heading + (np.arange(5) - 2) * river.config.world.heading_step_rad
    return int(np.argmin(np.abs(np.angle(np.exp(1j * (turns - want))))))
