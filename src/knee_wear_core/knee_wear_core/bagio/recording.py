"""What the shipped experiments' instruments write: values at their recorded resolution, poses by fixed arithmetic.

The bags must come out byte for byte the same on every machine, and the numerics that build them
do not: numpy picks SIMD kernels for sin, cos, arctan2 and arcsin at start-up (SVML on AVX-512),
OpenBLAS picks its matrix kernels per CPU (with or without FMA), LAPACK solves the spline through
them, and compiled loops may fuse a*b+c on aarch64. Each gives other last bits. Two ways out:

- A machine channel is what its logger writes: the controller's value rounded to the channel's
  resolution (RESOLUTION, docs/streams.md). Rounding takes any value that differs in its last bits
  to the same recorded number unless it lies within those bits of a rounding boundary;
  `rounding_margin` measures how far each value lies from one, and the tests require the margin.
- A pose is computed from recorded numbers (the DM table's angles, the recorded flexion) with
  Python floats alone: +, -, *, / and sqrt are correctly rounded by IEEE 754, CPython never fuses
  them, so the same inputs give the same bits anywhere. sin and cos are a Taylor polynomial of
  those operations for the same reason, so the quaternion is unit to rounding, not to a resolution.
"""
import math

import numpy as np

from ..errors import require

RESOLUTION = {'rad': 1e-6, 'm': 1e-7, 'N': 1e-3, 'N m': 1e-4}
"""Recorded resolution by SI unit. Angles: 1e-6 rad (0.2 arcsec; a 22-bit absolute encoder resolves
1.5e-6 rad). Translations: 0.1 um (a linear scale or digitised LVDT; also the 1e-4 mm of the DM
fluoroscopy table). Forces: 1 mN (a 24-bit conversion of a 5 kN load cell is 0.6 mN a count).
Torques: 0.1 mN m (the same conversion of a 50 N m cell)."""
_SCALE = {unit: round(1.0 / step) for unit, step in RESOLUTION.items()}
"""Counts per unit, exact integers, so that count / scale is the double nearest to the decimal."""


def quantise(values, unit: str) -> np.ndarray:
    """`values` as the logger records them: the nearest multiple of RESOLUTION[unit] (ties to even).

    Multiply, round to integer and divide are exact or correctly rounded in every SIMD kernel, so
    the result depends on the values only.
    """
    require(unit in _SCALE, f'no recorded resolution for unit {unit!r}; choose one of {", ".join(_SCALE)}')
    scale = float(_SCALE[unit])
    return np.rint(np.asarray(values, float) * scale) / scale


def rounding_margin(values, unit: str) -> np.ndarray:
    """Distance of each value from the nearest rounding boundary of quantise, in resolution steps (0..0.5).

    A value computed on another machine rounds to the same record whenever it differs from this
    one by less than margin * RESOLUTION[unit].
    """
    require(unit in _SCALE, f'no recorded resolution for unit {unit!r}; choose one of {", ".join(_SCALE)}')
    counts = np.asarray(values, float) * float(_SCALE[unit])
    return 0.5 - np.abs(counts - np.rint(counts))


# ---------------------------------------------------------------- poses by fixed arithmetic

_HALF_PI = 1.5707963267948966
_HALF_PI_TAIL = 6.123233995736766e-17
"""pi/2 - _HALF_PI, so that reducing by k * pi/2 (|k| <= 2, products exact) loses nothing."""
_LARGEST_ANGLE = 2.5 * _HALF_PI
_SIN_TERMS = [(-1.0) ** k / math.factorial(2 * k + 1) for k in range(10)]
_COS_TERMS = [(-1.0) ** k / math.factorial(2 * k) for k in range(10)]
"""Taylor coefficients to x^19 and x^18: below 1e-20 of the last term kept on |x| <= pi/4."""


def _series(terms, x2: float) -> float:
    total = 0.0
    for term in reversed(terms):
        total = total * x2 + term
    return total


def sin_cos(angle_rad: float) -> tuple[float, float]:
    """(sin, cos) of an angle within +-5 pi/4 by +, -, * alone: the same bits on any IEEE 754 machine.

    Within 2 ulp of libm's; libm itself may differ between machines (glibc picks FMA variants).
    """
    x = float(angle_rad)
    require(abs(x) <= _LARGEST_ANGLE, f'angle {x} rad is outside +-5 pi/4 (half-angles of rotations)')
    quadrant = int(round(x / _HALF_PI))
    r = (x - quadrant * _HALF_PI) - quadrant * _HALF_PI_TAIL
    r2 = r * r
    s, c = r * _series(_SIN_TERMS, r2), _series(_COS_TERMS, r2)
    return [(s, c), (c, -s), (-s, -c), (-c, s)][quadrant % 4]


def _product(a, b) -> tuple[float, float, float, float]:
    """Hamilton product of quaternions (x, y, z, w): the rotation a then b, as matrices multiply."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def quaternion_xyz(rx_rad: float, ry_rad: float, rz_rad: float) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w), w >= 0, of R = Rx(rx) Ry(ry) Rz(rz) (transforms.euler_xyz_matrix)."""
    halves = [sin_cos(0.5 * float(a)) for a in (rx_rad, ry_rad, rz_rad)]
    (sx, cx), (sy, cy), (sz, cz) = halves
    q = _product(_product((sx, 0.0, 0.0, cx), (0.0, sy, 0.0, cy)), (0.0, 0.0, sz, cz))
    return q if q[3] >= 0.0 else tuple(-v for v in q)


def rotate(quaternion, vector) -> tuple[float, float, float]:
    """The vector rotated by a unit quaternion (x, y, z, w): q v q*."""
    x, y, z, w = quaternion
    vx, vy, vz = (float(v) for v in vector)
    rotated = _product(_product(quaternion, (vx, vy, vz, 0.0)), (-x, -y, -z, w))
    return rotated[:3]
