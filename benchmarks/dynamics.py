"""CPU per episode on each rung of the dynamics ladder (kinematic, Nomoto, MMG), side by side in one run.

Issue 23 asks that an episode on the MMG model cost at most 3x the CPU of a kinematic one. Each rung runs
the same seeds (the same routes and traffic draws) with the waypoint follower; the rungs alternate
within each repeat (a rotating order) so drift on a shared machine falls on all of them alike. Every
seed's route is planned once before any clock (the env's route memo), so the times are the episodes'
own. Trajectories differ by rung, and so do episode lengths: the table gives CPU per episode and per step.
A second table gives each dynamic rung's standard manoeuvres (0.05 s sub-steps at 45.5 m, and the env's 1 s)
beside the published KVLCC2 values (`rivernav.env.mmg.PUBLISHED`).

    .venv/bin/python benchmarks/dynamics.py [--map achao] [--seeds 10] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from rivernav.env import EnvConfig, RiverEnv, WorldConfig, manoeuvres, mmg
from rivernav.env.dynamics import DYNAMICS, MMGShip, make_dynamics
from rivernav.env.policies import WaypointFollower


def episode(env: RiverEnv, policy, seed: int) -> tuple[float, int, str]:
    """(CPU s, steps, outcome) of one episode from reset to its end."""
    start = time.process_time()
    obs, _ = env.reset(seed=seed)
    while True:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            return time.process_time() - start, info["steps"], info["outcome"]


def manoeuvre_table(speed: float = 3.0) -> None:
    """+35 degree turn and 10/10, 20/20 zig-zags of the dynamic rungs beside the published KVLCC2 values."""
    print("| model | propeller | sub-step s | advance L | tactical diameter L | 10/10 overshoots deg |"
          " 20/20 overshoots deg |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for source, label in (("mmg", "Yasukawa & Yoshimura 2015 MMG (published)"), ("marin", "MARIN free-running")):
        ref = mmg.PUBLISHED[source]
        print(f"| {label} | tests' | - | {ref['turn+35'][0]} | {ref['turn+35'][1]} | "
              f"{ref['zigzag+10'][0]} / {ref['zigzag+10'][1]} | {ref['zigzag+20'][0]} / {ref['zigzag+20'][1]} |")
    env_mmg = make_dynamics("mmg", speed)
    rungs = (("mmg", "tests'", MMGShip(env_mmg.ship, propeller="test")), ("mmg", "env (holds speed)", env_mmg),
             ("nomoto", "-", make_dynamics("nomoto", speed)))
    for name, propeller, model in rungs:
        for step in (0.05, None):
            turn = manoeuvres.turning_indices(manoeuvres.turning_circle(model, step=step))
            z10 = manoeuvres.overshoots(manoeuvres.zigzag(model, 10.0, step=step), 10.0)
            z20 = manoeuvres.overshoots(manoeuvres.zigzag(model, 20.0, step=step), 20.0)
            print(f"| {name} | {propeller} | {step or model.max_substep:g} | {turn['advance']:.3f} | "
                  f"{turn['tactical_diameter']:.3f} | {z10[0]:.2f} / {z10[1]:.2f} | {z20[0]:.2f} / {z20[1]:.2f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", default="achao")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    envs = {name: RiverEnv(EnvConfig(world=WorldConfig(map_name=args.map, dynamics=name))) for name in DYNAMICS}
    policy = WaypointFollower(envs["kinematic"].config.world.heading_step_rad)
    seeds = range(args.seeds)
    for seed in seeds:  # plan every route once (shared memo) and warm every rung up
        for env in envs.values():
            episode(env, policy, seed)
    cpu = {name: [] for name in DYNAMICS}
    steps = {name: [] for name in DYNAMICS}
    outcomes = {name: [] for name in DYNAMICS}
    for repeat in range(args.repeats):
        for seed in seeds:
            order = DYNAMICS[(seed + repeat) % 3:] + DYNAMICS[:(seed + repeat) % 3]
            for name in order:
                spent, n, outcome = episode(envs[name], policy, seed)
                cpu[name].append(spent)
                steps[name].append(n)
                if repeat == 0:
                    outcomes[name].append(outcome)
    base = np.median(cpu["kinematic"])
    base_step = np.sum(cpu["kinematic"]) / np.sum(steps["kinematic"])
    print(f"map {args.map}, seeds 0-{args.seeds - 1}, {args.repeats} repeats, waypoint follower, paper traffic")
    print("| dynamics | CPU s / episode (median) | x kinematic | steps / episode (median) | ms / step | x kinematic"
          " | outcomes (repeat 0) |")
    print("|---|---:|---:|---:|---:|---:|---|")
    for name in DYNAMICS:
        per_step = np.sum(cpu[name]) / np.sum(steps[name])
        tally = ", ".join(f"{k} {outcomes[name].count(k)}" for k in sorted(set(outcomes[name])))
        print(f"| {name} | {np.median(cpu[name]):.4f} | {np.median(cpu[name]) / base:.2f} | "
              f"{np.median(steps[name]):.0f} | {1e3 * per_step:.3f} | {per_step / base_step:.2f} | {tally} |")
    print()
    manoeuvre_table()


if __name__ == "__main__":
    main()
