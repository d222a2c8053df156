"""CPU seconds per dense-traffic episode, per navigator, against an earlier commit's code, side by side.

Two worker processes sail the same episodes: one on this checkout, one on a copy of the `--against`
commit (default c403a5f, made with `git archive` into `--copy`, its numba cache kept there). Each worker
loads its own kit (PYTHONPATH), warms up on a seed outside the measured ones, then sails one episode per
request exactly as a sweep task does (`rivernav.study.episode_sweeps.episode_task`: the env's start and goal,
the episode's first plan on one thread, then the navigator's `navigate` with its replans). The plan cache
of the sweep module is emptied before every episode, so each episode pays its own first plan (in a sweep,
navigators sharing a worker and a seed share it). Requests alternate between the two workers (which goes
first alternates too), so both see the same machine load; the time is the worker's process CPU time
(`time.process_time`) for the episode, torch on one thread in both.

Printed per navigator: median CPU s per episode of each code, the ratio new / old (median of per-seed
ratios and the ratio of totals) and whether every row (success, outcome, steps, replans, energy, ... every
summary field both codes report) is identical seed for seed.

    python benchmarks/episode_cost.py [--seeds 6] [--navigators hybrid planner-only DQN-only planner-shielded]
                                      [--regime dense] [--against c403a5f] [--copy /tmp/rivernav-c403a5f]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
NAVIGATORS = ("hybrid", "planner-only", "DQN-only", "planner-shielded")
# The dense regimes of rivernav.study.named_sweeps.CLAIM_REGIMES (copied: the old code may not have them all).
REGIMES = {
    "dense": {"obstacle_speed_ratio": 0.3, "n_obstacles": 40},
    "dense fast": {"obstacle_speed_ratio": 1.2, "n_obstacles": 40},
    "dense noisy": {"obstacle_speed_ratio": 0.3, "n_obstacles": 40,
                    "traffic": {"kind": "paper", "observation_noise": 0.1}},
    "dense current": {"obstacle_speed_ratio": 0.3, "n_obstacles": 40, "mean_current": 1.0},
}
SKIPPED = {"decision_latency"}  # wall time: not part of an episode's outcome


# ----- the worker: runs in a process whose PYTHONPATH is one code's root -------------------------------
def worker() -> None:
    """Answer JSON requests {condition, seed} on stdin with {row, cpu} on stdout, one per line."""
    import torch

    torch.set_num_threads(1)
    from rivernav.study import episode_sweeps

    agent = episode_sweeps.agent_identity(None)["path"]
    print(json.dumps({"ready": episode_sweeps.__file__}), flush=True)
    for line in sys.stdin:
        request = json.loads(line)
        episode_sweeps._PLANS.clear()  # every episode pays its own first plan
        tic = time.process_time()
        rows = episode_sweeps.episode_task(request["condition"], (request["seed"],), agent)
        cpu = time.process_time() - tic
        row = {k: v for k, v in rows[0].items() if k not in SKIPPED}
        print(json.dumps({"row": row, "cpu": cpu}, default=float), flush=True)


class Worker:
    """A worker process on the code at `root`."""

    def __init__(self, root: Path, label: str):
        env = {**os.environ, "PYTHONPATH": str(root), "PYTHONHASHSEED": "0", "MPLBACKEND": "Agg"}
        self.label = label
        self.proc = subprocess.Popen([sys.executable, str(Path(__file__).resolve()), "--worker"], cwd=root, env=env,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        ready = json.loads(self.proc.stdout.readline())
        if not str(ready["ready"]).startswith(str(root)):
            raise SystemExit(f"{label} worker imported rivernav from {ready['ready']}, not from {root}")

    def episode(self, condition: dict, seed: int) -> dict:
        self.proc.stdin.write(json.dumps({"condition": condition, "seed": seed}) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise SystemExit(f"the {self.label} worker stopped (see its error above)")
        return json.loads(line)

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait()


def old_copy(commit: str, folder: Path) -> Path:
    """The code of `commit` in `folder` (made once with `git archive`; its numba cache then stays there)."""
    if not (folder / "rivernav" / "__init__.py").is_file():
        folder.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(["git", "archive", commit], cwd=ROOT, check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    return folder


def seeds_for(n: int) -> tuple[int, list[int]]:
    """(warm-up seed, the n measured seeds): the DQN's evaluation seeds, the first one kept for warming up."""
    from rivernav.dqn.evaluation import evaluation_seeds

    seeds = [int(s) for s in evaluation_seeds(n + 1)]
    return seeds[0], seeds[1:]


def compare(rows_new: list[dict], rows_old: list[dict]) -> list[str]:
    """Fields that differ between the two codes' rows of one seed (compared on the fields both report)."""
    return [f"seed {a['seed']}: {k} {b[k]!r} -> {a[k]!r}" for a, b in zip(rows_new, rows_old)
            for k in sorted(set(a) & set(b)) if a[k] != b[k]]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--seeds", type=int, default=6, help="episodes per navigator and code")
    parser.add_argument("--navigators", nargs="+", default=list(NAVIGATORS))
    parser.add_argument("--regime", default="dense", choices=list(REGIMES))
    parser.add_argument("--against", default="c403a5f", help="the commit to compare with")
    parser.add_argument("--copy", default=None, help="where its code is kept (default /tmp/rivernav-COMMIT)")
    args = parser.parse_args()
    if args.worker:
        return worker()
    copy = old_copy(args.against, Path(args.copy or f"/tmp/rivernav-{args.against}"))
    warm, seeds = seeds_for(args.seeds)
    workers = {"new": Worker(ROOT, "new"), "old": Worker(copy, "old")}
    print(f"episodes in '{args.regime}' ({REGIMES[args.regime]}), seeds {seeds[0]}..{seeds[-1]} ({len(seeds)}), "
          f"this checkout vs {args.against}; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    results = {}
    for nav in args.navigators:
        condition = {"navigator": nav, **REGIMES[args.regime]}
        for w in workers.values():  # warm-up: compiled loops, the map, the agent, the route planner
            w.episode(condition, warm)
        got = {"new": [], "old": []}
        for i, seed in enumerate(seeds):
            for label in (("new", "old") if i % 2 == 0 else ("old", "new")):
                got[label].append(workers[label].episode(condition, seed))
        results[nav] = got
        report(nav, got)
    for w in workers.values():
        w.close()
    table(results)


def report(nav: str, got: dict) -> None:
    cpu = {k: np.array([r["cpu"] for r in v]) for k, v in got.items()}
    diffs = compare([r["row"] for r in got["new"]], [r["row"] for r in got["old"]])
    print(f"{nav}: CPU s per episode, medians: old {np.median(cpu['old']):.3f}, new {np.median(cpu['new']):.3f}; "
          f"new/old: median of per-seed ratios {np.median(cpu['new'] / cpu['old']):.3f}, of totals "
          f"{cpu['new'].sum() / cpu['old'].sum():.3f}; rows identical: {not diffs}", flush=True)
    for d in diffs:
        print(f"    {d}")
    for r in got["new"]:
        row = r["row"]
        print(f"    seed {row['seed']}: {row['outcome']}, {row.get('steps', '-')} steps, "
              f"{row.get('replans', '-')} replans")


def table(results: dict) -> None:
    print("\n| navigator | old CPU s / episode (median) | new | new / old (totals) | rows identical |")
    print("|---|---|---|---|---|")
    for nav, got in results.items():
        old, new = (np.array([r["cpu"] for r in got[k]]) for k in ("old", "new"))
        same = not compare([r["row"] for r in got["new"]], [r["row"] for r in got["old"]])
        print(f"| {nav} | {np.median(old):.3f} | {np.median(new):.3f} | {new.sum() / old.sum():.3f} | {same} |")


if __name__ == "__main__":
    main()
