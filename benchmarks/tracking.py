"""The Imazu set under sensing noise with and without the target tracker (issue 22 item 3).

    python benchmarks/tracking.py --out build/tracking.jsonl                 # run (resumes), then print the table
    python benchmarks/tracking.py --summary build/tracking.jsonl             # the table of an earlier run
    python benchmarks/tracking.py --navigator rule-aware --out build/tracking_rule_aware.jsonl
    python benchmarks/tracking.py --achao --out build/tracking_achao.csv    # the paper's waterway and traffic

Every Imazu case (`rivernav.colregs_runs.imazu.run_imazu`, the 22 of `rivernav.scenarios`) is sailed by the
shipped agent (`data/checkpoints/dqn_achao.pt`) inside the plain hybrid (`HybridNavigator.from_agent`) or the
rule-aware one, with the paper's traffic model sensed through noise (`SensingConfig(observation_noise=sigma)`),
once with the raw samples (tracking off, today's behaviour) and once through the
target tracker (`tracking=True`, `rivernav.env.tracking`). The episode seed fixes the noise draws (the
sensing stream is jumped from it), so tracking off and on see the same noise, case by case and seed by seed;
seeds 0 .. --seeds - 1 give several noise draws per case. sigma 0 runs once per mode as a check (the tracker
passes exact values through, so the two rows must be equal).

Reported per (sigma, tracking): episodes, success (reached the goal, no contact) with its 95 % Wilson
interval, vessel contacts (episodes ended within the 50 m safe radius), time-outs, the closest approach
over all episodes and its median, and the share of encounters the kit's checker (`rivernav.colregs.
assess_track`) rates compliant; and per sigma the paired count of episodes only one of the two modes passed.

`--achao`: the sensing-noise runs of benchmarks/results/sensing_noise.md (`noise_runs`: Achao, the paper's
ten random obstacles, the plain hybrid, seeds 2000-2029, one route per seed for every sigma), tracking off
(sigma 0, 0.1, 0.3) and on (sigma 0.1, 0.3); the table of `noise_summary` per (sigma, tracking).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import pandas as pd

SIGMAS = (0.0, 0.1, 0.3)


def navigator(kind: str, sigma: float, tracking: bool):
    """The `kind` navigator ("hybrid" or "rule-aware") with the shipped agent, on an Imazu env at `sigma`."""
    from rivernav.colregs_runs.imazu import imazu_env
    from rivernav.colregs_runs.navigation import rule_aware_navigator
    from rivernav.dqn.agent import DQNAgent
    from rivernav.env import EnvConfig, SensingConfig
    from rivernav.hybrid import HybridNavigator
    from rivernav.study.profiles import shipped_agent_path

    env = imazu_env(EnvConfig(sensing=SensingConfig(observation_noise=sigma, tracking=tracking)))
    agent = DQNAgent.load(shipped_agent_path(), env=env)
    if kind == "rule-aware":
        return rule_aware_navigator(agent, env=env)
    return HybridNavigator.from_agent(agent, env=env)


def conditions(seeds: int) -> list[tuple[float, bool, int]]:
    """(sigma, tracking, seed) to run: sigma 0 at seed 0 only (no noise to draw), the others at every seed."""
    return [(s, t, seed) for s in SIGMAS for seed in (range(1) if s == 0 else range(seeds)) for t in (False, True)]


def run(kind: str, seeds: int, out: Path) -> None:
    """Every condition not yet in `out` (JSON lines, one per episode), appended as each finishes."""
    from rivernav.colregs_runs.imazu import run_imazu

    done = set()
    if out.is_file():
        done = {(r["sigma"], r["tracking"], r["seed"]) for r in map(json.loads, out.read_text().splitlines())}
    out.parent.mkdir(parents=True, exist_ok=True)
    for sigma, tracking, seed in conditions(seeds):
        if (sigma, tracking, seed) in done:
            continue
        start = time.process_time()
        summary, _, _ = run_imazu({kind: navigator(kind, sigma, tracking)}, seed=seed)
        rows = summary.assign(sigma=sigma, tracking=tracking, seed=seed)
        with out.open("a") as f:
            for row in rows.to_dict("records"):
                f.write(json.dumps({k: (v.item() if hasattr(v, "item") else v) for k, v in row.items()}) + "\n")
        print(f"sigma {sigma} tracking {tracking} seed {seed}: {int(rows.success.sum())}/{len(rows)} "
              f"({time.process_time() - start:.0f} CPU s)", file=sys.stderr)


def table(rows: pd.DataFrame) -> pd.DataFrame:
    """One row per (sigma, tracking): success with its interval, contacts, closest approach, compliance."""
    from rivernav.stats import wilson_interval

    out = []
    for (sigma, tracking), g in rows.groupby(["sigma", "tracking"]):
        ok, n = int(g.success.sum()), len(g)
        lo, hi = wilson_interval(ok, n)
        out.append({"sigma": sigma, "tracking": "on" if tracking else "off", "episodes": n,
                    "success": f"{ok / n:.1%}", "95% CI": f"{lo:.0%}-{hi:.0%}",
                    "contacts": int((g.outcome == "vessel").sum()),
                    "timeouts": int((g.outcome == "timeout").sum()),
                    "closest (m)": round(float(g.min_distance.min()), 1),
                    "median closest (m)": round(float(g.min_distance.median()), 1),
                    "compliance (kit)": f"{g.compliant.sum() / g.encounters.sum():.1%}"})
    return pd.DataFrame(out)


def paired(rows: pd.DataFrame) -> pd.DataFrame:
    """Per sigma: episodes (case, seed) only tracking off got through, and only tracking on."""
    wide = rows.pivot_table(index=["sigma", "case", "seed"], columns="tracking", values="success", aggfunc="first")
    wide = wide.astype(bool)
    counts = wide.groupby(level="sigma").apply(
        lambda w: pd.Series({"only off succeeds": int((w[False] & ~w[True]).sum()),
                             "only on succeeds": int((w[True] & ~w[False]).sum())}))
    return counts.reset_index()


ACHAO_SEEDS = range(2000, 2030)  # the seeds of benchmarks/results/sensing_noise.md


def achao(out: Path) -> pd.DataFrame:
    """`noise_runs` on Achao at every sigma, tracking off and on (cached in `out`, a CSV)."""
    from rivernav.dqn.agent import DQNAgent
    from rivernav.study.profiles import shipped_agent_path
    from rivernav.teaching.traffic_figures import noise_runs

    if not out.is_file():
        agent = DQNAgent.load(shipped_agent_path())
        runs = [noise_runs(agent, "achao", ACHAO_SEEDS, sigmas, tracking=t)
                .assign(tracking=t) for t, sigmas in ((False, SIGMAS), (True, SIGMAS[1:]))]  # on = off at sigma 0
        out.parent.mkdir(parents=True, exist_ok=True)
        pd.concat(runs, ignore_index=True).to_csv(out, index=False)
    return pd.read_csv(out)


def achao_table(runs: pd.DataFrame) -> pd.DataFrame:
    from rivernav.teaching.traffic_figures import noise_summary

    tables = [noise_summary(g.drop(columns="tracking")).assign(tracking="on" if t else "off")
              for t, g in runs.groupby("tracking")]
    return pd.concat(tables, ignore_index=True).sort_values(["sigma", "tracking"])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("build/tracking.jsonl"))
    parser.add_argument("--summary", type=Path, help="print the table of an earlier run and stop")
    parser.add_argument("--navigator", choices=("hybrid", "rule-aware"), default="hybrid")
    parser.add_argument("--seeds", type=int, default=5, help="noise seeds per case at sigma > 0")
    parser.add_argument("--achao", action="store_true", help="the Achao noise runs instead of Imazu")
    args = parser.parse_args(argv)
    if args.achao:
        print(achao_table(achao(args.summary or args.out)).to_markdown(index=False))
        return 0
    path = args.summary or args.out
    if args.summary is None:
        run(args.navigator, args.seeds, args.out)
    rows = pd.DataFrame(map(json.loads, path.read_text().splitlines()))
    print(table(rows).to_markdown(index=False))
    print()
    print(paired(rows).to_markdown(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
