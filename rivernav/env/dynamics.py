"""The ship-dynamics ladder of `RiverEnv` (`WorldConfig.dynamics`): kinematic, Nomoto, MMG.

- "kinematic" (the paper's, the default): the heading steps at once and the vessel sails at the
  commanded speed; `RiverEnv` moves it itself and builds no model from here.
- "nomoto": a first-order Nomoto yaw model with a neutral rudder angle, T r' + r = K (delta + delta_0)
  (Nomoto et al. 1957; delta_0 is Norrbin's constant term, Fossen 2011 sec. 7.2.3), with a first-order
  surge lag toward the commanded speed; the course is the heading (no drift angle). K', T' and delta_0 are
  fitted to the KVLCC2's published +35 degree turning circle and +10/10 zig-zag.
- "mmg": the 3-DOF MMG standard model with the KVLCC2's coefficients (`rivernav.env.mmg`); the propeller
  turns at the revolutions whose thrust balances the hull at the commanded speed (set at once: the hull's
  mass is the surge lag), so the ship holds that speed on a straight course.

Both dynamic rungs steer through the same rudder: a heading autopilot (PD, Fossen 2011, Handbook of
Marine Craft Hydrodynamics and Motion Control, sec. 12.2.6: pole placement on the Nomoto model) sets
the rudder command from the commanded heading (the action: heading + turn x heading_step), limited to
+-35 degrees and followed at the steering gear's rate. The ship is the KVLCC2 Froude-scaled to the
length where the env's speed is the KVLCC2 model's Fn = 0.142 (`mmg.froude_length`: 45.5 m at
3 m/s), so its manoeuvres in ship lengths are the KVLCC2's.

One interface: `model.advance(commanded_heading, commanded_speed, dt)` integrates `dt` seconds in
fixed sub-steps and returns the new heading and the step's motion through the water, in the env's
frame (x east, y north, heading counter-clockwise from east). The MMG and Nomoto equations use the
nautical frame (heading clockwise from north, starboard positive); this module converts.
"""

from __future__ import annotations

import math

import numpy as np

from rivernav.env import mmg
from rivernav.errors import RivernavError

DYNAMICS = ("kinematic", "nomoto", "mmg")
MAX_RUDDER = math.radians(35.0)  # rad: the standard rudder limit (IMO MSC.137(76) turning test at 35 degrees)
# rad/s at full scale: the KVLCC2's steering gear in SIMMAN (2.32 deg/s for the 320 m ship; SIMMAN 2020 case
# 1.2), Froude-scaled below.
FULL_SCALE_RUDDER_RATE = math.radians(2.32)
FULL_SCALE_LENGTH = 320.0  # m, the KVLCC2's L_pp (SIMMAN 2008)
MAX_SUBSTEP_S = 1.0  # s of integration per sub-step at 45 m; our choice: advance within 1 % of a 0.1 s run
# The autopilot's closed-loop natural frequency in units of U / L, and its damping ratio; our choice: one
# ship length of travel per radian of response, critically damped, so a 15 degree heading change settles
# to within a degree in under 5 ship lengths and overshoots by under a degree (tests/test_dynamics.py).
AUTOPILOT_BANDWIDTH = 1.0
AUTOPILOT_DAMPING = 1.0
# The Nomoto rung's K', T' (non-dimensional: K = K' U / L, T = T' L / U) and neutral rudder angle delta_0
# (rad, nautical sign: < 0 is to port) for the KVLCC2: fitted to its published +35 degree advance and
# tactical diameter and both +10/10 overshoots (`mmg.PUBLISHED["mmg"]`, Yasukawa & Yoshimura 2015) by
# scripts/fit_nomoto.py (Nelder-Mead at 0.1 s sub-steps). delta_0 carries the KVLCC2's
# port-starboard asymmetry (its published port turn is tighter and its port swings larger: the propeller's
# side force), without which a symmetric first-order model's second overshoot stays near half the tanker's.
# Unfitted checks at 0.05 s (tests/test_dynamics.py): the -35 degree turn within 4 % and the -10/10 second
# overshoot within 4 %; the -10/10 first overshoot 16 % high; the 20/20 zig-zag is beyond a linear yaw model
# (25-110 % high). At the env's 1 s sub-steps the fitted values move by under 4 %.
NOMOTO_K = 1.881
NOMOTO_T = 4.560
NOMOTO_RUDDER_BIAS = -0.02663  # rad (-1.53 degrees)
# The autopilot's design model (its gains, `Autopilot`): the symmetric first-order fit to the +35 degree turn
# and first 10/10 overshoot alone (K' 1.306, T' 2.643), kept for both dynamic rungs so the MMG rung's
# steering does not move with the Nomoto rung's constants; an autopilot designed on a nominal model, as in
# practice.
AUTOPILOT_DESIGN_K = 1.306
AUTOPILOT_DESIGN_T = 2.643
# Surge time constant of the Nomoto rung in units of L / U: the MMG KVLCC2's 63 % time when its propeller is
# set for half speed (9.1 L / U, `tests/test_dynamics.py` measures it).
NOMOTO_SURGE_T = 9.1


def check_dynamics(name) -> str:
    if name not in DYNAMICS:
        raise RivernavError(f"WorldConfig.dynamics must be one of {', '.join(DYNAMICS)}, got {name!r}")
    return name


def make_dynamics(name: str, speed: float):
    """The model for `WorldConfig.dynamics` at service speed `speed` m/s, or None for the kinematic vessel."""
    check_dynamics(name)
    if name == "kinematic":
        return None
    ship = mmg.Ship(mmg.froude_length(speed))
    return NomotoShip(ship) if name == "nomoto" else MMGShip(ship)


def wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


class Autopilot:
    """PD heading control on the Nomoto model: delta_c = Kp (psi_c - psi) - Kd r, clipped at +-35 degrees.

    Gains by pole placement (Fossen 2011, sec. 12.2.6): Kp = T w^2 / K, Kd = (2 zeta w T - 1) / K with
    w = AUTOPILOT_BANDWIDTH U / L, for the ship's Nomoto K and T at speed U.
    """

    def __init__(self, length: float, speed: float):
        k, t = AUTOPILOT_DESIGN_K * speed / length, AUTOPILOT_DESIGN_T * length / speed
        w = AUTOPILOT_BANDWIDTH * speed / length
        self.kp = t * w * w / k
        self.kd = max(2.0 * AUTOPILOT_DAMPING * w * t - 1.0, 0.0) / k

    def rudder(self, psi_c: float, psi: float, r: float) -> float:
        command = self.kp * wrap(psi_c - psi) - self.kd * r
        return min(max(command, -MAX_RUDDER), MAX_RUDDER)


class _Dynamic:
    """Shared state and stepping of the two dynamic rungs (nautical frame inside)."""

    def __init__(self, ship: mmg.Ship):
        self.ship, self.length = ship, ship.length
        self.service_speed = ship.service_speed
        self.rudder_rate = FULL_SCALE_RUDDER_RATE * math.sqrt(FULL_SCALE_LENGTH / ship.length)
        self.max_substep = MAX_SUBSTEP_S * math.sqrt(ship.length / mmg.froude_length(3.0))
        self.autopilot = Autopilot(ship.length, ship.service_speed)
        self.rudder_law = None  # a manoeuvre's law (t, psi, delta) -> delta_c; None: the autopilot
        self.time = 0.0
        self.reset(0.0, ship.service_speed)

    def reset(self, heading: float, speed: float) -> None:
        """Straight ahead at `heading` (env frame) and `speed` m/s through the water, rudder amidships."""
        self.psi, self.u, self.v, self.r, self.delta = math.pi / 2 - heading, float(speed), 0.0, 0.0, 0.0
        self.north = self.east = 0.0
        self.time = 0.0

    @property
    def heading(self) -> float:
        """Env frame: radians counter-clockwise from east."""
        return wrap(math.pi / 2 - self.psi)

    @property
    def speed(self) -> float:
        return math.hypot(self.u, self.v)

    def velocity(self) -> np.ndarray:
        """(east, north) m/s through the water, at midship."""
        c, s = math.cos(self.psi), math.sin(self.psi)
        return np.array([self.u * s + self.v * c, self.u * c - self.v * s])

    def advance(self, commanded_heading: float, commanded_speed: float, dt: float):
        """Integrate `dt` s toward the commanded heading (env frame) and speed; returns (heading, displacement
        (east, north) m through the water, velocity (east, north) m/s through the water at the end, mean speed)."""
        n = max(1, math.ceil(dt / self.max_substep - 1e-9))
        h = dt / n
        psi_c = math.pi / 2 - commanded_heading
        north0, east0, speed_sum = self.north, self.east, 0.0
        self.command(commanded_speed)
        for _ in range(n):
            law = self.rudder_law
            delta_c = self.autopilot.rudder(psi_c, self.psi, self.r) if law is None else law(self.time, self.psi,
                                                                                              self.delta)
            self.delta += min(max(delta_c - self.delta, -self.rudder_rate * h), self.rudder_rate * h)
            self.substep(h)
            self.time += h
            speed_sum += self.speed
        return self.heading, np.array([self.east - east0, self.north - north0]), self.velocity(), speed_sum / n


class MMGShip(_Dynamic):
    """The MMG KVLCC2 (`rivernav.env.mmg`) with its propeller set for the commanded speed; RK4 sub-steps.

    `propeller`: "balance" (the env's) sets the revolutions whose thrust balances the hull at the commanded
    speed, so the ship holds it on a straight course; "test" sets the published free-running tests' ratio
    of revolutions to approach speed (`mmg.MODEL_SELF_PROPULSION_RPS`), for the standard manoeuvres.
    """

    def __init__(self, ship: mmg.Ship, propeller: str = "balance"):
        if propeller not in ("balance", "test"):
            raise RivernavError(f"propeller must be 'balance' or 'test', got {propeller!r}")
        balance = propeller == "balance"
        self.rps_per_speed = ship.propeller_rps(1.0) if balance else ship.test_rps() / ship.service_speed
        super().__init__(ship)

    def reset(self, heading: float, speed: float) -> None:
        super().reset(heading, speed)
        self.n = self.rps_per_speed * speed

    def command(self, speed: float) -> None:
        """Propeller revolutions of a steady straight run at `speed` (at once: the hull's inertia is the lag)."""
        self.n = self.rps_per_speed * speed

    def substep(self, h: float) -> None:
        ship, delta, n = self.ship, self.delta, self.n

        def rates(u, v, r, psi):
            du, dv, dr = ship.accelerations(u, v, r, delta, n)
            c, s = math.cos(psi), math.sin(psi)
            return du, dv, dr, r, u * c - v * s, u * s + v * c

        u, v, r, psi = self.u, self.v, self.r, self.psi
        k1 = rates(u, v, r, psi)
        k2 = rates(u + 0.5 * h * k1[0], v + 0.5 * h * k1[1], r + 0.5 * h * k1[2], psi + 0.5 * h * k1[3])
        k3 = rates(u + 0.5 * h * k2[0], v + 0.5 * h * k2[1], r + 0.5 * h * k2[2], psi + 0.5 * h * k2[3])
        k4 = rates(u + h * k3[0], v + h * k3[1], r + h * k3[2], psi + h * k3[3])
        w = h / 6.0
        self.u += w * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        self.v += w * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        self.r += w * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
        self.psi += w * (k1[3] + 2 * k2[3] + 2 * k3[3] + k4[3])
        self.north += w * (k1[4] + 2 * k2[4] + 2 * k3[4] + k4[4])
        self.east += w * (k1[5] + 2 * k2[5] + 2 * k3[5] + k4[5])


class NomotoShip(_Dynamic):
    """First-order Nomoto yaw, T r' + r = K (delta + delta_0), with K = K' U / L and T = T' L / U at the speed U
    through the water, and a surge lag U' = (U_c - U) / T_u, T_u = NOMOTO_SURGE_T L / U_service. The course
    is the heading (no drift angle). Each sub-step solves both lags exactly (delta, U_c and, for the yaw, U
    at the sub-step's mean held); the track follows the mid-step heading.
    """

    def reset(self, heading: float, speed: float) -> None:
        super().reset(heading, speed)
        self.u_c = float(speed)

    def command(self, speed: float) -> None:
        self.u_c = float(speed)

    def substep(self, h: float) -> None:
        L, u0 = self.length, self.u
        self.u = self.u_c + (u0 - self.u_c) * math.exp(-h * self.service_speed / (NOMOTO_SURGE_T * L))
        speed = 0.5 * (u0 + self.u)
        r0, psi0 = self.r, self.psi
        if speed > 0.0:
            t = NOMOTO_T * L / speed
            decay, steady = math.exp(-h / t), NOMOTO_K * speed / L * (self.delta + NOMOTO_RUDDER_BIAS)
            self.r = steady + (r0 - steady) * decay
            self.psi += steady * h + (r0 - steady) * t * (1.0 - decay)  # the integral of r over the sub-step
        else:
            self.psi += r0 * h
        mid = 0.5 * (psi0 + self.psi)
        self.north += speed * h * math.cos(mid)
        self.east += speed * h * math.sin(mid)
