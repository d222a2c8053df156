"""The TD target and loss of the paper's DQN (Sec. 2.3), defined once for both learners.

    target  y_i = r_i + gamma * (1 - terminated_i) * max_a' Q_target(s'_i, a')
    loss    L   = (1/B) sum_i (Q_online(s_i, a_i) - y_i)^2

Only a true end of the episode (`terminated`: the goal reached, a collision) stops the bootstrap; a time limit
(`truncated`) cuts an episode that would have gone on, so its last transition still bootstraps from s'.

The torch learner (`DQNAgent.td_loss`, differentiated by autograd) and the NumPy one
(`numpy_learner.NumpyAdamTD`, which writes the gradient out) both call these functions, each on its own
library's arrays: `td_target` takes the library as `xp` (`torch` or `numpy`, whose `amax(x, 1)` is the same
maximum), and `td_loss` is torch's `F.mse_loss` on tensors (so autograd differentiates it) and the same mean
of squares on NumPy arrays.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F


def td_target(rewards, terminated, next_q, gamma: float, xp):
    """y = r + gamma (1 - terminated) max_a' next_q[:, a'] for a minibatch: `rewards` (B,), `terminated` (B,) as
    0.0 / 1.0 floats, `next_q` (B, n_actions) the target network's Q-values of s', `xp` the arrays' library."""
    alive = 1.0 - terminated  # truncation still bootstraps
    return rewards + gamma * alive * xp.amax(next_q, 1)


def td_loss(q_taken, target):
    """The paper's loss: the mean squared TD error of the taken actions' Q-values (B,) against `target` (B,);
    a differentiable torch scalar for tensors, a float for NumPy arrays."""
    if isinstance(q_taken, torch.Tensor):
        return F.mse_loss(q_taken, target)
    error = q_taken - target
    return float(np.mean(error * error))
