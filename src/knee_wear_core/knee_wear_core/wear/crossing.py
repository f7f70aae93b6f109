"""Crossing motion per element (seed 004 Eqns 3.10-3.15) and the cross-shear ratio.

UHMWPE wears far more under multidirectional than under unidirectional sliding, so the slip
history of each element is summarised by:
- tribological intensity P * d, d = v dt the slip vector (Eqn 3.10), summed over the cycle;
- its dominant orientation theta_bar (Eqn 3.11), an angle in [0, pi) from the element's
  medial-lateral axis: a slip and its reverse have the same orientation;
- the normalised crossing intensity s* (Eqn 3.15): 0 for reciprocating, 1 for circular motion.
  The denominator s_o is the spread of the same total intensity spread evenly over the angles
  (Eqns 3.13-3.14): n equal intensities at theta_k = (k - 1/2) pi / n, for which
  sum (pi/2 - theta_k)^2 = pi^2 (n^2 - 1) / (12 n). Reading Eqn 3.15 literally, with the
  element's own angles in the denominator, would give s* = 1 for every symmetric diamond, which
  contradicts the seed's Figure 3-8; n counts the frames with non-zero intensity (the seed's
  "instances of contact").
- The seed measures angles linearly from the ML axis, which puts a discontinuity at ML-directed
  slip. Here the angles are first measured from the element's principal orientation (the
  doubled-angle mean) set at pi/2, the seed's own layout for AP-dominant knee motion, so that
  s* does not depend on how the element's axes are drawn. theta_bar is reported back in the
  ML/AP frame of the element.
- cross-shear ratio CS (Kang et al. 2008): frictional work across the principal molecular
  orientation over the total, W_perp / (W_par + W_perp); the orientation is taken as the
  principal axis above (the direction of maximum sum of w cos^2). 0 for reciprocating motion,
  0.5 for circular motion.
"""
from dataclasses import dataclass

import numpy as np

from ..errors import require


@dataclass
class Crossing:
    """Per-element crossing-motion measures over one cycle."""

    tribological_intensity_mpa_mm: np.ndarray   # (n,) sum_i P_i |d_i|
    dominant_direction_rad: np.ndarray          # (n,) theta_bar in [0, pi) from ML; NaN where no slip
    s_star: np.ndarray                          # (n,) normalised crossing intensity
    cross_shear: np.ndarray                     # (n,) CS in [0, 0.5]
    sliding_frames: np.ndarray                  # (n,) frames with P |d| > 0


def tangent_basis(normals: np.ndarray, medial_direction=None) -> tuple[np.ndarray, np.ndarray]:
    """(ML axis, AP axis) per element: the medial direction projected on the tangent plane."""
    normals = np.asarray(normals, float)
    reference = np.array([0.0, 0.0, -1.0]) if medial_direction is None else np.asarray(medial_direction, float)
    ml = reference - (normals @ reference)[:, None] * normals
    length = np.linalg.norm(ml, axis=1)
    flat = length < 1e-9  # the medial direction is along the normal: any tangent will do
    if np.any(flat):
        helper = np.eye(3)[np.argmin(np.abs(normals[flat]), axis=1)]
        ml[flat] = np.cross(normals[flat], helper)
        length[flat] = np.linalg.norm(ml[flat], axis=1)
    ml /= length[:, None]
    return ml, np.cross(normals, ml)


def crossing(pressure_mpa, velocity_mm_s, durations_s, normals, medial_direction=None) -> Crossing:
    """Eqns 3.10-3.15 and CS for every element, vectorised over frames and elements."""
    ml, ap = tangent_basis(normals, medial_direction)
    slip = np.asarray(velocity_mm_s, float) * np.asarray(durations_s, float)[:, None, None]
    x, y = np.einsum('fni,ni->fn', slip, ml), np.einsum('fni,ni->fn', slip, ap)
    weight = np.asarray(pressure_mpa, float) * np.hypot(x, y)
    theta = np.mod(np.arctan2(y, x), np.pi)
    total = weight.sum(axis=0)
    principal = 0.5 * np.arctan2((weight * np.sin(2 * theta)).sum(0), (weight * np.cos(2 * theta)).sum(0))
    relative = np.mod(theta - principal + np.pi / 2, np.pi)      # principal orientation at pi/2
    mean_relative = (weight * relative).sum(axis=0) / np.where(total > 0, total, 1.0)  # Eqn 3.11
    count = (weight > 0).sum(axis=0)
    s_star = _normalised_spread(weight, relative, mean_relative, total, count)
    dominant = np.where(total > 0, np.mod(mean_relative + principal - np.pi / 2, np.pi), np.nan)
    return Crossing(total, dominant, s_star, _cross_shear(weight, relative), count)


def _normalised_spread(weight, relative, mean_relative, total, count) -> np.ndarray:
    """Eqn 3.15 with the vari-directional reference of Eqns 3.13-3.14."""
    spread = np.sqrt(((weight * (mean_relative - relative)) ** 2).sum(axis=0))
    n = np.maximum(count, 1).astype(float)
    reference = (total / n) * np.pi * np.sqrt((n * n - 1) / (12 * n))
    return np.divide(spread, reference, out=np.zeros_like(spread), where=(count > 1) & (reference > 0))


def _cross_shear(weight, relative) -> np.ndarray:
    """W_perp / (W_par + W_perp) about the principal orientation (at pi/2 in relative angles)."""
    along = (weight * np.abs(np.sin(relative))).sum(axis=0)
    across = (weight * np.abs(np.cos(relative))).sum(axis=0)
    work = along + across
    return np.divide(across, work, out=np.zeros_like(work), where=work > 0)


def wang_factor(crossing_angle_rad) -> np.ndarray:
    """Wang's dependence of k on the included crossing angle 2a: 1 - sin(2a) / (2a)."""
    angle = np.asarray(crossing_angle_rad, float)
    return 1.0 - np.sinc(angle / np.pi)


@dataclass(frozen=True)
class CrossShearWearLaw:
    """k = k_surface * (base + gain CS^cs_exponent) * (p / pressure_ref_mpa)^pressure_exponent.

    The defaults reproduce a constant k. Published CS- and pressure-dependent wear factors
    (e.g. Kang et al. 2008; Abdelgaied et al. 2011) are fits of this shape; their coefficients
    are parameters here, not built in, because they depend on the UHMWPE grade and counterface.
    """

    base: float = 1.0
    gain: float = 0.0
    cs_exponent: float = 1.0
    pressure_ref_mpa: float = 1.0
    pressure_exponent: float = 0.0

    def __post_init__(self):
        require(self.base >= 0 and self.gain >= 0 and self.base + self.gain > 0,
                f'cross-shear law: base and gain must be >= 0 and not both 0, got {self.base}, {self.gain}')
        require(self.cs_exponent > 0, f'cross-shear law: cs_exponent must be > 0, got {self.cs_exponent}')
        require(self.pressure_ref_mpa > 0,
                f'cross-shear law: pressure_ref_mpa must be > 0, got {self.pressure_ref_mpa}')
        require(self.pressure_exponent > -1,
                f'cross-shear law: pressure_exponent must be > -1 (wear must vanish with pressure), '
                f'got {self.pressure_exponent}')

    def wear_factor(self, k_surface: float, cross_shear, pressure_mpa) -> np.ndarray:
        """k per frame and element (F, n); at p = 0 the pressure term is taken as 1 (no wear anyway)."""
        p = np.asarray(pressure_mpa, float)
        shear = self.base + self.gain * np.asarray(cross_shear, float) ** self.cs_exponent
        ratio = np.where(p > 0, p, self.pressure_ref_mpa) / self.pressure_ref_mpa
        return k_surface * shear[None, :] * ratio ** self.pressure_exponent
