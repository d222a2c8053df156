"""A target tracker between sensing and the navigators: one constant-velocity Kalman filter per vessel.

Without it every navigator reads one noisy sample per step (`rivernav.env.sensing`): at sigma 0.1 a 3 m/s
target's course is off by about +-11 degrees, fresh every step. With `SensingConfig(tracking=True)` the env
passes each step's sample through a `TargetTracker` and the observation, `RiverEnv.sensed_traffic()`,
`RiverEnv.nearest_obstacles()` and `RiverEnv.tracks()` all read the tracked estimates.

The filter, per target, state s = (x, y, vx, vy) in m and m/s, one step of `dt` s:

- predict: s <- F s, P <- F P F' + Q, F the constant-velocity motion and Q the white-noise acceleration of
  spectral density `PROCESS_NOISE` (m^2/s^3; Bar-Shalom, Li and Kirubarajan 2001, Sec. 6.2.2), per axis
  q [[dt^3/3, dt^2/2], [dt^2/2, dt]];
- update: both the position and the velocity are measured (z = s + noise, H = I), with the sensing noise's
  own covariance R = diag(sp^2, sp^2, sv^2, sv^2), sp = sigma x position scale, sv = sigma x velocity scale.

Association is by vessel identity (the env knows which vessel is which, as AIS gives an MMSI): the i-th
measurement always belongs to vessel i. A vessel is *detected* in a step when its sensed position lies within
sensor range (the judgement the env makes without a tracker). **Track start**: a vessel detected without a
track starts one from that step's raw measurement (s = z, P = R: position and velocity are both measured, so
one sample is the whole posterior under a flat prior), so a new track's first estimate is the raw sample.
A tracked vessel not detected coasts (predict only); **track loss**: after `LOST_AFTER_STEPS` steps in a row
undetected its track is dropped, and a later detection starts a new track (a new track number, age 1).
The navigators see the vessels detected this step, at their tracked estimates; the others keep their raw
samples (out of range, so no navigator sees them), as a coasting track is memory, not a measurement.

At sigma 0 the measurement is exact (R = 0) and the filter's update returns it unchanged: the tracker passes
the true values through, so episodes with tracking on are bit-identical to tracking off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rivernav.env.sensing import Sensing, Sensor
from rivernav.errors import RivernavError

#: m^2/s^3, spectral density of the targets' white-noise acceleration. Our choice, from Bar-Shalom et al.'s
#: rule that the velocity change over one step is of order sqrt(q dt): the traffic holds its course for
#: minutes (Imazu ships sail straight, fairway vessels follow the lane and alter 30 degrees once to give way),
#: so sqrt(q dt) = 0.07 m/s per 5 s step (2 % of a 3 m/s speed). At sigma 0.1 the filter then averages ~20
#: velocity samples: a 3 m/s target's tracked course is within ~2.5 degrees (std) against ~11 raw, and a
#: 40 degree turn is followed within MANOEUVRE_STEPS steps (~11). Halving q smooths to ~2.1 degrees but lags
#: a turn by ~15 steps; doubling it follows in ~7 but smooths only to ~3 (tests/test_tracking.py measures q).
PROCESS_NOISE = 1e-3
#: Steps in a row a tracked vessel may go undetected before its track is dropped. Our choice: 3 steps (15 s)
#: bridge the drop-outs of a target near the range limit at sigma 0.3 (150 m of noise on a 500 m range)
#: while a truly departed target is forgotten before it could come back as another encounter.
LOST_AFTER_STEPS = 3
#: Steps within which the tracked course of a 3 m/s target that turns 40 degrees comes, on average over
#: seeds, within MANOEUVRE_TOLERANCE_DEG of its new course at sigma 0.1 (measured in tests/test_tracking.py).
MANOEUVRE_STEPS = 12
MANOEUVRE_TOLERANCE_DEG = 10.0


def motion_model(dt: float, q: float = PROCESS_NOISE) -> tuple[np.ndarray, np.ndarray]:
    """(F, Q), 4 x 4, of the constant-velocity model with white-noise acceleration q over `dt` s."""
    if not (math.isfinite(dt) and dt > 0 and math.isfinite(q) and q >= 0):
        raise RivernavError(f"the tracker needs a time step dt > 0 s and process noise q >= 0 m^2/s^3, got "
                            f"dt={dt!r}, q={q!r}")
    eye = np.eye(2)
    f = np.block([[eye, dt * eye], [0 * eye, eye]])
    qq = q * np.block([[dt**3 / 3 * eye, dt**2 / 2 * eye], [dt**2 / 2 * eye, dt * eye]])
    return f, qq


def measurement_noise(sensing: Sensing) -> np.ndarray:
    """R, 4 x 4: the covariance of a sensed (x, y, vx, vy) under `sensing` (rivernav.env.sensing)."""
    sp, sv = sensing.sigma * sensing.position_scale, sensing.sigma * sensing.velocity_scale
    return np.diag([sp**2, sp**2, sv**2, sv**2])


@dataclass(frozen=True)
class Tracks:
    """The tracked vessels a navigator sees this step (index order): what `RiverEnv.tracks()` returns.

    Angles are the env's (radians, counter-clockwise from east, as `RiverEnv.heading`); `age` counts the
    steps since the track started (1 on its first step); `track` numbers tracks in the order they started.
    """

    vessel: np.ndarray  # (m,) int: the vessel's index in the traffic (its identity)
    track: np.ndarray  # (m,) int
    positions: np.ndarray  # (m, 2) m
    velocities: np.ndarray  # (m, 2) m/s over ground
    age: np.ndarray  # (m,) int steps

    @property
    def course(self) -> np.ndarray:
        """(m,) rad: the direction of each tracked velocity."""
        return np.arctan2(self.velocities[:, 1], self.velocities[:, 0])

    @property
    def speed(self) -> np.ndarray:
        """(m,) m/s: the norm of each tracked velocity."""
        return np.hypot(self.velocities[:, 0], self.velocities[:, 1])


class TargetTracker:
    """One constant-velocity Kalman filter per vessel of an episode, vessels associated by identity."""

    def __init__(self, n: int, dt: float, measurement_cov: np.ndarray, q: float = PROCESS_NOISE,
                 lost_after: int = LOST_AFTER_STEPS):
        self.f, self.q = motion_model(dt, q)
        self.r = np.asarray(measurement_cov, dtype=float)
        self.exact = not self.r.any()  # zero measurement noise: the update returns the measurement
        self.lost_after = int(lost_after)
        self.state = np.full((n, 4), np.nan)
        self.cov = np.zeros((n, 4, 4))
        self.active = np.zeros(n, dtype=bool)
        self.detected = np.zeros(n, dtype=bool)
        self.age = np.zeros(n, dtype=np.int64)
        self.missed = np.zeros(n, dtype=np.int64)
        self.track = np.full(n, -1, dtype=np.int64)
        self.started = 0  # tracks started so far: the next track's number

    def __len__(self) -> int:
        return len(self.state)

    def update(self, positions, velocities, detected) -> None:
        """One step: predict every track, correct the detected vessels' with (positions, velocities)."""
        z, detected = self._checked(positions, velocities, detected)
        old = self.active.copy()
        self.state[old] = self.state[old] @ self.f.T
        self.cov[old] = self.f @ self.cov[old] @ self.f.T + self.q
        self.age[old] += 1
        self.missed[old] = np.where(detected[old], 0, self.missed[old] + 1)
        lost = old & (self.missed > self.lost_after)
        self.active[lost], self.state[lost], self.track[lost] = False, np.nan, -1
        fresh = detected & ~self.active
        self.state[fresh], self.cov[fresh], self.age[fresh], self.missed[fresh] = z[fresh], self.r, 1, 0
        self.track[fresh] = self.started + np.arange(int(fresh.sum()))
        self.started += int(fresh.sum())
        self.active |= fresh
        self._correct(np.flatnonzero(old & detected), z)
        self.detected = detected

    def _correct(self, idx: np.ndarray, z: np.ndarray) -> None:
        if not len(idx):
            return
        if self.exact:
            self.state[idx], self.cov[idx] = z[idx], 0.0
            return
        p = self.cov[idx]
        gain = np.linalg.solve(p + self.r, p).transpose(0, 2, 1)  # K = P (P + R)^-1, P and R symmetric
        self.state[idx] += np.einsum("kij,kj->ki", gain, z[idx] - self.state[idx])
        p = p - gain @ p
        self.cov[idx] = 0.5 * (p + p.transpose(0, 2, 1))

    def _checked(self, positions, velocities, detected) -> tuple[np.ndarray, np.ndarray]:
        z = np.hstack((np.asarray(positions, dtype=float), np.asarray(velocities, dtype=float)))
        detected = np.asarray(detected, dtype=bool)
        if z.shape != (len(self), 4) or detected.shape != (len(self),):
            raise RivernavError(f"the tracker follows {len(self)} vessels; give (n, 2) positions and velocities "
                                f"and (n,) detected flags for n = {len(self)}, got {z.shape[0]} rows")
        bad = detected & ~np.isfinite(z).all(axis=1)
        if bad.any():
            raise RivernavError(f"the measurement of vessel(s) {np.flatnonzero(bad).tolist()} holds NaN or "
                                "infinite values; a tracker only takes finite positions (m) and velocities (m/s)")
        return z, detected

    def estimates(self, positions: np.ndarray, velocities: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(positions, velocities): the tracked estimates of the vessels detected this step, the given values
        (this step's raw sample) for the rest."""
        shown = self.detected
        if self.exact or not shown.any():
            return positions, velocities
        return (np.where(shown[:, None], self.state[:, :2], positions),
                np.where(shown[:, None], self.state[:, 2:], velocities))


class TrackingSensor(Sensor):
    """A `Sensor` whose `sense` returns tracked estimates: `track` feeds it each step's sample."""

    def __init__(self, sensing: Sensing, dt: float, sensor_range: float, rng: np.random.Generator | None = None):
        super().__init__(sensing, rng)
        self.dt, self.sensor_range = float(dt), float(sensor_range)
        self.tracker: TargetTracker | None = None

    def started(self, episode_rng: np.random.Generator) -> TrackingSensor:
        """A fresh sensor, with no tracks, for the episode just seeded into `episode_rng` (left untouched)."""
        rng = super().started(episode_rng).rng
        return TrackingSensor(self.sensing, self.dt, self.sensor_range, rng)

    def track(self, own_position: np.ndarray, positions: np.ndarray, velocities: np.ndarray) -> None:
        """Feed this step's sample (drawn by `sample`) of the true (positions, velocities) to the tracker."""
        raw_p, raw_v = super().sense(positions, velocities)
        if self.tracker is None or len(self.tracker) != len(positions):
            self.tracker = TargetTracker(len(positions), self.dt, measurement_noise(self.sensing))
        detected = np.hypot(*(raw_p - own_position).T) <= self.sensor_range
        self.tracker.update(raw_p, raw_v, detected)

    def sense(self, positions: np.ndarray, velocities: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(positions, velocities) as sensed this step: the tracked estimates of the vessels detected."""
        raw_p, raw_v = super().sense(positions, velocities)
        if self.tracker is None:
            raise RivernavError("the tracker has no sample yet; reset() the env before reading what it senses")
        return self.tracker.estimates(raw_p, raw_v)

    def tracks(self, own_position: np.ndarray, coasting: bool = False) -> Tracks:
        """The tracks a navigator sees now: vessels detected this step whose estimate is within sensor range;
        with `coasting`, also the tracks coasting through a missed detection (a vessel near the range limit
        whose noisy sample fell outside it), at their predicted estimates."""
        t = self.tracker
        if t is None:
            raise RivernavError("the tracker has no sample yet; reset() the env before reading its tracks")
        shown = t.active if coasting else t.detected
        seen = shown & (np.hypot(*(t.state[:, :2] - own_position).T) <= self.sensor_range)
        idx = np.flatnonzero(seen)
        return Tracks(idx, t.track[idx].copy(), t.state[idx, :2].copy(), t.state[idx, 2:].copy(), t.age[idx].copy())


def env_sensor(sensing: Sensing, dt: float, sensor_range: float) -> Sensor:
    """The sensor of an env: a `TrackingSensor` when `sensing.tracking`, else the plain `Sensor`."""
    if sensing.tracking:
        return TrackingSensor(sensing, dt, sensor_range)
    return Sensor(sensing)
