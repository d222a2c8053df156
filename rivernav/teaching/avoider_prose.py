"""The values notebook 11's computed sentences state: who wins which cell of the comparison sweep, and how the
hybrid's pairings went. Each function returns named values for `rivernav.teaching.prose.say`."""

from __future__ import annotations

import pandas as pd


def winner_lines(won: pd.DataFrame) -> str:
    """One Markdown bullet per cell of `comparison.winners(table)`: its winner, or its leaders if none resolved."""
    lines = []
    for row in won.itertuples():
        where = f"{row.regime}, {row.dynamics}"
        if isinstance(row.winner, str):
            lines.append(f"- **{where}**: {row.winner} wins ({row.top_success:.0%}), significantly better than "
                         "every other")
        else:
            lines.append(f"- **{where}**: no winner resolved; leading: {row.leaders} ({row.top_success:.0%}) "
                         f"with {row.episodes} episodes per navigator")
    return "\n".join(lines)


def _listed(rows, name: str) -> str:
    """' (a in r, d; b in r, d)' for the rows' `name` column, or '' for none."""
    parts = [f"{getattr(r, name)} in {r.regime}, {r.dynamics}" for r in rows.itertuples()]
    return f" ({'; '.join(parts)})" if parts else ""


def plain_values(won: pd.DataFrame, verdicts: pd.DataFrame) -> dict:
    """The counts of 'said plainly': cells, cells with a winner, the hybrid's better / worse pairings (each with
    where), all pairings, and the fewest episodes per arm any cell holds."""
    resolved = won.dropna(subset=["winner"])
    better = verdicts[verdicts.verdict == "better"] if len(verdicts) else verdicts
    worse = verdicts[verdicts.verdict == "worse"] if len(verdicts) else verdicts
    return {"cells": len(won), "winners": len(resolved), "winners_where": _listed(resolved, "winner"),
            "better": len(better), "better_where": _listed(better, "other"), "pairings": len(verdicts),
            "worse": len(worse), "worse_where": _listed(worse, "other"),
            "per_arm": int(won.episodes.min()) if len(won) else 0}
