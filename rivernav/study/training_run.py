"""What `python -m rivernav train` does with a profile: train, ship the best validated weights, evaluate.

Shipping: the online weights with the best validation success (validation seeds, disjoint from
training) go to `<out>` with the config; the evaluation on further seeds (disjoint from both) goes to
`<out stem>.eval.json` and `.eval.csv`, beside the random policy and the env's scripted waypoint
follower, so the learnt agent is always reported next to its baselines. The resumable checkpoint goes
beside `<out>` (`<out stem>.full.pt`); for a profile's own shipped file, whose folder is shipped data, it
goes to build/checkpoints/ instead (too big to ship).
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pandas as pd

from rivernav import atomic
from rivernav.dqn.agent import DQNAgent
from rivernav.dqn.evaluation import evaluate, evaluation_seeds, summarize
from rivernav.dqn.training import train
from rivernav.errors import RivernavError
from rivernav.resources import output_root
from rivernav.study.profiles import profile, training_out_path


def outputs(out: Path, resume_dir: Path | None = None) -> dict[str, Path]:
    """Every file a training run writes, from the shipped agent path; the resumable checkpoint goes to
    `resume_dir` (default: beside the agent)."""
    stem = out.with_suffix("")
    return {
        "agent": out,
        "metrics": stem.with_suffix(".metrics.csv"),
        "eval_json": stem.with_suffix(".eval.json"),
        "eval_csv": stem.with_suffix(".eval.csv"),
        "full": (resume_dir or out.parent) / f"{out.stem}.full.pt",
    }


def training_outputs(name: str, out: str | None = None) -> dict[str, Path]:
    """The files of profile `name` trained to `out` (default: the profile's own shipped file)."""
    run = profile(name).training
    if out is not None:
        return outputs(Path(out).resolve())
    return outputs(training_out_path(run), resume_dir=output_root() / "build" / "checkpoints")


def make_env_factory(env_overrides: dict):
    from rivernav.env import EnvConfig, RiverEnv

    return lambda: RiverEnv(EnvConfig.from_settings(env_overrides))


def check_outputs(files: dict[str, Path], resume: bool, overwrite: bool) -> None:
    """Refuse, before any work, to replace outputs without --overwrite or to resume from nothing."""
    mine = ("agent", "eval_json", "eval_csv") if resume else ("agent", "metrics", "eval_json", "eval_csv")
    existing = [str(files[k]) for k in mine if files[k].exists()]  # a resumed run owns its metrics file
    if existing and not overwrite:
        raise RivernavError(f"{', '.join(existing)} exist; pass --overwrite to replace them")
    if resume and not files["full"].exists():
        raise RivernavError(f"nothing to resume: {files['full']} does not exist; start the run without --resume")
    if files["full"].exists() and not (resume or overwrite):
        raise RivernavError(f"an earlier run's checkpoint {files['full']} exists; pass --resume to continue it "
                            "or --overwrite to start again")


def run_training(name: str, out: str | None = None, resume: bool = False, overwrite: bool = False,
                 progress: bool = True, log=print) -> dict:
    """Train profile `name`, ship the best validated weights to `out`, evaluate them; returns the summary.

    The reported minutes are the whole run's, every resumed part included.
    """
    run = profile(name).training
    files = training_outputs(name, out)
    if out is not None and not files["agent"].parent.is_dir():
        raise RivernavError(f"the folder of --out {files['agent']} does not exist; create it or choose another --out")
    check_outputs(files, resume, overwrite)
    for path in (files["agent"], files["full"]):  # before the work: a trained agent is not lost to a read-only folder
        atomic.check_writable_folder(path.parent, "--out").mkdir(parents=True, exist_ok=True)
    make_env = make_env_factory(run.env)
    result = train(make_env, run.config, seed=run.seed, checkpoint_path=files["full"], resume=resume,
                   overwrite=overwrite and not resume, metrics_path=files["metrics"], progress=progress)
    minutes, cpu_minutes = result.total_seconds / 60, result.total_cpu_seconds / 60
    log(f"trained {result.steps} steps in {minutes:.1f} min ({cpu_minutes:.1f} CPU min"
        f"{', all parts of the resumed run' if resume else ''}); best validation at step {result.best_step}")
    agent = result.agent
    if result.best_online is not None:
        agent.online.load_state_dict(result.best_online)
    agent.save(files["agent"], overwrite=True, profile=name, seed=run.seed, steps=result.steps,
               best_step=result.best_step, env=run.env, commit=_git_commit())
    env = make_env()
    summary = evaluation_report(DQNAgent.load(files["agent"], env=env), env, run.test_episodes, files["eval_csv"])
    summary.update(profile=name, steps=result.steps, best_step=result.best_step, train_minutes=round(minutes, 2),
                   train_cpu_minutes=round(cpu_minutes, 2))
    atomic.write_text(files["eval_json"], json.dumps(summary, indent=2) + "\n")
    log(json.dumps(summary["policies"], indent=2))
    return summary


def evaluation_report(agent: DQNAgent, env, n_episodes: int, csv_path: Path | None = None) -> dict:
    """The agent, the random policy and the waypoint follower on the same `n_episodes` evaluation seeds."""
    from rivernav.env import RandomPolicy, WaypointFollower

    policies = {"dqn": agent, "random": RandomPolicy(env.action_space.n, seed=0),
                "waypoint_follower": WaypointFollower(env.config.world.heading_step_rad)}
    seeds = evaluation_seeds(n_episodes)
    tables = {name: evaluate(env, policy, seeds).assign(policy=name) for name, policy in policies.items()}
    if csv_path is not None:
        with atomic.atomic_path(csv_path) as tmp:
            pd.concat(tables.values()).to_csv(tmp, index=False)
    return {"seeds": f"{seeds[0]}..{seeds[-1]}", "policies": {k: summarize(t) for k, t in tables.items()}}


def _git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=output_root(), capture_output=True,
                              text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""
