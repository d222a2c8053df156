"""Experience replay: a preallocated ring of transitions, sampled uniformly.

Terminated and truncated are stored apart because they mean different things to the TD target: a
terminal state (goal, collision) has no future, so the target is the reward alone; a time-limit
truncation cuts an episode that would have gone on, so the target still bootstraps from next_obs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rivernav.errors import RivernavError

_FIELDS = ("obs", "actions", "rewards", "next_obs", "terminated", "truncated")


@dataclass
class Batch:
    obs: np.ndarray  # (B, obs_dim) float32
    actions: np.ndarray  # (B,) int64
    rewards: np.ndarray  # (B,) float32
    next_obs: np.ndarray  # (B, obs_dim) float32
    terminated: np.ndarray  # (B,) bool: no bootstrap
    truncated: np.ndarray  # (B,) bool: bootstrap (kept for inspection and tests)


class ReplayBuffer:
    """The last `capacity` transitions in NumPy arrays allocated once."""

    def __init__(self, capacity: int, obs_dim: int):
        if capacity < 1 or obs_dim < 1:
            raise RivernavError(f"ReplayBuffer needs capacity >= 1 and obs_dim >= 1, got {capacity}, {obs_dim}")
        self.capacity, self.obs_dim = int(capacity), int(obs_dim)
        self.obs = np.zeros((capacity, obs_dim), np.float32)
        self.actions = np.zeros(capacity, np.int64)
        self.rewards = np.zeros(capacity, np.float32)
        self.next_obs = np.zeros((capacity, obs_dim), np.float32)
        self.terminated = np.zeros(capacity, bool)
        self.truncated = np.zeros(capacity, bool)
        self.position = 0  # where the next transition goes
        self.size = 0

    def __len__(self) -> int:
        return self.size

    def add(self, obs, action: int, reward: float, next_obs, terminated: bool, truncated: bool) -> None:
        i = self.position
        self.obs[i] = obs
        self.actions[i] = action
        self.rewards[i] = reward
        self.next_obs[i] = next_obs
        self.terminated[i] = terminated
        self.truncated[i] = truncated
        self.position = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, batch_size: int, rng: np.random.Generator) -> Batch:
        """`batch_size` transitions drawn uniformly with replacement (as CleanRL and SB3 do)."""
        if self.size == 0:
            raise RivernavError("cannot sample an empty replay buffer; add transitions first")
        idx = rng.integers(0, self.size, size=batch_size)
        return Batch(*(getattr(self, name)[idx] for name in _FIELDS))

    def state_dict(self) -> dict:
        """The filled part of the buffer, plus the write position, as plain arrays."""
        return {"position": self.position, "size": self.size, **{n: getattr(self, n)[: self.size] for n in _FIELDS}}

    def load_state_dict(self, state: dict) -> None:
        size = int(state["size"])
        if size > self.capacity or not 0 <= int(state["position"]) < self.capacity:
            raise RivernavError(f"replay state holds {size} transitions, more than this buffer's {self.capacity}")
        for name in _FIELDS:
            values = np.asarray(state[name])
            target = getattr(self, name)
            if values.shape != (size, *target.shape[1:]):
                expected = (size, *target.shape[1:])
                raise RivernavError(f"replay field {name!r} has shape {values.shape}, expected {expected}")
            target[:size] = values
        self.position, self.size = int(state["position"]), size
