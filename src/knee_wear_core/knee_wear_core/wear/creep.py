"""Compressive creep of UHMWPE (Lee & Pienkowski 1998, as seed 004 Eqn 3.4 uses it).

    d_creep = [3.491e-3 + 7.996e-4 (log10(N sum dt_c) - 4)] * p_mean * h

with time in minutes, pressure in MPa and h the initial insert thickness. The sums run over the
frames in which the element is loaded (p > 0). Seed 004 prints p_mean = sum(p_c) / sum(dt_c),
which is a pressure rate, not a pressure; the model is creep strain proportional to stress with
a log-time coefficient fitted around 10^4 minutes, so it needs the TIME-AVERAGED contact
pressure p_mean = sum(p_c dt_c) / sum(dt_c). That is what is implemented here.

The bracket turns negative for less than 10^(4 - 3.491/0.7996) = 0.43 minutes of total loading,
outside the range the law was fitted on; creep strain cannot be negative, so the coefficient is
floored at zero there (a physical bound of the law, not an input clip).

In a progressive simulation the pressures change from step to step. The creep is then
accumulated as increments h p_mean(step) [c(T_after) - c(T_before)], T the element's total
loaded time; for unchanging pressures this telescopes to Eqn 3.4 exactly.
"""
import numpy as np

from ..errors import require

CONSTANT = 3.491e-3
LOG_SLOPE = 7.996e-4
REFERENCE_LOG_MIN = 4.0
SECONDS_PER_MINUTE = 60.0


def creep_coefficient(loaded_time_min) -> np.ndarray:
    """The bracket of Eqn 3.4 (creep strain per MPa) after a total loaded time, in minutes."""
    t = np.asarray(loaded_time_min, float)
    require(bool(np.all(np.isfinite(t) & (t >= 0))), 'loaded time must be finite and >= 0 minutes')
    with np.errstate(divide='ignore'):
        value = CONSTANT + LOG_SLOPE * (np.log10(t) - REFERENCE_LOG_MIN)
    return np.where(t > 0, np.maximum(value, 0.0), 0.0)


def mean_pressure_mpa(pressure_time_mpa_min, loaded_time_min) -> np.ndarray:
    """Time-averaged pressure while loaded, sum(p dt) / sum(dt); 0 where never loaded."""
    p_dt = np.asarray(pressure_time_mpa_min, float)
    t = np.asarray(loaded_time_min, float)
    return np.divide(p_dt, t, out=np.zeros_like(p_dt), where=t > 0)


def creep_depth_mm(cycles: float, pressure_time_mpa_min, loaded_time_min, thickness_mm) -> np.ndarray:
    """Eqn 3.4 for N cycles of one cycle's sum(p dt) and sum(dt) (MPa min, min) per element."""
    total = cycles * np.asarray(loaded_time_min, float)
    return creep_coefficient(total) * mean_pressure_mpa(pressure_time_mpa_min, loaded_time_min) * thickness_mm


def creep_increment_mm(loaded_before_min, loaded_after_min, mean_pressure, thickness_mm) -> np.ndarray:
    """Creep added while the total loaded time grows from before to after at mean_pressure."""
    gain = creep_coefficient(loaded_after_min) - creep_coefficient(loaded_before_min)
    return gain * mean_pressure * thickness_mm
