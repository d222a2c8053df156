"""RiverEnv step cost against one DQN gradient step, measured side by side in one process.

The issue asks that one env step cost no more than a quarter of one gradient step (the paper's
36-256-256-5 network, batch 32, Adam, MSE). Absolute times drift on a shared machine, so the two are
timed in alternating rounds and the ratio of medians is what is printed.

    .venv/bin/python benchmarks/env_step.py [--map achao] [--rounds 15]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from rivernav.env import EnvConfig, RiverEnv, WorldConfig
from rivernav.env.policies import WaypointFollower


def gradient_step_timer(batch: int = 32):
    """One MSE/Adam step of the paper's Q-network on a random batch (same work as a DQN update)."""
    gen = torch.Generator().manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Linear(36, 256), torch.nn.ReLU(), torch.nn.Linear(256, 256), torch.nn.ReLU(),
                              torch.nn.Linear(256, 5))
    target = torch.nn.Sequential(*[m for m in net])  # shares weights: the target pass costs the same
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    obs, nxt = torch.rand(batch, 36, generator=gen), torch.rand(batch, 36, generator=gen)
    act, rew = torch.randint(0, 5, (batch, 1), generator=gen), torch.rand(batch, generator=gen)

    def step():
        with torch.no_grad():
            y = rew + 0.9 * target(nxt).max(1).values
        loss = torch.nn.functional.mse_loss(net(obs).gather(1, act).squeeze(1), y)
        opt.zero_grad()
        loss.backward()
        opt.step()

    return step


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", default="achao")
    parser.add_argument("--rounds", type=int, default=15)
    parser.add_argument("--steps", type=int, default=400, help="env steps (and gradient steps) per round")
    args = parser.parse_args()
    torch.set_num_threads(1)
    env = RiverEnv(EnvConfig(world=WorldConfig(map_name=args.map)))
    policy = WaypointFollower(env.config.world.heading_step_rad)
    grad = gradient_step_timer()
    obs, _ = env.reset(seed=0)
    seed = 1
    for _ in range(50):  # warm up both
        grad()
    env_times, grad_times = [], []
    for _ in range(args.rounds):
        spent = 0.0
        for _ in range(args.steps):
            action = policy(obs)
            t = time.perf_counter()
            obs, _, term, trunc, _ = env.step(action)
            spent += time.perf_counter() - t
            if term or trunc:  # resets (route planning) are not part of the step cost
                obs, _ = env.reset(seed=seed)
                seed += 1
        env_times.append(spent / args.steps)
        t = time.perf_counter()
        for _ in range(args.steps):
            grad()
        grad_times.append((time.perf_counter() - t) / args.steps)
    e, g = np.median(env_times) * 1e3, np.median(grad_times) * 1e3
    print(f"map {args.map}: env step {e:.3f} ms, gradient step {g:.3f} ms (medians of {args.rounds} rounds)")
    print(f"env step / gradient step = {e / g:.3f}  (target <= 0.25)")


if __name__ == "__main__":
    main()
