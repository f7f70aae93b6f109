"""Frictional heating of the bearing surface (seed 004 Eqns 3.5-3.9), steady state.

- Energy dissipated Q = mu int F |V| dt (Eqn 3.5), partitioned between the two bodies as two
  stationary half-spaces (Eqn 3.6, Pe < 10): the bearing receives Q / (1 + k_f / k_t). The
  stationary partition is the seed's choice for its whole analysis: it sends more heat into
  the polyethylene and so bounds the temperature from above.
- Heat flux per element, averaged over the cycle (Eqn 3.7): q_i = mu / (T (1 + k_f/k_t))
  int P |V| dt. With P in MPa and |V| in mm/s, P |V| is 1e3 W/m^2.
- Temperature rise (Eqn 3.8): theta_I = 1.12 q_I a_I / k_t + sum_{i != I} q_i A_i / (2 pi k_t r_Ii),
  the centre rise of a square element of half width a_I = sqrt(A_I)/2 under uniform flux plus
  every other element as a point source on a half-space.
- Elements with no frictional flux over the cycle are bathed in synovial fluid and cool by
  convection, q_i = -h theta_i (Eqn 3.9).
- theta and the cooling flux depend on each other: fixed-point iteration under the seed's two
  constraints: (1) the convective cooling power cannot exceed the frictional heat; (2) no
  surface temperature below ambient.
Everything is linear and the constraints homogeneous, so theta scales exactly with mu and with
the cycle frequency (sliding distance per cycle is fixed; T = 1 / f).
"""
from dataclasses import dataclass

import numpy as np

from ..errors import require

PRESSURE_SPEED_TO_W_M2 = 1e3   # MPa * mm/s = 1e6 Pa * 1e-3 m/s
MM2_TO_M2 = 1e-6
MM_TO_M = 1e-3
DENSE_LIMIT = 4000             # elements: above this the kernel is applied block by block


@dataclass(frozen=True)
class HeatCondition:
    """Seed 004 Table 4-3 'standard condition' by default (CoCr on UHMWPE, 1 Hz, mu 0.06)."""

    friction: float = 0.06
    conductivity_bearing_w_mk: float = 0.4     # k_t, the element's (tibial) component
    conductivity_counter_w_mk: float = 13.0    # k_f, the opposing (femoral) component
    convection_w_m2k: float = 30.0
    cycle_time_s: float | None = 1.0           # None: the recorded cycle's own duration

    def __post_init__(self):
        for name in ('friction', 'conductivity_bearing_w_mk', 'conductivity_counter_w_mk'):
            value = getattr(self, name)
            require(np.isfinite(value) and value > 0, f'heat: {name} must be > 0, got {value}')
        require(np.isfinite(self.convection_w_m2k) and self.convection_w_m2k >= 0,
                f'heat: convection_w_m2k must be >= 0, got {self.convection_w_m2k}')
        if self.cycle_time_s is not None:
            require(np.isfinite(self.cycle_time_s) and self.cycle_time_s > 0,
                    f'heat: cycle_time_s must be > 0, got {self.cycle_time_s}')

    @property
    def bearing_share(self) -> float:
        """Stationary partition (Eqn 3.6, Pe < 10): fraction of the heat entering the bearing."""
        return 1.0 / (1.0 + self.conductivity_counter_w_mk / self.conductivity_bearing_w_mk)


STANDARD_CONDITION = HeatCondition()


@dataclass
class HeatResult:
    heat_flux_w_m2: np.ndarray          # (n,) frictional flux into the bearing (Eqn 3.7)
    temperature_rise_k: np.ndarray      # (n,) steady rise above ambient (Eqn 3.8)
    cooling_flux_w_m2: np.ndarray       # (n,) convective flux, <= 0, on elements out of contact
    iterations: int
    converged: bool

    @property
    def max_rise_k(self) -> float:
        return float(self.temperature_rise_k.max(initial=0.0))


def heat_flux_w_m2(pressure_mpa, speed_mm_s, durations_s, cycle_time_s: float,
                   condition: HeatCondition = STANDARD_CONDITION) -> np.ndarray:
    """Eqn 3.7 per element; the recorded cycle is stretched to last cycle_time_s."""
    work = (np.asarray(pressure_mpa) * np.asarray(speed_mm_s) * np.asarray(durations_s)[:, None]).sum(axis=0)
    # work = int P |V| dt is invariant under stretching time: sliding distance is fixed.
    return condition.friction * condition.bearing_share * PRESSURE_SPEED_TO_W_M2 * work / cycle_time_s


class _Kernel:
    """Eqn 3.8 as a linear operator theta = G q (K per W/m^2), dense or applied in blocks."""

    def __init__(self, centres_mm, areas_mm2, conductivity_w_mk, block: int = 1024):
        self.centres = np.asarray(centres_mm, float) * MM_TO_M
        self.areas = np.asarray(areas_mm2, float) * MM2_TO_M2
        self.k = conductivity_w_mk
        self.self_term = 1.12 * (np.sqrt(self.areas) / 2) / self.k
        self.block = block
        self.dense = self._rows(0, len(self.areas)) if len(self.areas) <= DENSE_LIMIT else None

    def _rows(self, start, stop) -> np.ndarray:
        r = np.linalg.norm(self.centres[start:stop, None, :] - self.centres[None, :, :], axis=-1)
        rows = np.arange(start, stop)
        r[rows - start, rows] = np.inf
        g = self.areas[None, :] / (2 * np.pi * self.k * np.where(r > 0, r, np.inf))
        g[rows - start, rows] = self.self_term[start:stop]
        return g

    def __call__(self, q: np.ndarray) -> np.ndarray:
        if self.dense is not None:
            return self.dense @ q
        out = np.empty(len(q))
        for start in range(0, len(q), self.block):
            stop = min(start + self.block, len(q))
            out[start:stop] = self._rows(start, stop) @ q
        return out


def temperature_rise(heat_flux, centres_mm, areas_mm2, condition: HeatCondition = STANDARD_CONDITION,
                     rtol: float = 1e-10, max_iterations: int = 5000) -> HeatResult:
    """Steady surface temperature rise under frictional heating and convective cooling.

    Fixed-point iteration theta <- G (q_friction + q_cooling(theta)) under the two constraints,
    relaxed by w = 1 / (1 + rho), rho = h max_I sum_{cooling i} G_Ii (a Gershgorin bound of the
    cooling feedback): plain iteration (w = 1) diverges once h G exceeds 1 (strong convection,
    large elements), and w -> 1 when the feedback is weak. Iterates until no temperature changes
    by more than rtol times the hottest rise; the tolerance is relative so that the linearity in
    mu and frequency holds to it.
    """
    q_friction = np.asarray(heat_flux, float)
    require(bool(np.all(np.isfinite(q_friction) & (q_friction >= 0))), 'heat: fluxes must be finite and >= 0')
    kernel = _Kernel(centres_mm, areas_mm2, condition.conductivity_bearing_w_mk)
    cooling = q_friction <= 0
    h, areas = condition.convection_w_m2k, kernel.areas
    relaxation = 1.0 / (1.0 + h * float(np.max(kernel(cooling.astype(float)), initial=0.0)))
    heat_power = float(q_friction @ areas)
    theta = kernel(q_friction)
    for iteration in range(1, max_iterations + 1):
        q_cool = _cooling(theta, cooling, h, areas, heat_power)
        updated = np.maximum(kernel(q_friction + q_cool), 0.0)            # constraint 2
        updated = (1.0 - relaxation) * theta + relaxation * updated
        change = float(np.max(np.abs(updated - theta), initial=0.0))
        theta = updated
        if change <= rtol * float(np.max(theta, initial=0.0)):
            return HeatResult(q_friction, theta, _cooling(theta, cooling, h, areas, heat_power), iteration, True)
    return HeatResult(q_friction, theta, _cooling(theta, cooling, h, areas, heat_power), max_iterations, False)


def _cooling(theta, cooling, h, areas, heat_power) -> np.ndarray:
    """Eqn 3.9 on the elements out of contact, scaled down to at most the frictional heat (constraint 1)."""
    q_cool = np.where(cooling, -h * theta, 0.0)
    cool_power = float(-q_cool @ areas)
    return q_cool * (heat_power / cool_power) if cool_power > heat_power else q_cool
