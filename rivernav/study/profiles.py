"""Named profiles: one name ("quick" or "paper") sizes a training run, the experiments and the notebooks.

"paper" is the reproduction: the paper's Table 1 training run (`make train`, into build/train/; the Achao
map, ten moving obstacles, a fixed seed; a few minutes on one free core) whose earlier trainer made the
shipped DQN checkpoint, the experiments at the paper's scale and the notebooks with `notebooks/profiles/paper/NN.json`.
"quick" is the same pipeline in about a minute (written to build/, never over the shipped files), the
experiments' CI size and the notebooks' own fast defaults. "colregs" (beyond the paper) is the paper's
training run with the COLREG compliance reward term on, shipped beside it as dqn_colregs.pt.

Planner budgets count work (batches, iterations), so a profile's tables are the same on any machine;
their seconds only cap a stalled planner.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path

from rivernav.dqn.config import DQNConfig
from rivernav.errors import lookup
from rivernav.planning.base import Budget
from rivernav.resources import kit_root, notebook_profiles_path, output_root

ROOT = kit_root()  # what kit-relative paths start from: the checkout, or the data an installed wheel carries
NOTEBOOK_PROFILES = notebook_profiles_path()


@dataclass(frozen=True)
class TrainingRun:
    """What `python -m rivernav train --profile NAME` trains and where it ships the agent."""

    config: DQNConfig
    out: str  # the agent file: under data/ (shipped, rivernav.resources.kit_root) or build/ (output_root)
    env: dict = field(default_factory=dict)  # flat env settings (EnvConfig.from_settings; none: Achao, 10 obstacles)
    seed: int = 0  # our choice: a fixed seed, so every `make train` here gives the same agent
    test_episodes: int = 100  # issue 5: success over 100 seeded evaluation episodes


@dataclass(frozen=True)
class ExperimentSize:
    """How big an experiment of `rivernav.study` (planner and navigation runs) is."""

    seeds: int  # planner seeds per problem
    planner_budget: Budget  # per global plan in the planner comparison: each planner counts its own unit
    episodes: int  # navigation episodes in dense traffic (the must-reach figure: 100)
    encounter_episodes: int  # navigation episodes per scripted encounter (head-on, crossing, overtaking)
    maps: tuple[str, ...]


@dataclass(frozen=True)
class Profile:
    name: str
    training: TrainingRun
    experiments: ExperimentSize

    def notebook_parameters(self, stem: str) -> dict:
        """The parameters this profile sets for one notebook ({}: the notebook's own fast defaults)."""
        path = NOTEBOOK_PROFILES / self.name / f"{stem}.json"
        return json.loads(path.read_text()) if path.is_file() else {}


# Planner comparison work, our choice: about what 0.5 s (quick) and 5 s (paper) of CPU buy each planner on
# Achao on a 2-core box, so the tables keep their scale; each planner reads its own unit (batches for BIT* and
# MEO-BIT*, samples for RRT*), and the seconds only cap a stall.
PROFILES = {
    "quick": Profile(
        "quick",
        TrainingRun(DQNConfig(total_steps=3_000, train_freq=4, learning_starts=500, eval_interval=1_000,
                              eval_episodes=3),
                    out="build/checkpoints/dqn_quick.pt", test_episodes=10),
        ExperimentSize(seeds=2, planner_budget=Budget(batches=10, iterations=2_500, seconds=30.0), episodes=4,
                       encounter_episodes=2, maps=("achao",)),
    ),
    # Table 1 throughout; ours: one gradient step per 4 env steps (SB3's default train_freq), so 200,000 steps
    # (~960 episodes) fit the 20-minute budget (benchmarks/results/history.md); greedy validation on 20 held-out
    # episodes every 10,000 steps; the 5 best are re-validated on 100 fresh episodes each (DQNConfig.finalists)
    # and the best of those is kept.
    "paper": Profile(
        "paper",
        TrainingRun(DQNConfig(total_steps=200_000, train_freq=4, eval_interval=10_000, eval_episodes=20,
                              checkpoint_interval=10_000),
                    out="data/checkpoints/dqn_achao.pt"),
        ExperimentSize(seeds=10, planner_budget=Budget(batches=40, iterations=25_000, seconds=120.0), episodes=100,
                       encounter_episodes=30, maps=("achao",)),
    ),
}
# Beyond the paper (issue 12): the paper profile's run with one change, the COLREG compliance term on
# (RewardConfig.colregs_breach, rivernav.colregs.reward): -1.0 per step that does not turn to starboard while a
# head-on or crossing give-way vessel is on a collision risk, about the progress reward of one step (1.5), so
# holding course into such a risk earns nothing. Traffic: the paper's own obstacles, so the reward term is the
# only difference from dqn_achao.pt (same Table 1 config, steps, seed and world) and the COLREG evaluations
# (Imazu, fairway traffic) are traffic neither agent trained on. Written beside the shipped agent, never over it.
COLREGS_REWARD = -1.0
PROFILES["colregs"] = Profile(
    "colregs",
    replace(PROFILES["paper"].training, out="data/checkpoints/dqn_colregs.pt",
            env={"colregs_reward": COLREGS_REWARD}),
    PROFILES["paper"].experiments,
)


def profile(name: str | Profile) -> Profile:
    """The named profile (or `name` itself if it already is one)."""
    return name if isinstance(name, Profile) else lookup(PROFILES, name, "profile")


def experiment_size(name: str | ExperimentSize | Profile) -> ExperimentSize:
    """The experiment size of a named profile (or of a `Profile`), or `name` itself if it already is one."""
    return name if isinstance(name, ExperimentSize) else profile(name).experiments


def shipped_agent_path() -> Path:
    """The shipped DQN checkpoint: the paper profile's agent, trained with the torch learner (metrics beside it)."""
    return ROOT / PROFILES["paper"].training.out


def training_out_path(run: TrainingRun) -> Path:
    """Where training `run` writes its agent: relative to the checkout (so the paper profile ships its agent
    into data/), or to the working directory when the package is installed from a wheel."""
    return output_root() / run.out
