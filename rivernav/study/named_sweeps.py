"""The named sweeps `python -m rivernav sweep NAME` runs (and notebook 09 shows).

"quick": the engine end to end in about a minute on this 2-core machine (two workers): the paper's three
navigators in light and heavy traffic, two episodes per cell. "difficulty": the paper grid's four corners,
20 episodes per cell. "claims": the regimes where the navigators can differ (`CLAIM_REGIMES`), for the
paper's three navigators and the ablations, 20 episodes per cell: 720 episodes, sized for `make
reproduce` (about 20 minutes on 2 idle local workers at ~3.5 CPU s per episode); "claims-quick" two of
its regimes at 2 episodes per cell, the CI size of the same notebook cells. "claims-large": the three
dense regimes in which `claims` found the widest gaps, for the hybrid, the paper's two halves and the
planner behind the hybrid's shield, at 100 episodes per cell (1,200 episodes, about an hour on 2 idle local
workers): enough to resolve the 15-20 point gaps `claims` could not. "claims-5pt": the paper's two regimes
(`PAPER_REGIMES`) for the same four navigators at 500 episodes per cell (4,000 episodes), enough for the
two-proportion test to resolve 5 points at the 90-100 % success they reach there. "paper": the difficulty grid
of issue 13 (traffic speed 0.3-1.2x own speed, 5-40 vessels) for the three navigators, with enough
episodes per cell to resolve a 5-point difference near 90 % success (two-proportion test at 95 % and
80 % power: ~500 per arm); about 24,000 episodes, at 2-5 s each a job for a class cluster (`--scheduler`).
"comparison" (issue 23): who should avoid the traffic: the hybrid, the classical avoiders (VO, SB-MPC) and the
planner with and without the hybrid's shield, in the paper's regime and `dense fast` (the hardest of claim 3's),
on each rung of the dynamics ladder (kinematic, Nomoto, MMG), 20 episodes per cell (600 episodes, ~40 CPU
minutes here): it resolves only large differences (about 27 points near 90 % success, 40 near 70 %; rule and
reading in data/sweeps/comparison.rule.md).

`ENERGY_SWEEPS`: claim 1's start-goal pairs (`rivernav.study.energy_sweeps`): "energy" (2 maps x 3 currents x
20 pairs) and "energy-quick" (2 pairs each, fewer batches), the CI size of the same notebook cells.
"""

from __future__ import annotations

from rivernav.errors import lookup
from rivernav.study.energy_sweeps import EnergySweep
from rivernav.study.episode_sweeps import NAVIGATORS, PAPER_NAVIGATORS, EpisodeSweep

# Where the navigators can differ, chosen from the difficulty corners (hybrid 70 %, planner-only 50 %,
# DQN-only 40 % at 1.2x and 40 vessels; 95-100 % in the paper's own traffic): the paper's regime, its
# traffic four times as dense, and that dense traffic made harder one factor at a time (faster, noisy
# sensing, the fairway's vessel-like traffic with own ship on the fairway too, a strong current). Our
# choice of values: observation noise 0.1 of the observation scale (50 m, one safe radius, on positions),
# a 1.0 m/s current (twice the default).
DENSE = {"obstacle_speed_ratio": 0.3, "n_obstacles": 40}
CLAIM_REGIMES = {
    "paper": {"obstacle_speed_ratio": 0.3, "n_obstacles": 10},
    "dense": DENSE,
    "dense fast": {**DENSE, "obstacle_speed_ratio": 1.2},
    "dense noisy": {**DENSE, "traffic": {"kind": "paper", "observation_noise": 0.1}},
    "dense fairway": {**DENSE, "traffic": {"kind": "fairway"}},
    "dense current": {**DENSE, "mean_current": 1.0},
}
PAPER_REGIMES = ("paper", "dense")  # the paper's traffic model and speed (0.3x), no sensing noise, the default current

# Issue 23: the learned avoider against the classical ones, behind the same route (the last two: the planner's
# halves, with and without the hybrid's vessel shield).
COMPARISON_NAVIGATORS = ("hybrid", "VO", "SB-MPC", "planner-shielded", "planner-only")

SWEEPS = {
    "quick": EpisodeSweep(
        "quick", grid={"navigator": list(PAPER_NAVIGATORS), "n_obstacles": [10, 40]}, episodes=2, per_task=2),
    # The paper grid's corners at 20 episodes per cell: 240 episodes, ~12 minutes on 2 local workers here.
    "difficulty": EpisodeSweep(
        "difficulty", grid={"navigator": list(PAPER_NAVIGATORS), "obstacle_speed_ratio": [0.3, 1.2],
                            "n_obstacles": [10, 40]}, episodes=20, per_task=5),
    "claims": EpisodeSweep("claims", grid={"navigator": list(NAVIGATORS)}, regimes=CLAIM_REGIMES, episodes=20,
                           per_task=5),
    "claims-quick": EpisodeSweep(
        "claims-quick", grid={"navigator": list(NAVIGATORS)},
        regimes={k: CLAIM_REGIMES[k] for k in ("paper", "dense fast")}, episodes=2, per_task=2),
    "claims-large": EpisodeSweep(
        "claims-large", grid={"navigator": ["hybrid", "planner-only", "DQN-only", "planner-shielded"]},
        regimes={k: CLAIM_REGIMES[k] for k in ("dense", "dense fast", "dense noisy")}, episodes=100, per_task=5),
    "claims-5pt": EpisodeSweep(
        "claims-5pt", grid={"navigator": ["hybrid", "planner-only", "DQN-only", "planner-shielded"]},
        regimes={k: CLAIM_REGIMES[k] for k in PAPER_REGIMES}, episodes=500, per_task=10),
    "comparison": EpisodeSweep(
        "comparison", grid={"navigator": list(COMPARISON_NAVIGATORS), "dynamics": ["kinematic", "nomoto", "mmg"]},
        regimes={k: CLAIM_REGIMES[k] for k in ("paper", "dense fast")}, episodes=20, per_task=5),
    "paper": EpisodeSweep(
        "paper", grid={"navigator": list(PAPER_NAVIGATORS), "obstacle_speed_ratio": [0.3, 0.6, 0.9, 1.2],
                       "n_obstacles": [5, 10, 20, 40]}, episodes=500, per_task=10),
}


# Claim 1's start-goal pairs (`rivernav.study.energy_sweeps`), by name.
ENERGY_SWEEPS = {
    # 2 maps x 3 currents x 20 pairs x 2 planners = 240 plans of 20 batches (NavigatorConfig.plan_batches)
    "energy": EnergySweep("energy", maps=("achao", "chonchi"), currents=(0.25, 0.5, 1.0), pairs=20),
    "energy-quick": EnergySweep("energy-quick", maps=("achao", "chonchi"), currents=(0.25, 0.5, 1.0), pairs=2,
                                batches=10),
}


def sweep(name: str | EpisodeSweep) -> EpisodeSweep:
    """The named sweep (or `name` itself if it already is one)."""
    return name if isinstance(name, EpisodeSweep) else lookup(SWEEPS, name, "sweep")
