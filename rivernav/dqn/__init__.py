"""The paper's Deep Q-Network, read top to bottom like CleanRL's dqn.py, one concept per file:

- `config`     `DQNConfig`: Table 1 as defaults, every other knob with its reason
- `network`    `QNetwork`: 36 -> 256 -> 256 -> 5, ReLU, weights N(0, 0.01) (or Xavier / He)
- `buffer`     `ReplayBuffer`: preallocated NumPy ring, terminated kept apart from truncated
- `td`         `td_target`, `td_loss`: the TD target and the MSE, one definition both learners call
- `agent`      `DQNAgent`: act (epsilon-greedy), observe, learn (one TD step: `td_loss`, autograd, Adam), save / load
- `numpy_learner` `NumpyAdamTD`: the same TD step with its gradient and Adam written out in NumPy (the default
               learner: no per-operator overhead at batch 32; `DQNConfig(learner="torch")` runs the autograd one)
- `training`   `train`: the loop, with progress bar, validation, metrics CSV and exact-resume checkpoints
- `evaluation` `evaluate` (on `rivernav.env.run_episode`) and the disjoint train / validation / test seed ranges
"""

from rivernav.dqn.agent import DQNAgent
from rivernav.dqn.buffer import Batch, ReplayBuffer
from rivernav.dqn.config import DQNConfig
from rivernav.dqn.evaluation import evaluate, evaluation_seeds, summarize, validation_seeds
from rivernav.dqn.network import QNetwork, init_std
from rivernav.dqn.training import TrainResult, train

__all__ = [
    "Batch", "DQNAgent", "DQNConfig", "QNetwork", "ReplayBuffer", "TrainResult",
    "evaluate", "init_std", "summarize", "evaluation_seeds", "train", "validation_seeds",
]
