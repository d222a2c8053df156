"""Inland additions to the COLREGs (CEVNI in Europe; the Yangtze and Pearl River rules in China), checked
on tracks given along the fairway.

A position is its arc length along the fairway's centre line (m), increasing downstream, with the current
(the convention of `rivernav.env.traffic`: DOWNBOUND = +1); a narrow reach is an interval [top, bottom] of
arc length (`rivernav.env.traffic.narrow_reaches`). Own ship's two duties toward each target:

- upbound gives way to downbound in a narrow reach: own ship, sailing upbound (against the current),
  is never inside a narrow reach together with a downbound target while the two close on each other
  (it waits below the narrows until the downbound vessel is through);
- no overtaking in a narrow reach: own ship never passes a target sailing the same way while both
  are inside the same narrow reach.
"""

from __future__ import annotations

import numpy as np

from rivernav.errors import RivernavError

#: m per step. Moving less than this along the fairway counts as not moving (a vessel waiting, or
#: crossing the channel): neither up- nor downbound.
MIN_ALONG_STEP = 1e-6


def reach_index(arc, reaches) -> np.ndarray:
    """Index of the narrow reach each position lies in (same shape as `arc`), -1 outside every one."""
    arc = np.asarray(arc, dtype=float)
    reaches = np.asarray(reaches, dtype=float).reshape(-1, 2)
    inside = (arc[..., None] >= reaches[:, 0]) & (arc[..., None] <= reaches[:, 1])
    return np.where(inside.any(axis=-1), np.argmax(inside, axis=-1), -1)


def along_direction(arc) -> np.ndarray:
    """Per point (T+1, ...): +1 downbound, -1 upbound, 0 not moving along the fairway; the step that
    arrived at each point (the first point takes the first step's)."""
    arc = np.asarray(arc, dtype=float)
    step = np.diff(arc, axis=0)
    step = np.concatenate((step[:1], step), axis=0)
    return np.where(np.abs(step) > MIN_ALONG_STEP, np.sign(step), 0.0)


def _checked(own_arc, target_arcs):
    own = np.asarray(own_arc, dtype=float)
    targets = np.asarray(target_arcs, dtype=float)
    if targets.ndim == 1:
        targets = targets[:, None]
    if own.ndim != 1 or len(own) < 2 or targets.shape[0] != len(own):
        raise RivernavError(f"own arc must be (T+1,) with T >= 1 and target arcs (T+1, K) over the same steps; "
                            f"got {own.shape} and {targets.shape}")
    return own, targets


def meets_downbound_in_narrows(own_arc, target_arcs, reaches) -> np.ndarray:
    """(K,) bool: own ship was upbound inside a narrow reach with a downbound target of that reach still
    above it (closing): a breach of "upbound gives way to downbound"."""
    own, targets = _checked(own_arc, target_arcs)
    own_reach, target_reach = reach_index(own, reaches), reach_index(targets, reaches)
    same = (own_reach[:, None] >= 0) & (own_reach[:, None] == target_reach)
    meeting = (along_direction(own)[:, None] < 0) & (along_direction(targets) > 0) & (targets < own[:, None])
    return (same & meeting).any(axis=0)


def overtakes_in_narrows(own_arc, target_arcs, reaches) -> np.ndarray:
    """(K,) bool: own ship passed a target sailing the same way while both were inside one narrow reach."""
    own, targets = _checked(own_arc, target_arcs)
    own_reach, target_reach = reach_index(own, reaches), reach_index(targets, reaches)
    same = (own_reach[:, None] >= 0) & (own_reach[:, None] == target_reach)
    own_dir, target_dir = along_direction(own)[:, None], along_direction(targets)
    ahead = np.sign(own[:, None] - targets) * own_dir  # > 0: own ship ahead of the target in its direction
    passed = (ahead[:-1] < 0) & (ahead[1:] >= 0)  # from behind to level or ahead: counted once
    together = same[1:] & same[:-1] & (own_dir[1:] == target_dir[1:]) & (own_dir[1:] != 0)
    return (passed & together).any(axis=0)


def inland_checks(own_arc, target_arcs, reaches) -> list[dict]:
    """Per target: {"upbound_gives_way": no breach of it, "no_overtaking_in_narrows": no breach of it}."""
    meets = meets_downbound_in_narrows(own_arc, target_arcs, reaches)
    overtakes = overtakes_in_narrows(own_arc, target_arcs, reaches)
    return [{"upbound_gives_way": not m, "no_overtaking_in_narrows": not o} for m, o in zip(meets, overtakes)]
