"""How the N cycles of a progressive simulation are split into S steps.

equal: S steps of N/S cycles (seed 000). Right for Archard wear, which is linear in cycles.

log: a small first step of first_step_cycles cycles (at most N/S), then S - 1 steps equal in
log10(cycles) up to N. Creep (seed 004 Eqn 3.4) is linear in the log of the loaded time, so equal steps put
most of it in the first one: with 10 equal steps, c(N/10) / c(N) is about 3/4 of the 1 Mc creep
of the DM insert, all of it computed on the unworn geometry's peak pressures, which the creep
itself then relieves. Steps equal in log-cycles give every step an equal share of the creep
coefficient's rise instead, so each step is computed on pressures its predecessors have relieved.
The first step is kept small (default 100 cycles, about a minute of loading of an element of the
DM insert, where the coefficient is still near its zero at 0.43 min) because it is the step whose
pressures are those of the unworn surface. It is a number of cycles, not a share of N, because
the creep law's clock is absolute: the loaded minutes, not the fraction of the test.
"""
import numpy as np

from ..errors import require

SCHEDULES = ('equal', 'log')
DEFAULT_SCHEDULE = 'log'
DEFAULT_FIRST_STEP_CYCLES = 100.0


def check_schedule(schedule: str, first_step_cycles: float) -> None:
    """Refuse an unknown schedule or a first step that is not a positive number of cycles."""
    require(schedule in SCHEDULES, f'parameter step_schedule: {schedule!r} is not one of {list(SCHEDULES)}')
    require(np.isfinite(first_step_cycles) and first_step_cycles > 0,
            f'parameter first_step_cycles: must be finite and > 0, got {first_step_cycles!r}')


def step_cycles(total: float, steps: int, schedule: str = DEFAULT_SCHEDULE,
                first_step_cycles: float = DEFAULT_FIRST_STEP_CYCLES) -> np.ndarray:
    """The cycles of each of the `steps` steps; they add up to `total` (the last step absorbs rounding)."""
    check_schedule(schedule, first_step_cycles)
    require(int(steps) == steps and steps >= 1, f'parameter steps: must be an integer >= 1, got {steps}')
    require(np.isfinite(total) and total > 0, f'number of cycles N must be > 0, got {total}')
    steps = int(steps)
    if schedule == 'equal' or steps == 1:
        return np.full(steps, total / steps)
    first = min(first_step_cycles, total / steps)
    ends = first * (total / first) ** np.linspace(0.0, 1.0, steps)   # first ... N, equal in log
    ends[-1] = total
    return np.diff(ends, prepend=0.0)


def cycles_of_step(total: float, steps: int, step: int, schedule: str = DEFAULT_SCHEDULE,
                   first_step_cycles: float = DEFAULT_FIRST_STEP_CYCLES) -> float:
    """Cycles of step `step` (0-based: the step about to be taken from a state at `step` steps)."""
    require(0 <= step < steps, f'step {step + 1} is beyond the {steps} steps of the schedule')
    return float(step_cycles(total, steps, schedule, first_step_cycles)[step])
