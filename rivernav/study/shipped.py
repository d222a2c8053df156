"""Measured sweep tables shipped with the kit: `data/sweeps/<name>.csv` with `<name>.json` beside it (the command,
commit, date and load it ran with), so a notebook or a claim's rule can read a sweep without rerunning it.
"""

from __future__ import annotations

import json
import subprocess
from datetime import UTC, datetime

import pandas as pd

from rivernav.errors import RivernavError


def shipped_paths(name: str):
    from rivernav.resources import data_path

    folder = data_path("sweeps")
    return folder / f"{name}.csv", folder / f"{name}.json"


def ship_table(table: pd.DataFrame, name: str, command: str, **facts) -> None:
    """Write `table` to data/sweeps/NAME.csv and what made it (command, commit, date, `facts`) to NAME.json."""
    from rivernav.resources import output_root

    csv, meta = shipped_paths(name)
    csv.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(csv, index=False)
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=output_root(), capture_output=True,
                            text=True).stdout.strip()
    meta.write_text(json.dumps({"command": command, "commit": commit, "date": datetime.now(UTC)
                               .strftime("%Y-%m-%d %H:%M UTC"), "rows": len(table), **facts}, indent=1) + "\n")


def load_shipped(name: str) -> tuple[pd.DataFrame, dict]:
    """(table, what made it) of a shipped sweep table; a RivernavError naming the command if it is missing."""
    csv, meta = shipped_paths(name)
    if not csv.is_file() or not meta.is_file():
        raise RivernavError(f"no shipped sweep table {csv.name} in {csv.parent}; run `python -m rivernav sweep {name}` "
                            f"and ship it with rivernav.study.shipped.ship_table")
    return pd.read_csv(csv), json.loads(meta.read_text())
