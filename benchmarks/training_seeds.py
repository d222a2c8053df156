"""Claim 4 of notebook 09 ("Table 1 trains stably"): the paper profile's DQN trained from several seeds.

Each seed: `make train`'s config and world (rivernav.study.profiles.PROFILES["paper"]) with that seed, its best
validated weights evaluated on the 100 held-out evaluation episodes; the curves and results go to
data/training_seeds/ (rivernav.dqn.seed_runs; `load_seed_runs()` reads them back).

    .venv/bin/python benchmarks/training_seeds.py --seeds 1 2
    .venv/bin/python benchmarks/training_seeds.py --seeds 0 --from-run build/x/dqn_achao.pt   # a `train --out` run

`--second-opinion N` (with `--checkpoints`) checks the pick on validation episodes alone: the shipped finalist and
the old pick (the first best periodic validation) each sail N further validation seeds (10**9 + 8 * 10**5 + i, none
of them a periodic or a finalist validation's); written beside the checkpoint, not into the seed files.

`--from-run` takes the seed-0 run that `python -m rivernav train --profile paper --out FILE` already made
(same config, same seed: training is deterministic, so it is the run this script would make) instead of
training it again.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path

import pandas as pd

from rivernav.dqn import DQNAgent, checkpoint, evaluate, summarize
from rivernav.dqn.evaluation import VALIDATION_SEED_BASE
from rivernav.dqn.seed_runs import SEED_RUNS_DIR, finals_rows, seed_run_files, train_seed_run
from rivernav.env import EnvConfig, RiverEnv
from rivernav.study.profiles import PROFILES
from rivernav.study.training_run import outputs

SECOND_OPINION_BASE = VALIDATION_SEED_BASE + 800_000  # validation seeds beyond any periodic or finalist validation


def _commit() -> str:
    return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()


def from_run(agent_file: Path, seed: int, folder: Path, about: dict) -> dict:
    """The files of a finished `train --profile paper --out agent_file` run, as this seed's run."""
    run = PROFILES["paper"].training
    if seed != run.seed:
        sys.exit(f"--from-run is the paper profile's run, seed {run.seed}, not {seed}")
    files, mine = outputs(agent_file.resolve()), seed_run_files(folder, seed)
    report = json.loads(files["eval_json"].read_text())
    validation = pd.read_csv(files["metrics"].with_suffix(".eval.csv"))
    finals_csv = files["metrics"].with_suffix(".finals.csv")
    finals = pd.read_csv(finals_csv) if finals_csv.exists() else pd.DataFrame()
    validation.to_csv(mine["validation"], index=False)
    pd.read_csv(files["metrics"]).to_csv(mine["episodes"], index=False)
    summary = {
        "seed": seed, "steps": report["steps"], "best_step": report["best_step"],
        "best_validation_success": float(validation["success_rate"].max()), "finals": finals_rows(finals),
        "held_out": {"seeds": report["seeds"], **report["policies"]["dqn"]},
        "train_cpu_minutes": report["train_cpu_minutes"], "train_wall_minutes": report["train_minutes"],
        "config": run.config.to_dict(), **about,
        "command": f"python -m rivernav train --profile paper --out {agent_file}",
    }
    mine["summary"].write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def second_opinion(full: Path, episodes: int, env_overrides: dict) -> dict:
    """The shipped finalist and the first best periodic validation on `episodes` further validation seeds."""
    data = checkpoint.load(full, kinds=("training",))
    loop = data["loop"]
    evaluations = pd.DataFrame(loop["evaluations"])
    picks = {"periodic_best": int(evaluations.loc[evaluations["success_rate"].idxmax(), "step"]),
             "finalist": int(loop["best_step"])}
    weights = {c["step"]: c["weights"] for c in loop["candidates"]}
    env = RiverEnv(EnvConfig.from_settings(env_overrides))
    agent = DQNAgent.load(full, env=env)
    seeds = [SECOND_OPINION_BASE + i for i in range(episodes)]
    result = {"seeds": f"{seeds[0]}..{seeds[-1]}"}
    for name, step in picks.items():
        if step not in weights:
            result[name] = {"step": step, "note": "not among the kept finalists"}
            continue
        agent.online.load_state_dict(weights[step])
        result[name] = {"step": step, **summarize(evaluate(env, agent, seeds))}
    full.with_suffix(".second_opinion.json").write_text(json.dumps(result, indent=2) + "\n")
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--out", type=Path, default=SEED_RUNS_DIR)
    parser.add_argument("--from-run", type=Path, default=None, help="seed 0 from this `train --out` agent file")
    parser.add_argument("--learner", choices=("numpy", "torch"), default=None,
                        help="override the profile's DQNConfig.learner (a comparison run; keep it out of data/)")
    parser.add_argument("--second-opinion", type=int, default=0, metavar="N",
                        help="with --checkpoints: the finalist and the old pick on N further validation seeds")
    parser.add_argument("--extend-to", type=int, default=0, metavar="STEPS",
                        help="with --checkpoints: continue each seed's saved run (seed_<s>.full.pt, kept) to STEPS "
                             "steps in a copy, seed_<s>.<STEPS>.full.pt (the same run as one of STEPS from the start)")
    parser.add_argument("--checkpoints", type=Path, default=None,
                        help="keep each run's full training checkpoint here (seed_<s>.full.pt: the finalists' weights)")
    args = parser.parse_args()
    run = PROFILES["paper"].training
    if args.learner is not None:
        run = replace(run, config=run.config.replace(learner=args.learner))
    about = {"commit": _commit(), "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
             "command": "python benchmarks/training_seeds.py " + " ".join(sys.argv[1:])}
    args.out.mkdir(parents=True, exist_ok=True)
    if args.checkpoints:
        args.checkpoints.mkdir(parents=True, exist_ok=True)
    for seed in args.seeds:
        full = None
        if args.from_run is not None:
            summary = from_run(args.from_run, seed, args.out, about)
        else:
            full = args.checkpoints / f"seed_{seed}.full.pt" if args.checkpoints else None
            config = run.config
            if args.extend_to and full is not None:
                config = config.replace(total_steps=args.extend_to)
                full = Path(shutil.copy(full, args.checkpoints / f"seed_{seed}.{args.extend_to}.full.pt"))
            summary = train_seed_run(lambda: RiverEnv(EnvConfig.from_settings(run.env)), config, seed, args.out,
                                     run.test_episodes, checkpoint_path=full, resume=bool(args.extend_to), **about)
        print(f"seed {seed}: held-out success {summary['held_out']['success_rate']:.2f} (best step "
              f"{summary['best_step']}), {summary['train_cpu_minutes']} CPU min of training", flush=True)
        if args.second_opinion and full is not None:
            opinion = second_opinion(full, args.second_opinion, run.env)
            print(f"seed {seed}: on {args.second_opinion} further validation seeds " + ", ".join(
                f"{k} (step {v['step']}) {v.get('success_rate', float('nan')):.2f}" for k, v in opinion.items()
                if k != "seeds"), flush=True)


if __name__ == "__main__":
    main()
