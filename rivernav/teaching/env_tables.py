"""Notebook 06's tables and sentence pieces: a config's fields, a give-way encounter, what the sensors see,
the seeded noise episodes with their CPU time, and how a policy's episodes failed."""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pandas as pd

from rivernav.teaching.traffic_figures import noise_runs

FAILURES = ("land", "vessel", "timeout")  # the ways an episode ends short of the goal (EpisodeRecord.outcome)


def fields_table(config) -> pd.DataFrame:
    """A dataclass's fields and values, one row each."""
    return pd.DataFrame([(f.name, getattr(config, f.name)) for f in dataclasses.fields(config)],
                        columns=["field", "value"])


def encounter_summary(kind: str, encounter: dict) -> str:
    """Where the yielding vessel of a `give_way_encounter` turns and passes, and how close the other one comes."""
    yields, holds = encounter["yields"], encounter["holds on"]
    first = int(np.argmax(yields["giving_way"]))
    apart = np.hypot(*(yields["track"][first - 1] - encounter["own"][first - 1]))
    return (f"{kind}: the yielding vessel turns at step {first}, {apart:.0f} m from us, and passes "
            f"{yields['closest']:.0f} m off; the non-yielding one comes within {holds['closest']:.0f} m")


def sensing_row(snap: dict) -> dict:
    """One `sensing_snapshots` moment: the noise's standard deviations and the errors of the vessels in range."""
    in_range = np.hypot(*(snap["true_positions"] - snap["position"]).T) <= snap["sensor_range"]
    dp = np.hypot(*(snap["sensed_positions"] - snap["true_positions"])[in_range].T)
    dv = np.hypot(*(snap["sensed_velocities"] - snap["true_velocities"])[in_range].T)
    return {"sigma": snap["sigma"], "step": snap["step"], "vessels in range": int(in_range.sum()),
            "position sd per axis (m)": round(snap["sigma"] * snap["sensor_range"], 1),
            "velocity sd per axis (m/s)": round(snap["sigma"] * snap["velocity_scale"], 2),
            "mean position error here (m)": round(float(dp.mean()), 1) if len(dp) else np.nan,
            "mean velocity error here (m/s)": round(float(dv.mean()), 2) if len(dv) else np.nan}


def timed_noise_runs(agent, map_name: str, seeds) -> tuple[pd.DataFrame, float]:
    """`noise_runs` of the seeded episodes, and the CPU seconds they took."""
    cpu = time.process_time()
    table = noise_runs(agent, map_name, seeds)
    return table, time.process_time() - cpu


def failure_text(row) -> str:
    """'40 % land, 10 % timeout' of a baseline row (its 'land %', 'vessel %', 'timeout %'); 'none' if none failed."""
    parts = [f"{row[k + ' %']:.0f} % {k}" for k in FAILURES if row[k + " %"] > 0]
    return ", ".join(parts) or "none"
