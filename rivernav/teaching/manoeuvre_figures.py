"""The dynamics ladder's standard manoeuvres, drawn: 35-degree turning circles and the 10/10 zig-zag.

`manoeuvre_figure()` runs the manoeuvres (`rivernav.env.manoeuvres`) on the MMG KVLCC2 at the free-running
tests' propeller setting, the MMG at the env's (it holds its speed) and the Nomoto rung, and draws the
tracks in ship lengths (one full circle; the published advance and tactical diameter as lines) and the
zig-zag's heading and rudder against time in ship lengths travelled (t U / L).
"""

from __future__ import annotations

import math

from rivernav.env import manoeuvres, mmg
from rivernav.env.dynamics import MMGShip, make_dynamics

STEP_S = 0.1  # s of integration at 45.5 m: the figures' resolution (the tests use 0.05 s)


def ladder_models(speed: float = 3.0) -> dict:
    """The three models the figure compares, by label."""
    env_mmg = make_dynamics("mmg", speed)
    return {"MMG, tests' propeller": MMGShip(env_mmg.ship, propeller="test"), "MMG, env propeller": env_mmg,
            "Nomoto": make_dynamics("nomoto", speed)}


def manoeuvre_figure(speed: float = 3.0, step: float = STEP_S):
    """Two panels: turning tracks (35 degrees to starboard) and the 10/10 zig-zag's heading and rudder."""
    import matplotlib.pyplot as plt

    fig, (track_ax, zig_ax) = plt.subplots(1, 2, figsize=(11, 4.5))
    published = mmg.PUBLISHED["mmg"]
    for i, (label, model) in enumerate(ladder_models(speed).items()):
        colour = f"C{i}"
        turn = manoeuvres.turning_circle(model, step=step)
        found = manoeuvres.turning_indices(turn)
        L, once = turn.length, turn.heading <= 2 * math.pi  # one full circle
        track_ax.plot(turn.east[once] / L, turn.north[once] / L, color=colour,
                      label=f"{label}: advance {found['advance']:.2f}, TD {found['tactical_diameter']:.2f}")
        zig = manoeuvres.zigzag(model, 10.0, step=step)
        first, second = manoeuvres.overshoots(zig, 10.0)
        lengths = zig.time * model.service_speed / L
        zig_ax.plot(lengths, [math.degrees(p) for p in zig.heading], color=colour,
                    label=f"{label}: overshoots {first:.1f}, {second:.1f} deg")
        if i == 0:
            zig_ax.plot(lengths, [math.degrees(d) for d in zig.rudder], color="0.5", lw=0.8, ls="--",
                        label="rudder (MMG, tests' propeller)")
    advance, diameter = published["turn+35"]
    track_ax.axhline(advance, color="k", ls=":", lw=1, label=f"published advance {advance} (Yasukawa & Yoshimura)")
    track_ax.axvline(diameter, color="k", ls="-.", lw=1, label=f"published tactical diameter {diameter}")
    track_ax.set(xlabel="transfer / L (to starboard)", ylabel="advance / L", aspect="equal",
                 title="35 degree turning circle, KVLCC2 at Fn 0.142")
    zig_ax.axhline(10.0, color="0.7", lw=0.6)
    zig_ax.axhline(-10.0, color="0.7", lw=0.6)
    zig_ax.set(xlabel="ship lengths travelled (t U / L)", ylabel="degrees", title="10/10 zig-zag: heading")
    for ax in (track_ax, zig_ax):
        ax.legend(fontsize=7, loc="lower right" if ax is track_ax else "upper right")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


MANOEUVRES = ("turn+35", "turn-35", "zigzag+10", "zigzag-10", "zigzag+20", "zigzag-20")  # mmg.PUBLISHED's keys


def standard_indices(model, step: float = STEP_S) -> dict[str, tuple[float, float]]:
    """Each of MANOEUVRES on `model`: (advance, tactical diameter) in L, or (first, second) overshoot in degrees."""
    out = {}
    for name in MANOEUVRES:
        side = 1.0 if "+" in name else -1.0
        if name.startswith("turn"):
            found = manoeuvres.turning_indices(manoeuvres.turning_circle(model, side * math.radians(35.0), step=step))
            out[name] = (found["advance"], found["tactical_diameter"])
        else:
            angle = side * float(name.split("zigzag")[1].lstrip("+-"))
            out[name] = manoeuvres.overshoots(manoeuvres.zigzag(model, angle, step=step), angle)
    return out


def manoeuvre_table(speed: float = 3.0, step: float = STEP_S):
    """The published MMG computation and each ladder model on every standard manoeuvre, with each model's
    relative error against the published value (a DataFrame, one row per model and quantity)."""
    import pandas as pd

    published = mmg.PUBLISHED["mmg"]
    rows = []
    for label, model in ladder_models(speed).items():
        found = standard_indices(model, step)
        for name in MANOEUVRES:
            quantities = ("advance L", "tactical diameter L") if name.startswith("turn") else ("1st deg", "2nd deg")
            for i, quantity in enumerate(quantities):
                rows.append({"model": label, "manoeuvre": name, "quantity": quantity, "published": published[name][i],
                             "model value": found[name][i], "error %": 100 * (found[name][i] / published[name][i] - 1)})
    table = pd.DataFrame(rows)
    return table.pivot_table(index=["manoeuvre", "quantity", "published"], columns="model",
                             values="error %", sort=False).round(1).add_suffix(" error %")
