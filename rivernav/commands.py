"""The `train`, `plan`, `navigate` and `reproduce` subcommands of `python -m rivernav`.

    python -m rivernav plan --map achao --upstream --planner meo-bitstar --batches 20
    python -m rivernav navigate --map achao --episodes 20 --navigator hybrid
    python -m rivernav reproduce --profile quick
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rivernav import atomic
from rivernav.errors import RivernavError
from rivernav.flow import MEAN_CURRENT
from rivernav.navigation import describe
from rivernav.planning.registry import PLANNERS

DEFAULT_CAP_SECONDS = 60.0  # the plan command's safety cap: far above what its default work takes


def _point(text: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError as exc:
        raise RivernavError(f"a point is 'x,y' in metres, e.g. 17503,8304; got {text!r}") from exc
    if not (np.isfinite(x) and np.isfinite(y)):
        raise RivernavError(f"a point needs finite coordinates in metres, e.g. 17503,8304; got {text!r}")
    return x, y


def _endpoints(grid, args):
    start = _point(args.start) if args.start else grid.default_start
    goal = _point(args.goal) if args.goal else grid.default_goal
    if start is None or goal is None:
        raise RivernavError(f"map {grid.name!r} has no default start/goal; pass --start x,y and --goal x,y")
    return (goal, start) if args.upstream else (start, goal)


def _positive(kind):
    """An argparse type: a positive `kind` (int or float), finite; anything else is a one-line CLI error."""
    import argparse

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a positive {kind.__name__}, got {text!r}") from None
        if not (np.isfinite(value) and value > 0):
            raise argparse.ArgumentTypeError(f"expected a positive {kind.__name__}, got {text!r}")
        return value

    return parse


def add_train(sub) -> None:
    from rivernav.study.profiles import PROFILES

    p = sub.add_parser("train", help="train the DQN and ship its checkpoint", description=run_train.__doc__)
    p.add_argument("--profile", choices=sorted(PROFILES), default="quick", help="training profile (default: quick)")
    p.add_argument("--out", default=None, help="shipped agent file; the run's other files go beside it (default: "
                   "the profile's, e.g. data/checkpoints/dqn_achao.pt, its resumable state in build/checkpoints/)")
    p.add_argument("--resume", action="store_true", help="continue the interrupted run (its <name>.full.pt)")
    p.add_argument("--overwrite", action="store_true", help="replace existing outputs")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(run=run_train)


def run_train(args) -> int:
    """Train a DQN profile, ship the best validated weights and evaluate them on held-out seeds."""
    import sys

    from rivernav.study.training_run import run_training, training_outputs

    try:
        run_training(args.profile, args.out, resume=args.resume, overwrite=args.overwrite,
                     progress=not args.no_progress)
    except KeyboardInterrupt as stop:
        again = f"python -m rivernav train --profile {args.profile}" + (f" --out {args.out}" if args.out else "")
        resumable = training_outputs(args.profile, args.out)["full"]
        if resumable.exists():
            hint = f"continue with `{again} --resume{' --overwrite' if args.overwrite else ''}`"
        else:
            hint = f"nothing was saved yet; start again with `{again}{' --overwrite' if args.overwrite else ''}`"
        print(f"\ninterrupted{': ' + str(stop) if str(stop) else ''}; {hint}", file=sys.stderr)
        return 130
    return 0


def add_plan(sub) -> None:
    from rivernav.planning import BITStar, RRTStar

    p = sub.add_parser("plan", help="plan a global route and print its length and energy", description=run_plan.__doc__)
    p.add_argument("--map", default="achao", help="bundled map name or .npz path (default: achao)")
    p.add_argument("--start", help="x,y in metres (default: the map's default start)")
    p.add_argument("--goal", help="x,y in metres (default: the map's default goal)")
    p.add_argument("--upstream", action="store_true", help="swap start and goal: sail against the current")
    p.add_argument("--planner", choices=list(PLANNERS), default="meo-bitstar")
    p.add_argument("--cost", choices=("energy", "length"), default=None,
                   help="objective (default: energy for MEO-BIT*, length for the others)")
    p.add_argument("--batches", type=_positive(int), default=BITStar.default_budget.batches,
                   help=f"BIT* / MEO-BIT* batches (default: {BITStar.default_budget.batches}); the same seed and "
                        "batches give the same route on any machine")
    p.add_argument("--iterations", type=_positive(int), default=RRTStar.default_budget.iterations,
                   help=f"RRT* / Informed RRT* samples (default: {RRTStar.default_budget.iterations})")
    p.add_argument("--max-seconds", type=_positive(float), default=DEFAULT_CAP_SECONDS,
                   help=f"safety cap on planning time (default: {DEFAULT_CAP_SECONDS:g}); if it binds, the route "
                        "depends on the machine's load, and the output says so")
    p.add_argument("--mean-current", type=float, default=MEAN_CURRENT,
                   help=f"mean river current, m/s (default: {MEAN_CURRENT})")
    p.add_argument("--clearance", type=float, default=50.0, help="metres kept from land (default: 50)")
    p.add_argument("--seed", type=int, default=0, help="planner seed, a whole number >= 0 (default: 0)")
    p.add_argument("--out", help="write the path as CSV (x,y in metres); refuses to overwrite without --force")
    p.add_argument("--force", action="store_true", help="replace an existing --out file")
    p.add_argument("--allow-missing-checksums", action="store_true",
                   help="read a --map file whose JSON lacks sha256/frame_sha256 (its grid then goes unchecked)")
    p.set_defaults(run=run_plan)


def check_output_file(out: str | None, force: bool) -> Path | None:
    """The output file, checked before any work: its folder exists, and it is new unless `force`."""
    if out is None:
        return None
    path = Path(out)
    if path.is_dir():
        raise RivernavError(f"--out {path} is a folder; give a file name, e.g. {path / 'route.csv'}")
    if not path.parent.is_dir():
        raise RivernavError(f"the folder of --out {path} does not exist; create it (mkdir -p {path.parent}) or "
                            "choose another --out")
    if path.exists() and not force:
        raise RivernavError(f"{path} exists; choose another --out, or pass --force to replace it")
    return atomic.check_writable_file(path, "--out")  # before the work: a plan is not lost to a read-only folder


def run_plan(args) -> int:
    """Plan a route on a map and print its status, length and energy; the work is counted (batches or
    iterations), so the same seed gives the same route on an idle and a loaded machine."""
    from rivernav.energy import EnergyCost, LengthCost
    from rivernav.flow import FlowField, check_mean_current
    from rivernav.maps import load_map
    from rivernav.planning import Budget, PlanningProblem

    check_mean_current(args.mean_current, "--mean-current")
    if args.seed < 0:
        raise RivernavError(f"--seed must be a whole number >= 0 (numpy's seeds), got {args.seed}; e.g. --seed 0")
    out = check_output_file(args.out, args.force)
    entry = PLANNERS[args.planner]
    grid = load_map(args.map, allow_missing_checksums=args.allow_missing_checksums)
    start, goal = _endpoints(grid, args)
    energy = EnergyCost(FlowField.from_map(grid, mean_current=args.mean_current))
    objective = args.cost or entry.objective
    problem = PlanningProblem(grid, start, goal, cost=energy if objective == "energy" else LengthCost(),
                              clearance=args.clearance)
    planner = entry.make(args.seed)
    result = planner.plan(problem, Budget(batches=args.batches, iterations=args.iterations, seconds=args.max_seconds))
    print(f"{planner.name} on {grid.name}: {result.status}")
    if result.solved:
        print(f"  length {result.length / 1e3:.3f} km, energy {energy.path_cost(result.path) / 1e6:.2f} MJ "
              f"(current {args.mean_current} m/s), {len(result.path)} waypoints")
        print(f"  took {result.elapsed:.2f} s, first solution after {result.time_to_first:.3f} s (times vary with "
              "the machine's load; the route does not)")
        if result.extra.get("stopped") == "seconds":
            print(f"  note: the {args.max_seconds:g} s cap stopped the planner before its work was done, so this "
                  "route depends on the machine's load; raise --max-seconds for a reproducible one")
        if out is not None:
            with atomic.atomic_path(out) as tmp:
                np.savetxt(tmp, result.path, delimiter=",", header="x_m,y_m", comments="", fmt="%.3f")
            print(f"  path written to {out}")
    return 0 if result.solved else 1


def add_navigate(sub) -> None:
    p = sub.add_parser("navigate", help="sail seeded episodes with the hybrid (or a baseline) and report",
                       description=run_navigate.__doc__)
    p.add_argument("--map", default="achao")
    p.add_argument("--navigator", choices=list(describe()), default="hybrid",
                   help="; ".join(f"{key}: {text}" for key, text in describe().items()))
    p.add_argument("--scenario", choices=("dense", "head_on", "crossing", "overtaking"), default="dense")
    p.add_argument("--episodes", type=int, default=10, help="how many evaluation seeds (default: 10)")
    p.add_argument("--checkpoint", default=None, help="DQN checkpoint (default: the shipped one)")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(run=run_navigate)


def run_navigate(args) -> int:
    """Navigate the DQN's held-out evaluation episodes and print success, collisions and energy."""
    from dataclasses import replace

    from rivernav.dqn import DQNAgent, checkpoint
    from rivernav.env.observation import OBS_DIM
    from rivernav.env.river_env import N_ACTIONS
    from rivernav.study.compare import success_rates
    from rivernav.study.navigation_runs import run_navigation_comparison
    from rivernav.study.profiles import PROFILES, shipped_agent_path

    if args.episodes < 1:
        raise RivernavError(f"--episodes must be >= 1, got {args.episodes}")
    agent = DQNAgent.load(args.checkpoint or shipped_agent_path())
    checkpoint.check_fits(agent.obs_dim, agent.n_actions, (OBS_DIM, N_ACTIONS), args.checkpoint or "the shipped agent")
    prof = replace(PROFILES["quick"].experiments, episodes=args.episodes, encounter_episodes=args.episodes)
    table = run_navigation_comparison(agent, prof, scenarios=[args.scenario], map_name=args.map,
                                      names=[args.navigator], progress=not args.no_progress)
    rates = success_rates(table, ["navigator"]).iloc[0]
    print(f"{args.navigator} on {args.map}, {args.scenario} traffic, {int(rates.episodes)} episodes: "
          f"success {rates.success:.0%} (95 % CI {rates.success_lo:.0%}-{rates.success_hi:.0%}); "
          f"land {rates.land}, vessel {rates.vessel}, time-outs {rates.timeout}")
    print(f"  median energy {table.energy.median() / 1e6:.2f} MJ, median decision latency "
          f"{table.decision_latency.median() * 1e3:.3f} ms, replans per episode {table.replans.mean():.1f}")
    return 0


def add_reproduce(sub) -> None:
    from rivernav.study.reproduce import add_arguments, run

    p = sub.add_parser("reproduce", help="run every notebook through papermill and collect build/report",
                       description=run.__doc__)
    add_arguments(p)
    p.set_defaults(run=run)

