"""The DQN agent: epsilon-greedy acting, replay, and the TD update with a periodically synced target.

One `learn()` is one gradient step on a uniform minibatch (paper Sec. 2.3 and Fig. 5), with the target and loss of
`rivernav.dqn.td`:
    target = r + gamma * (1 - terminated) * max_a' Q_target(s', a')
    loss   = MSE(Q_online(s, a), target)
and every `target_sync_interval` gradient steps the target network copies the online one. The step is
`td_loss`, autograd and torch's Adam (`_torch_step`), or, with `config.learner="numpy"` (the default, for
speed), the same step written out in NumPy (`numpy_learner.NumpyAdamTD.step`, on the same `td` functions).
"""

from __future__ import annotations

import copy
import os
import random
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import torch

from rivernav.dqn import checkpoint
from rivernav.dqn.buffer import Batch, ReplayBuffer
from rivernav.dqn.config import DQNConfig
from rivernav.dqn.network import QNetwork
from rivernav.dqn.numpy_learner import NumpyAdamTD, blas_threads
from rivernav.dqn.td import td_loss, td_target
from rivernav.errors import RivernavError, is_count


class DQNAgent:
    """Online and target Q-networks, Adam, a replay buffer and the exploration state, all from `seed`."""

    def __init__(self, obs_dim: int, n_actions: int, config: DQNConfig | None = None, seed: int = 0):
        for name, value, least in (("obs_dim", obs_dim, 1), ("n_actions", n_actions, 1), ("seed", seed, 0)):
            if not is_count(value, least):
                raise RivernavError(f"DQNAgent: {name} must be a whole number >= {least}, got {value!r}")
        if config is not None and not isinstance(config, DQNConfig):
            raise RivernavError(f"DQNAgent: config must be a DQNConfig (e.g. DQNConfig(gamma=0.9), or "
                                f"DQNConfig.from_dict(values)), got {type(config).__name__}")
        self.config = config = config or DQNConfig()
        self.obs_dim, self.n_actions = int(obs_dim), int(n_actions)
        generator = torch.Generator().manual_seed(int(seed))
        self.online = QNetwork(obs_dim, n_actions, config.hidden_sizes, config.init, config.init_std, generator)
        self.target = copy.deepcopy(self.online).requires_grad_(False)
        # Who takes a gradient step (`learn`), and on whose threads: the NumPy learner, or autograd and torch's Adam.
        if config.learner == "numpy":
            self.optimizer = NumpyAdamTD(self.online, self.target, config.gamma, config.learning_rate)
            self._step, self._threads = self.optimizer.step, blas_threads
        else:
            self.optimizer = torch.optim.Adam(self.online.parameters(), lr=config.learning_rate,
                                              fused=config.fused_adam)
            self._step, self._threads = self._torch_step, torch_threads
        self.buffer = ReplayBuffer(config.buffer_size, obs_dim)
        self.rng = np.random.default_rng(seed)  # exploration and minibatch sampling
        self.epsilon = config.epsilon_start
        self.gradient_steps = 0

    # --- acting ---
    @torch.inference_mode()
    def q_values(self, obs: np.ndarray) -> np.ndarray:
        """Q-values (..., n_actions) of the online network for observations (..., obs_dim)."""
        obs = self._observation(obs)
        with torch_threads(self.config.torch_threads):
            return self.online(torch.as_tensor(obs)).numpy()

    def _one_observation_error(self, obs):
        raise RivernavError(f"the agent takes observations of {self.obs_dim} values, one at a time here (shape "
                            f"({self.obs_dim},)), got shape {np.shape(obs)}; use the environment it was trained on, "
                            "or a checkpoint trained on this one")

    def _observation(self, obs) -> np.ndarray:
        """`obs` as float32, refused unless its last axis has this network's `obs_dim` values."""
        x = np.asarray(obs, np.float32)
        if x.ndim == 0 or x.shape[-1] != self.obs_dim:
            raise RivernavError(f"the agent takes observations of {self.obs_dim} values (shape (..., {self.obs_dim})), "
                                f"got shape {x.shape}; use the environment it was trained on, or a checkpoint "
                                "trained on this one")
        return x

    def __call__(self, obs: np.ndarray) -> int:
        """The greedy action: the agent as a `rivernav.env.Policy` (evaluation, the hybrid)."""
        return int(np.argmax(self.q_values(obs)))

    def act(self, obs: np.ndarray, greedy: bool = False) -> int:
        """The greedy action, or with probability epsilon (unless `greedy`) a uniformly random one.

        While exploring (`greedy=False`, the training loop) the exploiting action comes from
        `numpy_greedy`, the same weights run through NumPy: one observation costs a few microseconds there
        against tens through torch's dispatcher. `greedy=True` is exactly `self(obs)`, the torch forward
        that evaluation and the navigators use.
        """
        if np.shape(obs) != (self.obs_dim,):  # exploring or not: a wrong observation is refused every time
            self._one_observation_error(obs)
        if greedy:
            return self(obs)
        if self.rng.random() < self.epsilon:
            return int(self.rng.integers(self.n_actions))
        return self.numpy_greedy(obs)

    def numpy_greedy(self, obs: np.ndarray) -> int:
        """argmax of the online network's Q-values for one observation, computed in float32 NumPy on views
        of the live torch weights (no copy: every optimiser step is seen at once). It equals `self(obs)`
        except where two Q-values tie to float32 rounding (the two libraries sum in different orders)."""
        x = np.asarray(obs, np.float32)
        if x.shape != (self.obs_dim,):
            self._one_observation_error(obs)
        layers = self._numpy_layers()
        for weight, bias in layers[:-1]:
            x = weight @ x
            x += bias
            np.maximum(x, 0.0, out=x)
        weight, bias = layers[-1]
        return int(np.argmax(weight @ x + bias))

    def _numpy_layers(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """(weight, bias) NumPy views of the online network's Linear layers, rebuilt if a tensor was replaced."""
        params = list(self.online.parameters())
        key = tuple(p.data_ptr() for p in params)
        if getattr(self, "_layer_key", None) != key:
            views = [p.detach().numpy() for p in params]
            self._layers, self._layer_key = list(zip(views[::2], views[1::2], strict=True)), key
        return self._layers

    # --- experience and exploration ---
    def observe(self, obs, action: int, reward: float, next_obs, terminated: bool, truncated: bool) -> None:
        """Store one transition; decay epsilon here when the schedule is per step."""
        self.buffer.add(obs, action, reward, next_obs, terminated, truncated)
        if self.config.epsilon_schedule == "step":
            self.decay_epsilon()

    def end_episode(self) -> None:
        """Call once per finished episode; decays epsilon when the schedule is per episode (the default is per step)."""
        if self.config.epsilon_schedule == "episode":
            self.decay_epsilon()

    def decay_epsilon(self) -> None:
        """One step of the schedule: epsilon times the decay, not below the floor (observe/end_episode call it)."""
        self.epsilon = max(self.config.epsilon_min, self.epsilon * self.config.epsilon_decay)

    # --- learning ---
    def td_loss(self, batch: Batch) -> torch.Tensor:
        """The paper's MSE between Q_online(s, a) and the target-network TD target (`rivernav.dqn.td`)."""
        obs = torch.from_numpy(batch.obs)
        q = self.online(obs).gather(1, torch.from_numpy(batch.actions)[:, None]).squeeze(1)
        with torch.no_grad():
            next_q = self.target(torch.from_numpy(batch.next_obs))
            terminated = torch.from_numpy(batch.terminated).float()
            target = td_target(torch.from_numpy(batch.rewards), terminated, next_q, self.config.gamma, torch)
        return td_loss(q, target)

    def learn(self, batch: Batch | None = None) -> float:
        """One gradient step on `batch` (default: a minibatch from the buffer); returns the loss before it.

        `config.learner` says who takes it (`self._step`): "torch" (`_torch_step`: `td_loss`, autograd, torch's Adam)
        or "numpy" (`NumpyAdamTD.step`: the same loss, its gradient and the Adam update written out, on the
        networks' own weights).
        """
        batch = batch if batch is not None else self.buffer.sample(self.config.batch_size, self.rng)
        with self._threads(self.config.torch_threads), flushed_denormals():
            loss = self._step(batch)
        self.gradient_steps += 1
        if self.gradient_steps % self.config.target_sync_interval == 0:
            self.target.load_state_dict(self.online.state_dict())  # copies in place: the NumPy views stay valid
        return loss

    def _torch_step(self, batch: Batch) -> float:
        """CleanRL's update: the loss, its gradient by autograd, one step of torch's Adam; the loss before it."""
        loss = self.td_loss(batch)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        return loss.item()

    # --- persistence ---
    def _header(self) -> dict:
        return {"config": self.config.to_dict(), "obs_dim": self.obs_dim, "n_actions": self.n_actions}

    def save(self, path: str | os.PathLike, overwrite: bool = False, **metadata) -> Path:
        """The small, shippable file: online weights and config (plus `metadata`), enough to act greedily."""
        return checkpoint.save({**self._header(), "online": self.online.state_dict(), "metadata": metadata},
                               path, "agent", overwrite)

    @classmethod
    def load(cls, path: str | os.PathLike, env=None) -> DQNAgent:
        """An agent from `save` (or from a full training checkpoint), ready to act: `agent(obs)` is its greedy action.

        `env`: the environment it will drive; a network whose input size or action count does not fit it
        is refused here, before any work (NaN weights are refused always).
        """
        data = checkpoint.load(path)
        if data["kind"] == "training":
            data = {**data, **data["agent"]}
        checkpoint.require(data, ("config", "obs_dim", "n_actions", "online"), path)
        config = DQNConfig.from_dict(data["config"])  # its sizes checked against the weights by checkpoint.load
        if env is not None:
            expected = (env.observation_space.shape[0], env.action_space.n)
            checkpoint.check_fits(data["obs_dim"], data["n_actions"], expected, path)
        agent = cls(data["obs_dim"], data["n_actions"], config)
        agent._load_weights(agent.online, data["online"], path)
        agent.target.load_state_dict(agent.online.state_dict())
        agent.metadata = data.get("metadata", {})
        return agent

    @staticmethod
    def _load_weights(net: QNetwork, state: dict, path) -> None:
        expected = {k: tuple(v.shape) for k, v in net.state_dict().items()}
        found = {k: tuple(v.shape) for k, v in state.items()}
        if expected != found:
            raise RivernavError(f"checkpoint {path} holds weights of shapes {found}, the config builds {expected}")
        net.load_state_dict(state)

    def state_dict(self) -> dict:
        """Everything that changes while training: resuming from it continues bit for bit."""
        return {
            **self._header(),
            "online": self.online.state_dict(),
            "target": self.target.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "buffer": self.buffer.state_dict(),
            "epsilon": self.epsilon,
            "gradient_steps": self.gradient_steps,
            "rng": self.rng.bit_generator.state,
            "torch_rng": torch.get_rng_state(),
            "python_rng": list(random.getstate()[1]),  # unused by rivernav; saved so user code resumes too
        }

    def _load_optimizer(self, state: dict, path) -> None:
        saved = "numpy" if state.get("kind") == "numpy_adam" else "torch"
        if saved != self.config.learner:
            raise RivernavError(f"checkpoint {path} holds the optimiser state of the {saved!r} learner; resume it "
                                f"with DQNConfig(learner={saved!r}) or start a new run with overwrite=True")
        self.optimizer.load_state_dict(state)

    def load_state_dict(self, state: dict, path="state") -> None:
        checkpoint.require(state, ("online", "target", "optimizer", "buffer", "epsilon", "gradient_steps", "rng"), path)
        if (state["obs_dim"], state["n_actions"]) != (self.obs_dim, self.n_actions):
            raise RivernavError(
                f"checkpoint {path} is for obs_dim={state['obs_dim']}, n_actions={state['n_actions']}; "
                f"this environment has obs_dim={self.obs_dim}, n_actions={self.n_actions}"
            )
        self._load_weights(self.online, state["online"], path)
        self._load_weights(self.target, state["target"], path)
        self._load_optimizer(state["optimizer"], path)
        self.buffer.load_state_dict({k: v.numpy() if torch.is_tensor(v) else v for k, v in state["buffer"].items()})
        self.epsilon, self.gradient_steps = float(state["epsilon"]), int(state["gradient_steps"])
        self.rng.bit_generator.state = state["rng"]
        if "torch_rng" in state:
            torch.set_rng_state(state["torch_rng"])
        if "python_rng" in state:
            random.setstate((3, tuple(int(x) for x in state["python_rng"]), None))


@contextmanager
def torch_threads(n: int):
    """torch's intra-op threads set to `n` inside the block and restored after: the agent runs its own work
    on `config.torch_threads` without changing the process-wide setting for other torch code."""
    previous = torch.get_num_threads()
    if previous == n:
        yield
        return
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(previous)


@contextmanager
def flushed_denormals():
    """Denormal floats flushed to zero inside the block (torch.set_flush_denormal), off again after.

    Adam's running moments of weights whose gradient is often exactly zero (inputs that are zero in most
    states: empty obstacle and waypoint slots) decay geometrically through the denormal range, where
    every CPU operation on them is many times slower; flushed, they are zero instead. The values below
    1.2e-38 that this drops change no update that matters.
    """
    torch.set_flush_denormal(True)
    try:
        yield
    finally:
        torch.set_flush_denormal(False)
