"""Teaching figures of claim 4 over training seeds (`rivernav.study.seed_stats`): they draw what `claim4_summary`
and `performance_profile` return and compute nothing of their own.

- `draw_seed_iqm`: each seed's held-out success as a dot, the IQM as a bar with its 95 % bootstrap interval,
  the 80 % line of the rule; the avoiders' one run each beside it.
- `draw_profile`: the performance profile (share of seeds at or above tau) with its bootstrap band.
- `draw_improvement`: P(hybrid > avoider) with its interval against the 0.5 of "no better, no worse".
"""

from __future__ import annotations

import numpy as np

from rivernav.study.claims import STABLE_SUCCESS


def draw_seed_iqm(ax, summary: dict) -> None:
    rows = [("DQN alone\n(seed runs)", summary["held_out"], summary["dqn"])]
    rows += [(name, nav["success"], nav) for name, nav in summary.get("navigators", {}).items()]
    for i, (_, runs, est) in enumerate(rows):
        ax.barh(i, est["high"] - est["low"], left=est["low"], height=0.5, color="C0", alpha=0.3)
        ax.plot([est["iqm"]] * 2, [i - 0.25, i + 0.25], color="C0", lw=2)
        jitter = np.linspace(-0.15, 0.15, len(runs)) if len(runs) > 1 else [0.0]
        ax.scatter(runs, i + np.asarray(jitter), s=14, color="k", zorder=3)
    ax.axvline(STABLE_SUCCESS, color="C3", ls="--", lw=1)
    ax.set_yticks(range(len(rows)), [r[0] for r in rows])
    ax.set(xlabel="held-out success (100 episodes)", xlim=(min(0.5, ax.get_xlim()[0]), 1.0))
    ax.set_title("IQM (line) and 95 % stratified-bootstrap interval (band); dots: runs", fontsize=10)


def draw_profile(ax, profile, label: str = "DQN, training seeds") -> None:
    ax.fill_between(profile.tau, profile.low, profile.high, step="post", alpha=0.25, color="C0")
    ax.step(profile.tau, profile.share, where="post", color="C0", label=label)
    ax.axvline(STABLE_SUCCESS, color="C3", ls="--", lw=1)
    ax.set(xlabel="held-out success threshold tau", ylabel="share of seeds >= tau", ylim=(-0.02, 1.02))
    ax.set_title("performance profile with its 95 % bootstrap band", fontsize=10)
    ax.legend(loc="lower left", fontsize=8)


def draw_improvement(ax, summary: dict) -> None:
    items = list(summary.get("improvement", {}).items())
    for i, (_, est) in enumerate(items):
        ax.plot([est["low"], est["high"]], [i, i], color="C2", lw=6, alpha=0.5)
        ax.plot(est["probability"], i, "o", color="C2")
        ax.text(1.02, i, est["verdict"], va="center", fontsize=9, transform=ax.get_yaxis_transform())
    ax.axvline(0.5, color="k", lw=1)
    ax.set_yticks(range(len(items)), [f"P(hybrid > {o})" for o, _ in items])
    ax.set(xlim=(0, 1), xlabel="probability of improvement (95 % interval)")
    ax.set_title("the DQN hybrid against each classical avoider", fontsize=10)
