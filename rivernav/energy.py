"""Costs of straight segments: plain length, and the vessel's propulsion energy through a current.

Both follow `rivernav.planning.base.SegmentCost`: vectorised segment costs, an admissible lower bound,
and the cost of a whole path.

The energy model (the paper gives none; this is standard naval architecture at teaching scale):

* Hull resistance at speed V through the water (ITTC-1978 form-factor method):
  R = 1/2 rho S V^2 (C_F (1 + k) + C_R), with C_F = 0.075 / (log10 Re - 2)^2 the ITTC-1957
  model-ship correlation line, Re = V L / nu, k the form factor and C_R a residual (wave-making)
  coefficient rising as Fn^4 with the Froude number Fn = V / sqrt(g L).
* Power from the engine P = R V / eta (eta the quasi-propulsive efficiency).
* On a segment the vessel keeps its speed V through the water and crabs into the current so that its
  ground track stays on the segment. With unit track t and current c, the ground speed g solves
  |g t - c| = V: g = c.t + sqrt(V^2 - |c x t|^2). Time = integral of ds / g along the segment
  (the current is sampled at most half a cell apart), energy = P(V) x time. Where the current across
  the track exceeds V, or g <= 0, the segment cannot be made: infinite energy.
* A heading change of theta radians at a waypoint costs the energy of running
  `turn_length_per_radian` metres in still water per radian (our choice, see `EnergyCost`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from rivernav.errors import RivernavError
from rivernav.maps import as_points
from rivernav.track_time import TrackTimer

GRAVITY = 9.80665  # m/s^2, standard gravity (CGPM 1901)

class LengthCost:
    """Euclidean length in metres; its own lower bound (straight lines are shortest)."""

    name = "length"
    unit = "m"

    def segment_costs(self, a, b, prev=None) -> np.ndarray:
        a, b = _pair(a, b)
        return np.hypot(*(b - a).T)

    def lower_bound(self, a, b) -> np.ndarray:
        return self.segment_costs(a, b)

    def path_cost(self, path) -> float:
        path = as_points(path, "path")
        return float(self.segment_costs(path[:-1], path[1:]).sum()) if len(path) > 1 else 0.0

    # ----- traits: planners read these instead of testing the type. A subclass that redefines
    # `segment_costs` or `lower_bound` loses them (its bound need no longer be the length, nor the cost).
    @property
    def lower_bound_per_metre(self) -> float | None:
        """1.0: the lower bound is the straight-line length."""
        return 1.0 if self._plain() else None

    @property
    def lower_bound_is_exact(self) -> bool:
        """The lower bound is the true cost of a segment (no turning is charged)."""
        return self._plain()

    def _plain(self) -> bool:
        cls = type(self)
        return cls.segment_costs is LengthCost.segment_costs and cls.lower_bound is LengthCost.lower_bound


@dataclass(frozen=True)
class VesselModel:
    """A small inland survey vessel (a 12 m displacement launch); resistance and power at a speed."""

    length: float = 12.0  # m, waterline length; our choice: a typical inland hydrographic survey launch
    beam: float = 4.0  # m; our choice, L/B = 3, beamy as such launches are
    draught: float = 1.0  # m; our choice, shallow enough for inland water
    block_coefficient: float = 0.45  # our choice: round-bilge small craft are about 0.4-0.5
    # m^2; None = Mumford's estimate S = 1.7 L T + displacement / T (Molland, Turnock & Hudson 2017,
    # Ship Resistance and Propulsion, sec. 10.1), 42.0 m^2 for the defaults.
    wetted_surface: float | None = None
    service_speed: float = 3.0  # m/s through the water (5.8 knots); our choice, a survey speed
    propulsive_efficiency: float = 0.5  # quasi-propulsive eta_D; our choice, small craft are ~0.45-0.6
    form_factor: float = 0.2  # k in (1 + k) C_F; our choice, small craft (1 + k) ~ 1.1-1.3 (ITTC-1978 method)
    # Residual coefficient C_R at `residual_froude`, growing as Fn^4 (our choice: the order of residuary
    # coefficients of beamy displacement hulls near Fn 0.3; Fn^4 for the steep rise of wave making
    # below hull speed, Fn ~ 0.4).
    residual_coefficient: float = 3.0e-3
    residual_froude: float = 0.3
    water_density: float = 999.1  # kg/m^3, fresh water at 15 C (ITTC 7.5-02-01-03, 2011)
    kinematic_viscosity: float = 1.1386e-6  # m^2/s, fresh water at 15 C (ITTC 7.5-02-01-03, 2011)

    def __post_init__(self):
        for name in ("length", "beam", "draught", "block_coefficient", "service_speed", "propulsive_efficiency",
                     "residual_froude", "water_density", "kinematic_viscosity"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise RivernavError(f"VesselModel.{name} must be a positive number, got {value}")
        if self.wetted_surface is not None and not (np.isfinite(self.wetted_surface) and self.wetted_surface > 0):
            raise RivernavError(f"VesselModel.wetted_surface must be a positive area in m^2, got {self.wetted_surface}")
        if not (self.form_factor >= 0 and self.residual_coefficient >= 0):
            raise RivernavError("VesselModel.form_factor and residual_coefficient must be >= 0")
        if self.propulsive_efficiency > 1 or self.block_coefficient > 1:
            raise RivernavError("VesselModel.propulsive_efficiency and block_coefficient must be at most 1")

    def in_sea_water(self) -> VesselModel:
        """The same vessel in sea water at 15 C (ITTC 7.5-02-01-03: 1026.0 kg/m^3, 1.1892e-6 m^2/s)."""
        return replace(self, water_density=1026.0, kinematic_viscosity=1.1892e-6)

    @property
    def displacement(self) -> float:
        """Displaced volume in m^3: C_B L B T."""
        return self.block_coefficient * self.length * self.beam * self.draught

    @property
    def surface(self) -> float:
        """Wetted surface in m^2 (given, or Mumford's estimate)."""
        if self.wetted_surface is not None:
            return self.wetted_surface
        return 1.7 * self.length * self.draught + self.displacement / self.draught

    def resistance_components(self, speed) -> dict[str, np.ndarray]:
        """Friction (ITTC-1957 line), form (k C_F) and residual resistance in newtons at each speed (m/s)."""
        v = _speeds(speed)
        # Below Re = 1e5 the ITTC line leaves its (turbulent) range and its log term heads to zero; hold
        # C_F there: the resistance at such crawling speeds (< 1 cm/s) is negligible anyway.
        reynolds = np.maximum(v * self.length / self.kinematic_viscosity, 1e5)
        c_f = 0.075 / (np.log10(reynolds) - 2.0) ** 2
        c_r = self.residual_coefficient * (self.froude(v) / self.residual_froude) ** 4
        dynamic = 0.5 * self.water_density * self.surface * v**2
        return {"friction": dynamic * c_f, "form": dynamic * c_f * self.form_factor, "residual": dynamic * c_r}

    def froude(self, speed) -> np.ndarray:
        return _speeds(speed) / np.sqrt(GRAVITY * self.length)

    def resistance(self, speed) -> np.ndarray:
        """Total calm-water resistance R_T in newtons at each speed through the water (m/s)."""
        return sum(self.resistance_components(speed).values())

    def power(self, speed) -> np.ndarray:
        """Power the engine delivers, R V / eta, in watts."""
        v = _speeds(speed)
        return self.resistance(v) * v / self.propulsive_efficiency

    def energy_per_metre(self, speed, along=0.0, across=0.0) -> np.ndarray:
        """J per metre of ground track at `speed` through the water, in a uniform current.

        `along` is the current component along the track (m/s, negative = against it), `across` the
        component across it; inf where the track cannot be held.
        """
        v = _speeds(speed)
        g = ground_speed(v, np.asarray(along, dtype=float), np.asarray(across, dtype=float))
        with np.errstate(divide="ignore"):
            return np.where(g > 0, self.power(v) / np.where(g > 0, g, 1.0), np.inf)


def ground_speed(speed, along, across) -> np.ndarray:
    """Speed over ground holding a track at `speed` through the water; 0 where it cannot be held.

    along/across: current components along and across the track (m/s). Solves |g t - c| = V for g.
    """
    slack = np.asarray(speed, dtype=float) ** 2 - np.asarray(across, dtype=float) ** 2
    g = along + np.sqrt(np.maximum(slack, 0.0))
    return np.where((slack >= 0) & (g > 0), g, 0.0)


def _finite(value, inf_ok: bool = False) -> float:
    """`value` as a float, or NaN (refused by the caller's range check with its own message) when it is not a
    real number or not finite."""
    real = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not real or np.isnan(value) or (np.isinf(value) and not inf_ok):
        return float("nan")
    return float(value)


class EnergyCost:
    """Propulsion energy in joules of straight segments through `flow` at `speed` m/s through the water.

    flow: a `rivernav.flow.FlowField`, or None for still water. speed: through the water, default the
    vessel's service speed. turn_length_per_radian: a heading change costs the energy of this many
    metres of straight running in still water per radian; default one boat length (our choice: a turn
    loses speed to rudder and drift-angle drag for about a boat length; the paper gives no value).
    sample_spacing: metres between current samples along a segment, default half a map cell.
    """

    name = "energy"
    unit = "J"
    lower_bound_is_exact = False  # trait: the bound assumes the fastest current everywhere and no turns

    def __init__(self, flow=None, vessel: VesselModel | None = None, speed: float | None = None,
                 turn_length_per_radian: float | None = None, sample_spacing: float | None = None):
        if flow is not None and not (hasattr(flow, "grid") and hasattr(flow, "max_speed")):
            raise RivernavError(f"flow must be a rivernav.flow.FlowField (e.g. FlowField.from_map(grid)) or None "
                                f"for still water, got {type(flow).__name__}")
        self.flow = flow
        self.vessel = vessel if vessel is not None else VesselModel()
        self.speed = _finite(self.vessel.service_speed if speed is None else speed)
        if not self.speed > 0:
            raise RivernavError(f"speed through the water must be a positive number of m/s, got {speed!r}")
        self.turn_length_per_radian = _finite(self.vessel.length if turn_length_per_radian is None
                                              else turn_length_per_radian)
        if not self.turn_length_per_radian >= 0:
            raise RivernavError(f"turn_length_per_radian must be >= 0 metres, got {turn_length_per_radian!r}")
        default_spacing = 0.5 * flow.grid.resolution if flow is not None else np.inf
        self.sample_spacing = _finite(default_spacing if sample_spacing is None else sample_spacing, inf_ok=True)
        if not self.sample_spacing > 0:
            raise RivernavError(f"sample_spacing must be a positive distance in metres, got {sample_spacing!r}")
        self.power = float(self.vessel.power(self.speed))  # W, constant: the speed through the water is fixed
        self.max_current = 0.0 if flow is None else float(flow.max_speed)
        # The along-track integral of the current, vectorised over all segments (the planners' hot path).
        self._timer = TrackTimer(flow, self.speed, self.sample_spacing) if self.max_current > 0 else None

    def __repr__(self) -> str:
        return f"EnergyCost(speed={self.speed:g} m/s, power={self.power / 1000:.2f} kW, flow={self.flow!r})"

    # ----- the protocol ----------------------------------------------------------------------
    def segment_costs(self, a, b, prev=None) -> np.ndarray:
        """Energy (J) of each segment a[i] -> b[i], plus the turn at a[i] when prev[i] is given."""
        a, b = _pair(a, b)
        with np.errstate(invalid="ignore"):
            energy = self.power * self.segment_time(a, b)
        if prev is not None:
            energy = energy + self.turn_energy(prev, a, b)
        return energy

    def segment_costs_both(self, a, b) -> tuple[np.ndarray, np.ndarray]:
        """(segment_costs(a, b), segment_costs(b, a)) without turning, from one pass of current samples.

        An optional fast path beside the protocol (planners that cost both directions of many segments use
        it when a cost offers it); equal to the two calls up to rounding.
        """
        a, b = _pair(a, b)
        if self._timer is None:
            energy = self.power * self.segment_time(a, b)
            return energy, energy.copy()
        with np.errstate(invalid="ignore"):
            forward, backward = self._timer.times_both(a, b)
        return self.power * forward, self.power * backward

    @property
    def lower_bound_per_metre(self) -> float:
        """J per metre of straight line: P(V) / (V + max current). No track is faster over the ground."""
        return self.power / (self.speed + self.max_current)

    def lower_bound(self, a, b) -> np.ndarray:
        """P(V) |b - a| / (V + max current): no path is faster over the ground, so none costs less."""
        a, b = _pair(a, b)
        return self.lower_bound_per_metre * np.hypot(*(b - a).T)

    def path_cost(self, path) -> float:
        path = as_points(path, "path")
        if len(path) < 2:
            return 0.0
        prev = np.vstack((np.full((1, 2), np.nan), path[:-2]))
        return float(self.segment_costs(path[:-1], path[1:], prev).sum())

    # ----- the pieces ------------------------------------------------------------------------
    def segment_time(self, a, b) -> np.ndarray:
        """Seconds to run each segment holding the track (inf where the current forbids it)."""
        a, b = _pair(a, b)
        length = np.hypot(*(b - a).T)
        if self._timer is None:
            return length / self.speed
        return self._timer.times(a, b)  # midpoint rule, samples <= `sample_spacing` apart

    def turn_energy(self, prev, a, b) -> np.ndarray:
        """Energy of the heading change at a[i] between prev[i] -> a[i] and a[i] -> b[i] (0 for NaN prev)."""
        a, b = _pair(a, b)
        prev = np.asarray(prev, dtype=float)
        if prev.shape != a.shape:
            raise RivernavError(f"prev must have the shape of a {a.shape} (NaN rows for none), got {prev.shape}")
        d_in, d_out = a - prev, b - a
        cross = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
        dot = np.einsum("ij,ij->i", d_in, d_out)
        angle = np.nan_to_num(np.abs(np.arctan2(cross, dot)), nan=0.0)  # 0 where prev is NaN
        return self.power * self.turn_length_per_radian / self.speed * angle

    def energy_per_metre(self, points, headings) -> np.ndarray:
        """J per metre of ground track when heading `headings` (radians CCW from east) at each point."""
        pts = as_points(points)
        hd = np.broadcast_to(np.asarray(headings, dtype=float), (len(pts),))
        t = np.column_stack((np.cos(hd), np.sin(hd)))
        c = np.zeros_like(pts) if self.flow is None else self.flow.velocity(pts)
        along = np.einsum("ij,ij->i", c, t)
        across = c[:, 0] * t[:, 1] - c[:, 1] * t[:, 0]
        return self.vessel.energy_per_metre(self.speed, along, across)


def _speeds(speed) -> np.ndarray:
    v = np.asarray(speed, dtype=float)
    if not np.isfinite(v).all() or (v < 0).any():
        raise RivernavError(f"speeds must be finite and >= 0 m/s (through the water), got {speed}")
    return v


def _pair(a, b) -> tuple[np.ndarray, np.ndarray]:
    a, b = as_points(a, "a"), as_points(b, "b")
    if a.shape != b.shape:
        raise RivernavError(f"a and b must hold the same number of points, got {a.shape} and {b.shape}")
    return a, b


_ENERGY_COSTS: dict = {}  # id(flow) -> (flow, its EnergyCost): a plan and its replans price through one


def shared_energy_cost(flow) -> EnergyCost:
    """`EnergyCost(flow)`, made once per current field (`flow_for` keeps one per map and current): its track timer
    pads the map's current grids, a few ms that every replan would pay again. The cost holds no state of a plan
    (its memo keeps exact segment times), so sharing it changes no price."""
    known = _ENERGY_COSTS.get(id(flow))
    if known is None or known[0] is not flow:
        if len(_ENERGY_COSTS) >= 16:
            _ENERGY_COSTS.clear()
        known = _ENERGY_COSTS[id(flow)] = (flow, EnergyCost(flow))
    return known[1]
