"""What our vessel senses of the other vessels: their positions and velocities, blurred by Gaussian noise.

The noise model (the Sci. Rep. 2025 study's observation noise, sigma = 0, 0.1, 0.3): each step, for
every other vessel j with true position p_j and velocity v_j over ground,

    sensed p_j = p_j + sigma * R * e_j,    sensed v_j = v_j + sigma * U * n_j,    e_j, n_j ~ N(0, I_2),

independent per vessel, per axis and per step. The scales are those the observation divides the values
by (the values' own scale): R = `SensingConfig.sensor_range_m` for positions and U = the env's velocity
scale (m/s; 2 x own speed by default, the head-on closing speed) for velocities. So sigma = 0.1 on a
500 m sensor puts 50 m of noise on a position, and 0.6 m/s on the velocity of a 3 m/s vessel.

One noisy sample per step (`Sensor.sample`, at reset and after each step) serves everything our vessel
senses that step: the DQN's observation, `RiverEnv.sensed_traffic()` (what the hybrid's replanner and
route-blocked check read) and `RiverEnv.nearest_obstacles()`. Which vessels are "within sensor range" is
judged on the sensed positions. Own position, heading and velocity, and the land tentacles, are exact;
so are the traffic itself and the env's collision check. With `Sensing.tracking` (set by
`SensingConfig(tracking=True)`) the samples pass through a target tracker first (`rivernav.env.tracking`)
and everything above reads its estimates.

The noise comes from the sensing stream: a generator jumped (PCG64.jumped) from the episode's generator
as seeded at reset. The same seed gives the same noise, and drawing it never shifts the traffic's own
random stream, so the true traffic is the same at every sigma (for the same actions of our vessel).
sigma = 0 draws nothing and returns the true arrays themselves: episodes are bit-identical to an env
without sensing noise.
"""

from __future__ import annotations

from dataclasses import dataclass
from numbers import Real

import numpy as np

from rivernav.errors import RivernavError

#: The noise levels of the Sci. Rep. 2025 study (s41598-025-05636-3), as shares of the values' scale.
STUDY_SIGMAS = (0.0, 0.1, 0.3)


def checked_sigma(sigma, name: str = "observation noise sigma") -> float:
    """`sigma` as a float, or one RivernavError unless it is a finite real number >= 0 (not a bool)."""
    ok = isinstance(sigma, Real) and not isinstance(sigma, bool) and np.isfinite(sigma) and sigma >= 0
    if not ok:
        raise RivernavError(f"{name} must be a finite number >= 0, a share of the values' scale (e.g. one of "
                            f"{', '.join(map(str, STUDY_SIGMAS))}; 0 = exact sensing), got {sigma!r}")
    return float(sigma)


@dataclass(frozen=True)
class Sensing:
    """Noise std = `sigma` x `position_scale` m on positions and `sigma` x `velocity_scale` m/s on velocities."""

    sigma: float = 0.0
    position_scale: float = 500.0  # m: SensingConfig.sensor_range_m
    velocity_scale: float = 6.0  # m/s: the env's velocity scale (2 x own speed)
    tracking: bool = False  # True: navigators read tracked estimates (rivernav.env.tracking), not raw samples

    def __post_init__(self):
        checked_sigma(self.sigma)
        if not isinstance(self.tracking, bool | np.bool_):
            raise RivernavError(f"Sensing.tracking must be True or False, got {self.tracking!r}")
        for name in ("position_scale", "velocity_scale"):
            value = getattr(self, name)
            if not (isinstance(value, Real) and np.isfinite(value) and value > 0):
                raise RivernavError(f"Sensing.{name} must be a positive finite number, got {value!r}")

    def noise(self, n: int, rng: np.random.Generator) -> np.ndarray | None:
        """(2, n, 2) offsets in metres and m/s (positions, velocities) for `n` vessels; None at sigma 0."""
        if self.sigma == 0:
            return None
        scale = np.array([self.position_scale, self.velocity_scale])[:, None, None]
        return rng.normal(0.0, self.sigma, (2, n, 2)) * scale

    def apply(self, positions, velocities, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """(positions, velocities) blurred with a fresh draw from `rng`; the arrays themselves at sigma 0."""
        offsets = self.noise(len(positions), rng)
        if offsets is None:
            return positions, velocities
        return positions + offsets[0], velocities + offsets[1]


class Sensor:
    """One episode's sensing: `start` at reset, `sample` once per step, `sense` as often as needed.

    Every `sense` between two samples adds the same offsets, so the observation and `sensed_traffic()` of
    one step agree.
    """

    def __init__(self, sensing: Sensing, rng: np.random.Generator | None = None):
        self.sensing, self.rng = sensing, rng
        self.offsets: np.ndarray | None = None

    @property
    def sigma(self) -> float:
        return self.sensing.sigma

    def started(self, episode_rng: np.random.Generator) -> Sensor:
        """A fresh sensor for the episode just seeded into `episode_rng` (which it leaves untouched)."""
        if self.sigma == 0:
            return Sensor(self.sensing)
        return Sensor(self.sensing, np.random.Generator(episode_rng.bit_generator.jumped()))

    def sample(self, n: int) -> None:
        """Draw this step's noise for `n` vessels (nothing at sigma 0)."""
        if self.sigma == 0:
            return
        if self.rng is None:
            raise RivernavError("the sensor has no random stream yet; reset() the env before stepping it")
        self.offsets = self.sensing.noise(n, self.rng)

    def track(self, own_position: np.ndarray, positions: np.ndarray, velocities: np.ndarray) -> None:
        """Nothing to do: a plain sensor keeps no tracks (`rivernav.env.tracking.TrackingSensor` does)."""

    def tracks(self, own_position: np.ndarray):
        raise RivernavError("target tracking is off; switch it on with EnvConfig(sensing=SensingConfig("
                            "tracking=True)) to read tracks (rivernav.env.tracking)")

    def sense(self, positions: np.ndarray, velocities: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(positions, velocities) as sensed this step: the true arrays plus this step's offsets."""
        if self.offsets is None:
            return positions, velocities
        if self.offsets.shape[1] != len(positions):
            raise RivernavError(f"this step's sensing sample covers {self.offsets.shape[1]} vessels but the "
                                f"traffic has {len(positions)}; change the traffic through reset(options=...) "
                                "and let the env sample its sensing again")
        return positions + self.offsets[0], velocities + self.offsets[1]
