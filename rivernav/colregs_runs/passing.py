"""Passing geometry for the rule-aware navigator: each candidate course sailed forward against the sensed
vessels (closest approach, a crossing ahead of a vessel's bow, which side she passes on), and the time until a
vessel comes within a distance if both hold on."""

from __future__ import annotations

import numpy as np


def manoeuvre_separations(position, velocity, own_speed: float, changes, max_turn: float, dt: float,
                          horizon: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sail each candidate course change forward: (separations (C, K) m, crossed ahead (C, K) bool, passed
    to port (C, K) bool).

    Body frame (own ship at the origin, bow along +x), observed vessels at `position` (K, 2) m with
    relative `velocity` (K, 2) m/s (target minus own, own sailing `own_speed` along the bow). Own ship
    turns toward each of `changes` (C,) rad (CCW positive) at most `max_turn` rad a step, then holds it,
    each step `dt` s over `horizon` s; the targets hold their velocities. Separations are the closest
    approach to each target; crossed ahead, whether own ship crossed a target's course line in front of
    its bow (Rule 15); passed to port, whether the target is on own ship's port side at the closest
    approach (Rule 14: head-on vessels pass port to port).
    """
    changes = np.asarray(changes, dtype=float)
    position, velocity = np.asarray(position, float), np.asarray(velocity, float)
    n = max(int(np.ceil(horizon / dt)), 1)
    steps = np.arange(1, n + 1)
    heading = np.sign(changes)[:, None] * np.minimum(np.abs(changes)[:, None], steps[None] * max_turn)  # (C, n)
    own = np.concatenate((np.zeros((len(changes), 1, 2)),
                          np.cumsum(own_speed * dt * np.stack((np.cos(heading), np.sin(heading)), -1), axis=1)), 1)
    ground = velocity + np.array([own_speed, 0.0])  # each target's own velocity
    t = np.arange(n + 1) * dt
    targets = position[None] + t[:, None, None] * ground[None]  # (n+1, K, 2)
    rel = own[:, :, None, :] - targets[None]  # (C, n+1, K, 2): own ship seen from each target
    distance = np.hypot(rel[..., 0], rel[..., 1])  # (C, n+1, K)
    separations = distance.min(axis=1)
    closest = distance.argmin(axis=1)  # (C, K) the step of the closest approach
    bow = np.concatenate((np.zeros((len(changes), 1)), heading), axis=1)  # (C, n+1) own heading, body frame
    at = np.take_along_axis(rel, closest[:, None, :, None], axis=1)[:, 0]  # (C, K, 2) own minus target
    angle = np.take_along_axis(bow, closest, axis=1)  # (C, K)
    port = np.cos(angle) * (-at[..., 1]) - np.sin(angle) * (-at[..., 0]) > 0  # target left of own bow
    course = ground / np.maximum(np.hypot(*ground.T), 1e-9)[:, None]  # (K, 2)
    side = np.sign(course[:, 0] * rel[..., 1] - course[:, 1] * rel[..., 0])  # (C, n+1, K)
    ahead = np.einsum("kj,cnkj->cnk", course, rel) > 0
    flips = (side[:, 1:] != side[:, :-1]) & (side[:, 1:] != 0) & (side[:, :-1] != 0)
    crossed = (flips & ahead[:, 1:] & ahead[:, :-1]).any(axis=1)
    return separations, crossed, port


def time_within(position, velocity, distance: float) -> np.ndarray:
    """(K,) s until each vessel at relative `position` (K, 2) m, moving at relative `velocity` (K, 2) m/s,
    first comes within `distance` m of own ship if both hold on: 0 if already within, inf if never."""
    p, v = np.atleast_2d(np.asarray(position, float)), np.atleast_2d(np.asarray(velocity, float))
    a, b, c = (v * v).sum(1), 2.0 * (p * v).sum(1), (p * p).sum(1) - distance**2
    disc = b * b - 4.0 * a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where((a > 1e-12) & (disc >= 0), (-b - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * a), np.inf)
    return np.where(c <= 0, 0.0, np.where(t >= 0, t, np.inf))
