"""The held-out COLREG evaluation (issue 22): the plain and the rule-aware hybrid on a shipped encounter set,
graded by the independent checker, at sensing sigma 0, 0.1 and 0.3 through the target tracker.

    python benchmarks/colregs_heldout.py --set evaluation --out build/colregs/evaluation.jsonl
    python benchmarks/colregs_heldout.py --summary build/colregs/evaluation.jsonl
    python benchmarks/colregs_heldout.py --set tuning --sigmas 0 --out build/colregs/tuning.jsonl   # to tune on

Every episode appends its row (and its encounters' rows) to the JSON-lines file as it finishes, so an
interrupted run resumes where it stopped. The summary prints, per navigator and sigma, success, closest
approach and the independent checker's compliance with 95 % Wilson intervals (beside the kit's own
checker's rate), then per rule, then the must-reach lines of issue 22 with their verdicts.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from functools import lru_cache
from pathlib import Path

import pandas as pd

from rivernav.colregs_runs.evaluation import (
    EVALUATION_SIGMAS,
    compliance_summary,
    evaluation_navigators,
    rule_rates,
    run_episode,
)
from rivernav.encounters import load_set

NAVIGATORS = ("hybrid", "rule-aware hybrid")


@lru_cache(maxsize=4)
def _navigators(sigma: float, names: tuple[str, ...]):
    from rivernav.dqn.agent import DQNAgent
    from rivernav.study.profiles import shipped_agent_path

    return evaluation_navigators(DQNAgent.load(shipped_agent_path()), sigma, names)


def task(set_name: str, sigma: float, ids: tuple[str, ...], names: tuple[str, ...] = NAVIGATORS) -> list[dict]:
    """Sail every navigator through the encounters `ids` of `set_name` at `sigma`: the rows to append."""
    specs = {s.id: s for s in load_set(set_name)}
    out = []
    for name, navigator in _navigators(sigma, names).items():
        for spec_id in ids:
            row, encounters = run_episode(name, navigator, specs[spec_id], sigma)
            out.append({"episode": row, "encounters": encounters})
    return out


def done(path: Path, names) -> set[tuple[float, str]]:
    """(sigma, encounter id) of the encounters that every navigator of `names` has already sailed in `path`."""
    if not path.is_file():
        return set()
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    sailed = {(r["episode"]["navigator"], r["episode"]["sigma"], r["episode"]["id"]) for r in rows}
    return {(sigma, i) for _, sigma, i in sailed if all((n, sigma, i) in sailed for n in names)}


def run(set_name: str, sigmas, out: Path, workers: int, per_task: int, names=NAVIGATORS, every: int = 1,
        families=()) -> None:
    specs = [s for s in load_set(set_name) if not families or s.family.startswith(tuple(families))][::every]
    finished = done(out, names)
    todo = [(sigma, tuple(s.id for s in specs[i:i + per_task] if (sigma, s.id) not in finished))
            for sigma in sigmas for i in range(0, len(specs), per_task)]
    todo = [(sigma, ids) for sigma, ids in todo if ids]
    out.parent.mkdir(parents=True, exist_ok=True)
    total = sum(len(ids) for _, ids in todo)
    print(f"{set_name}: {total} encounter x sigma to sail ({len(finished)} already in {out})", flush=True)
    with ProcessPoolExecutor(workers) as pool, out.open("a") as sink:
        futures = [pool.submit(task, set_name, sigma, ids, tuple(names)) for sigma, ids in todo]
        for k, future in enumerate(as_completed(futures), 1):
            for row in future.result():
                sink.write(json.dumps(row) + "\n")
            sink.flush()
            print(f"  {k}/{len(futures)} tasks", flush=True)


def tables(path: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    episodes = pd.DataFrame([r["episode"] for r in rows])
    encounters = pd.DataFrame([e for r in rows for e in r["encounters"]])
    return episodes, encounters


def summary(path: Path) -> None:
    episodes, encounters = tables(path)
    bound = int(episodes.get("cap_bound", pd.Series(dtype=bool)).fillna(False).sum())
    print(f"{len(episodes)} episodes; {bound} with a plan cut short by its wall-clock cap (load-dependent rows)")
    episodes["group"] = episodes.family.map(lambda f: "imazu" if f.startswith("imazu") else "generated")
    encounters["group"] = encounters.family.map(lambda f: "imazu" if f.startswith("imazu") else "generated")
    pd.set_option("display.width", 200)
    print(compliance_summary(episodes).round(3).to_string(index=False))
    print(compliance_summary(episodes, ("navigator", "sigma", "group")).round(3).to_string(index=False))
    rates = rule_rates(encounters)
    print(rates[["navigator", "sigma", "rule", "applies", "pass_rate", "ci95_low", "ci95_high"]].round(3)
          .to_string(index=False))
    overtaken = encounters[encounters.encounter == "being overtaken"]
    if len(overtaken):
        print(compliance_summary_by_class(overtaken).round(3).to_string(index=False))


def ship(path: Path, folder: Path) -> None:
    """The run's tables as CSV in `folder` (episodes, encounters) with the provenance of the run beside them."""
    import datetime
    import subprocess

    episodes, encounters = tables(path)
    # One order whatever order the episodes finished in (a resumed or a per-navigator run appends differently).
    episodes = episodes.sort_values(["navigator", "sigma", "id"], kind="stable")
    encounters = encounters.sort_values(["navigator", "sigma", "id", "target"], kind="stable")
    set_name = str(episodes.set.iloc[0])
    folder.mkdir(parents=True, exist_ok=True)
    episodes.to_csv(folder / f"{set_name}_episodes.csv", index=False)
    encounters.to_csv(folder / f"{set_name}_encounters.csv", index=False)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    meta = {"set": set_name, "episodes": len(episodes), "encounters": len(encounters),
            "sigmas": sorted(episodes.sigma.unique().tolist()), "navigators": sorted(episodes.navigator.unique()),
            "commit": commit, "written": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
            "command": f"python benchmarks/colregs_heldout.py --set {set_name} --out {path}"}
    (folder / f"{set_name}.json").write_text(json.dumps(meta, indent=1) + "\n")
    print(f"wrote {folder}/{set_name}_episodes.csv, _encounters.csv and {set_name}.json")


def compliance_summary_by_class(encounters: pd.DataFrame) -> pd.DataFrame:
    graded = encounters[encounters.compliant.notna()]
    return graded.groupby(["navigator", "sigma", "encounter"]).compliant.agg(["size", "mean"]).reset_index()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--set", default="evaluation", choices=("tuning", "evaluation"))
    parser.add_argument("--sigmas", type=float, nargs="+", default=list(EVALUATION_SIGMAS))
    parser.add_argument("--out", type=Path, default=Path("build/colregs/evaluation.jsonl"))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--per-task", type=int, default=8)
    parser.add_argument("--navigators", nargs="+", default=list(NAVIGATORS), choices=NAVIGATORS)
    parser.add_argument("--every", type=int, default=1, help="sail every k-th encounter only (a quick look)")
    parser.add_argument("--families", nargs="+", default=(), help="sail only the encounters whose family starts "
                        "with one of these (e.g. generated imazu-speed)")
    parser.add_argument("--summary", type=Path, help="print the tables of an earlier run and stop")
    parser.add_argument("--ship", type=Path, help="with --summary: write its tables as CSV into this folder "
                        "(data/colregs/ for the kit's shipped results)")
    args = parser.parse_args(argv)
    if args.summary:
        summary(args.summary)
        if args.ship:
            ship(args.summary, args.ship)
        return 0
    run(args.set, args.sigmas, args.out, args.workers, args.per_task, args.navigators, args.every,
        args.families)
    summary(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
