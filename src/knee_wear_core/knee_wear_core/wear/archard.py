"""Archard wear per element over one cycle (seed 000 Eq. 3; seed 004 Eqn 3.3).

    depth = k * sum_i p_i |v_i| dt_i

The field's units mix millimetres and metres: k in mm^3/(N m), p in MPa = N/mm^2, and the
sliding distance |v| dt in metres, which gives a depth in mm. Velocities inside the core are in
mm/s, so the distance is divided by 1000 here, once.
"""
import numpy as np

from ..errors import InputError, require

MM_PER_M = 1000.0


def check_wear_factor(wear_factor, name: str) -> None:
    """k must be finite and >= 0 (a negative k would grow material)."""
    k = np.asarray(wear_factor, float)
    bad = ~np.isfinite(k) | (k < 0)
    if np.any(bad):
        raise InputError(f'surface {name}: wear factor k must be finite and >= 0 mm^3/(N m), '
                         f'got {float(k[bad].ravel()[0])!r}')


def check_pressures(pressure_mpa, name: str) -> np.ndarray:
    """Pressures (F, n) must be finite and >= 0: no frame or element is silently dropped."""
    p = np.asarray(pressure_mpa, float)
    require(p.ndim == 2, f'surface {name}: pressures must be (frames, elements), got shape {p.shape}')
    bad = ~np.isfinite(p) | (p < 0)
    if np.any(bad):
        frame, element = (int(i[0]) for i in np.nonzero(bad))
        value = float(p[frame, element])
        raise InputError(f'surface {name}: pressure at frame {frame}, element {element} is {value!r} MPa; '
                         f'pressures must be finite and >= 0 ({int(bad.sum())} bad values)')
    return p


def sliding_distance_m(speed_mm_s: np.ndarray, durations_s: np.ndarray) -> np.ndarray:
    """|v| dt per frame and element, in metres (F, n)."""
    return speed_mm_s * durations_s[:, None] / MM_PER_M


def archard_depth_mm(pressure_mpa: np.ndarray, speed_mm_s: np.ndarray, durations_s: np.ndarray,
                     wear_factor) -> np.ndarray:
    """Wear depth per element (mm) over one cycle.

    wear_factor: one k for the surface, or one per frame and element (F, n) from a cross-shear
    and pressure dependent law.
    """
    return np.sum(wear_factor * pressure_mpa * sliding_distance_m(speed_mm_s, durations_s), axis=0)
