"""Elastic-foundation pressure laws (DOMAIN.md section 2; seed 004 Eqn 3.1, seed 000 Eq. 1).

Worn depth delta is removed from the surface: the spring sees (d - delta) over a layer of
(h - delta). The nonlinear law (Blankevoort 1991) p = -K0 ln(1 - d/h) stiffens as the layer is
used up; where d - delta reaches the layer it is held at SATURATION of it and the element is
counted as saturated, so a pose error can never produce an infinite pressure silently.
"""
from dataclasses import dataclass

import numpy as np

from ..errors import require

LAWS = ('linear', 'nonlinear')
SATURATION = 0.999


@dataclass(frozen=True)
class Material:
    modulus_mpa: float
    poisson: float

    def __post_init__(self):
        require(np.isfinite(self.modulus_mpa) and self.modulus_mpa > 0,
                f'Young modulus must be > 0 MPa, got {self.modulus_mpa}')
        require(np.isfinite(self.poisson) and -1 < self.poisson < 0.5,
                f'Poisson ratio must lie in (-1, 0.5), got {self.poisson}')

    @property
    def foundation_modulus_mpa(self) -> float:
        """K0 = (1 - v) E / ((1 + v)(1 - 2 v)), the confined-compression modulus."""
        v = self.poisson
        return (1 - v) * self.modulus_mpa / ((1 + v) * (1 - 2 * v))


def strain(interpenetration_mm, thickness_mm, damage_mm):
    """Compressive strain of the remaining layer, zero where the worn surfaces do not touch."""
    return np.maximum(interpenetration_mm - damage_mm, 0.0) / (thickness_mm - damage_mm)


def pressure_mpa(law: str, material: Material, interpenetration_mm, thickness_mm, damage_mm):
    """Pressure and its derivative with respect to interpenetration (MPa, MPa/mm)."""
    k0 = material.foundation_modulus_mpa
    remaining = thickness_mm - damage_mm
    e = strain(np.where(np.isfinite(interpenetration_mm), interpenetration_mm, -1.0), thickness_mm, damage_mm)
    touching = e > 0
    if law == 'linear':
        return k0 * e, np.where(touching, k0 / remaining, 0.0)
    if law == 'nonlinear':
        e = np.minimum(e, SATURATION)
        return -k0 * np.log1p(-e), np.where(touching, k0 / (remaining * (1 - e)), 0.0)
    raise ValueError(f'pressure law must be one of {", ".join(LAWS)}, got {law!r}')


def saturated(law: str, interpenetration_mm, thickness_mm, damage_mm) -> np.ndarray:
    e = strain(interpenetration_mm, thickness_mm, damage_mm)
    return e >= (SATURATION if law == 'nonlinear' else 1.0)


def prescribed_pressure_mpa(law: str, material: Material, interpenetration_mm, thickness_mm,
                            damage_mm) -> tuple[np.ndarray, int]:
    """(pressure_mpa's pressure, the count of saturated() elements) of finite interpenetrations, from
    one strain: a prescribed pose needs no derivative, and the two took four passes each over a
    natural knee's hits at every frame. The same numbers as those two, bit for bit."""
    k0 = material.foundation_modulus_mpa
    e = strain(interpenetration_mm, thickness_mm, damage_mm)
    if law == 'linear':
        return k0 * e, int(np.count_nonzero(e >= 1.0))
    if law == 'nonlinear':
        return -k0 * np.log1p(-np.minimum(e, SATURATION)), int(np.count_nonzero(e >= SATURATION))
    raise ValueError(f'pressure law must be one of {", ".join(LAWS)}, got {law!r}')
