"""DQN training speed: rivernav's loop vs Stable-Baselines3 DQN on the same RiverEnv, interleaved.

Prints two ratios (absolute times drift on this shared box, ratios measured side by side do not):
1. training env-steps per second, rivernav / SB3 (target >= 2.0, issue 16): same env (Achao, 10 obstacles),
   same network (36-256-256-5), lr 1e-3, gamma 0.9, buffer 20k, batch 32, target sync 200, train_freq 1
   (one gradient step per env step, so the learner weighs as much as it can); alternating timed chunks
   after a warm-up that fills both buffers past learning_starts, median of the per-pair ratios. SB3 keeps
   its Huber loss and gradient clipping (it has no switch for MSE). Ours runs its default learner
   (`DQNConfig.learner = "numpy"`); `--learner torch` times the autograd reference instead.
2. one env step / one gradient step (target <= 0.25), interleaved the same way.
Both in CPU time (steady under load from other jobs: the two run one after the other in one process)
and in wall time.

    .venv/bin/pip install stable-baselines3==2.9.2   # optional extra (make bench installs it)
    .venv/bin/python benchmarks/dqn.py [--rounds 8] [--chunk 400]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch

from rivernav.dqn import DQNAgent, DQNConfig
from rivernav.dqn.training import _Loop, _one_step, _start_episode  # the exact per-step code of train()
from rivernav.env import RiverEnv

torch.set_num_threads(1)
CONFIG = DQNConfig(learning_starts=0)
TARGET_RATIO = 2.0


def _clocks() -> tuple[float, float]:
    return time.perf_counter(), time.process_time()


def _since(start) -> tuple[float, float]:
    """(wall, CPU) seconds since `start`. CPU time is the steadier of the two when other jobs share the cores."""
    wall, cpu = _clocks()
    return wall - start[0], cpu - start[1]


class OursChunk:
    """rivernav's training loop, advanced `n` steps at a time."""

    def __init__(self, seed=0, config: DQNConfig = CONFIG):
        self.env = RiverEnv()
        self.config = config
        self.agent = DQNAgent(36, 5, config, seed)
        self.loop, self.seed = _Loop(), seed
        self.obs = _start_episode(self.env, seed, self.loop, None)

    def run(self, n: int) -> tuple[float, float]:
        start = _clocks()
        for _ in range(n):
            self.obs = _one_step(self.env, self.agent, self.config, self.loop, self.obs, self.seed, None)
        return _since(start)


class SB3Chunk:
    """Stable-Baselines3 DQN with the paper's hyperparameters, `learn(n)` at a time."""

    def __init__(self, seed=0):
        from stable_baselines3 import DQN

        self.model = DQN(
            "MlpPolicy", RiverEnv(), learning_rate=CONFIG.learning_rate, buffer_size=CONFIG.buffer_size,
            learning_starts=0, batch_size=CONFIG.batch_size, gamma=CONFIG.gamma, train_freq=1, gradient_steps=1,
            target_update_interval=CONFIG.target_sync_interval, exploration_initial_eps=CONFIG.epsilon_start,
            exploration_final_eps=CONFIG.epsilon_min, policy_kwargs={"net_arch": list(CONFIG.hidden_sizes)},
            device="cpu", seed=seed, verbose=0,
        )
        self.first = True

    def run(self, n: int) -> tuple[float, float]:
        start = _clocks()
        self.model.learn(total_timesteps=n, reset_num_timesteps=self.first, progress_bar=False)
        self.first = False
        return _since(start)


def step_vs_gradient(rounds: int, config: DQNConfig, n: int = 200) -> list[float]:
    """Per round: CPU time of n env.step calls (resets excluded) / CPU time of n agent.learn() calls."""
    env, agent, rng = RiverEnv(), DQNAgent(36, 5, config, 0), np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    for _ in range(CONFIG.batch_size * 10):
        agent.observe(obs, 0, 0.0, obs, False, False)
    ratios, episode = [], 0
    for _ in range(rounds):
        env_time = 0.0
        for _ in range(n):
            start = time.process_time()
            obs, _, terminated, truncated, _ = env.step(int(rng.integers(5)))
            env_time += time.process_time() - start
            if terminated or truncated:
                episode += 1
                env.reset(seed=episode)
        start = time.process_time()
        for _ in range(n):
            agent.learn()
        ratios.append(env_time / (time.process_time() - start))
    return ratios


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rounds", type=int, default=8)
    parser.add_argument("--chunk", type=int, default=400, help="env steps per timed chunk")
    parser.add_argument("--warmup", type=int, default=600)
    parser.add_argument("--learner", choices=("numpy", "torch"), default=CONFIG.learner)
    args = parser.parse_args()
    config = CONFIG.replace(learner=args.learner)

    ours, sb3 = OursChunk(config=config), SB3Chunk()
    ours.run(args.warmup), sb3.run(args.warmup)
    ratios = {"wall": [], "cpu": []}
    rates = {"wall": [], "cpu": []}
    for r in range(args.rounds):
        order = (ours, sb3) if r % 2 == 0 else (sb3, ours)  # alternate who goes first
        times = {id(runner): runner.run(args.chunk) for runner in order}
        for k, clock in enumerate(("wall", "cpu")):
            t_ours, t_sb3 = times[id(ours)][k], times[id(sb3)][k]
            ratios[clock].append(t_sb3 / t_ours)  # = (steps/s ours) / (steps/s SB3)
            rates[clock].append((args.chunk / t_ours, args.chunk / t_sb3))
    for clock in ("cpu", "wall"):
        r, med = ratios[clock], statistics.median
        print(f"training env-steps/s ({clock} time): rivernav {med(o for o, _ in rates[clock]):.0f}, "
              f"SB3 {med(s for _, s in rates[clock]):.0f}; ratio rivernav/SB3 median {med(r):.2f} "
              f"(pairs {min(r):.2f}-{max(r):.2f}; target >= {TARGET_RATIO}; learner {args.learner})")
    cost = step_vs_gradient(args.rounds, config)
    print(f"one env step / one gradient step: median {statistics.median(cost):.2f} "
          f"(rounds {min(cost):.2f}-{max(cost):.2f}; target <= 0.25)")


if __name__ == "__main__":
    main()
