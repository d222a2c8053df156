"""Notebook 08's side-by-side: one episode where the hybrid and its two halves end differently.

`find_contrast(navs, grid, seeds)` sails the seeds in order, each with one first plan shared by every
navigator (as `rivernav.study.navigation_runs` does), and returns the first whose navigators end in as many
different outcomes as there are navigators (three: hybrid, planner-only, DQN-only); if no seed of the
list does, the seed with the most different outcomes (the first of them). The search is deterministic:
same seeds, same agent, same answer. `draw_contrast` puts the three tracks side by side on one scene and
`describe_contrast` says in one sentence what differs.

Sailing a seed costs three episodes and a plan, so the seeds are tried in a promising order:
`contrast_candidates(table)` ranks the evaluation seeds of a shipped sweep table (`data/sweeps/claims.csv`,
one row per navigator and episode) by how many different outcomes the navigators had there, all-different
first, the shortest episodes first among equals. The live search then confirms (or not) on today's
code; it never trusts the table.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rivernav.errors import RivernavError
from rivernav.plotting import draw_episode, draw_path, zoom_to
from rivernav.study.navigation_runs import episode_routes

# Our choice: seeds sailed at most (three episodes and a plan each, ~2-10 s on a loaded 2-core machine); the
# ranked candidates put seeds that parted ways in the shipped sweep first, so the first try usually holds.
CONTRAST_TRIES = 4
OUTCOME_WORDS = {"success": "reaches the goal", "land": "runs aground", "vessel": "hits a vessel",
                 "timeout": "runs out of time"}


@dataclass
class Contrast:
    """One episode sailed by every navigator from the same start, goal, first plan and traffic seed."""

    seed: int
    start: np.ndarray
    goal: np.ndarray
    route: np.ndarray  # the first plan every navigator was given
    records: dict  # navigator name -> EpisodeRecord
    searched: int  # seeds sailed to find it

    @property
    def outcomes(self) -> dict[str, str]:
        return {name: rec.outcome for name, rec in self.records.items()}

    @property
    def distinct(self) -> int:
        """How many different outcomes the navigators reached."""
        return len(set(self.outcomes.values()))


def contrast_candidates(table, regime: str = "dense", navigators=("hybrid", "planner-only", "DQN-only")) -> list[int]:
    """Seeds of `table` (a sweep's rows: regime, navigator, seed, outcome, steps) for `regime`, the most different
    outcomes among `navigators` first, then the fewest steps sailed in all (the cheapest to sail again), then by
    seed: the order in which `find_contrast` should try them."""
    rows = table[(table["regime"] == regime) & table["navigator"].isin(list(navigators))]
    if rows.empty:
        raise RivernavError(f"the table has no rows of regime {regime!r} for {list(navigators)}; regimes there: "
                            f"{sorted(set(table['regime']))}")
    by_seed = rows.groupby("seed")
    distinct, steps = by_seed["outcome"].nunique(), by_seed["steps"].sum() if "steps" in rows else by_seed.size() * 0
    return [int(seed) for seed in sorted(distinct.index, key=lambda seed: (-distinct[seed], steps[seed], seed))]


def sail_all(navs: dict, grid, seed: int, env=None, plan_cap_s: float | None = None) -> Contrast | None:
    """Every navigator on episode `seed`, from one shared first plan (None: no plan within the budget)."""
    first = next(iter(navs.values()))
    (_, start, goal), = episode_routes(grid, [seed], env if env is not None else first.env)
    route = first.plan(grid, start, goal, plan_cap_s, seed=seed)
    if route is None:
        return None
    records = {name: nav.navigate(grid, start, goal, seed=seed, route=route) for name, nav in navs.items()}
    return Contrast(int(seed), start, goal, route, records, 0)


def find_contrast(navs: dict, grid, seeds, env=None, plan_cap_s: float | None = None,
                  tries: int = CONTRAST_TRIES) -> Contrast:
    """The first of `seeds` where every navigator ends differently; else, of the first `tries` seeds sailed, the
    one with the most distinct outcomes (the earliest on a tie)."""
    if not navs:
        raise RivernavError("find_contrast needs navigators to compare, e.g. "
                            "rivernav.study.navigation_runs.navigators(agent)")
    best, searched = None, 0
    for seed in list(seeds)[:int(tries)]:
        searched += 1
        found = sail_all(navs, grid, int(seed), env, plan_cap_s)
        if found is None:
            continue
        if best is None or found.distinct > best.distinct:
            best = found
        if found.distinct == len(navs):
            break
    if best is None:
        raise RivernavError(f"no seed of {list(seeds)} gave a first plan on {grid.name!r}: give more seeds or a "
                            "larger plan_cap_s")
    best.searched = searched
    return best


def describe_contrast(contrast: Contrast) -> str:
    """One sentence: how each navigator ended, and how far it sailed."""
    parts = [f"{name} {OUTCOME_WORDS.get(rec.outcome, rec.outcome)} after {rec.steps} steps "
             f"({rec.path_length / 1e3:.1f} km, {rec.min_clearance_vessel:.0f} m from the closest vessel)"
             for name, rec in contrast.records.items()]
    same = "" if contrast.distinct == len(contrast.records) else (
        f" (the most different of the {contrast.searched} seeds searched: {contrast.distinct} outcomes)")
    return f"Episode {contrast.seed}{same}: " + "; ".join(parts) + "."


def draw_contrast(fig, grid, contrast: Contrast, margin: float = 600.0) -> list:
    """One panel per navigator, same map window, same first plan: each track and how it ended."""
    axes = fig.subplots(1, len(contrast.records), sharex=True, sharey=True)
    axes = np.atleast_1d(axes)
    everything = np.vstack([contrast.route, *[rec.trajectory for rec in contrast.records.values()]])
    for ax, (name, rec) in zip(axes, contrast.records.items()):
        draw_episode(ax, grid, rec, title=f"{name}: {rec.outcome} after {rec.steps} steps")
        draw_path(ax, contrast.route, color="0.3", lw=1, ls=":", label="first plan")
        boats = np.asarray(rec.traffic[-1]) if len(rec.traffic) else np.empty((0, 2))
        if len(boats):
            ax.plot(*(boats / 1e3).T, "o", color="#ff7f0e", ms=3, label="other vessels at the end")
        zoom_to(ax, everything, margin)
        ax.legend(loc="lower left", fontsize=7)
    fig.tight_layout()
    return list(axes)
