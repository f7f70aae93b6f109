"""Whether a simulation's figures have converged: repeat it refined, and estimate the limit.

A progressive simulation discretises time into S steps and the surface into elements; both
errors shrink as they are refined. converge() runs the same simulation at S, 2S, 4S ... steps
(refine='steps'), or at G, 2G, 4G grid elements per compartment and side (refine='grid'), or
both together, until every figure of the summary changes by less than `tolerance` (relative)
from one level to the next, at least three levels (the observed order needs them) and at most
max_levels. Per figure it records the sequence, the observed order of convergence

    p = log2(|f_1 - f_2| / |f_2 - f_4|)        (the last three levels, refinement ratio 2)

and Richardson's estimate of the limit f_4 + (f_4 - f_2) / (2^p - 1). p <= 0 or a non-monotone
sequence leaves no estimate (Richardson's assumption of a leading error term does not hold);
that figure is then judged by its last change alone.

The run itself is the caller's: run_level(config) -> summary.json's dict, so the same logic drives `knee-sim simulate` (the engines) and `knee-sim run` (the ROS graph).
"""
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import require

REFINEMENTS = ('steps', 'grid', 'both')
DEFAULT_TOLERANCE = 0.02
DEFAULT_MAX_LEVELS = 4
MIN_LEVELS = 3
MAX_GRID = 400
SUMMARY_KEYS = ('max_wear_depth_mm', 'max_creep_mm', 'max_damage_mm', 'damaged_area_mm2', 'wear_volume_mm3')
ZERO = 1e-12   # figures this small on both levels (e.g. the creep of cartilage) count as equal


@dataclass(frozen=True)
class ConvergenceSettings:
    refine: str = 'steps'
    tolerance: float = DEFAULT_TOLERANCE
    max_levels: int = DEFAULT_MAX_LEVELS

    def __post_init__(self):
        require(self.refine in REFINEMENTS, f'converge refine: {self.refine!r} is not one of {list(REFINEMENTS)}')
        require(np.isfinite(self.tolerance) and 0 < self.tolerance < 1,
                f'converge tolerance: must lie strictly between 0 and 1, got {self.tolerance!r}')
        require(int(self.max_levels) == self.max_levels and self.max_levels >= MIN_LEVELS,
                f'converge max levels: must be an integer >= {MIN_LEVELS}, got {self.max_levels!r}')


def level_config(config, settings: ConvergenceSettings, level: int):
    """The config refined `level` times (ratio 2 each): more steps, a finer grid, or both."""
    scale = 2 ** level
    changes = {}
    if settings.refine in ('steps', 'both'):
        require(config.mode == 'progressive', 'converge: refining steps needs mode progressive')
        changes['steps'] = int(config.steps) * scale
    if settings.refine in ('grid', 'both'):
        grid = int(config.grid_per_compartment) * scale
        require(grid <= MAX_GRID, f'converge: level {level} needs grid_per_compartment {grid} > {MAX_GRID}; '
                                  'start from a coarser grid or allow fewer levels')
        changes['grid_per_compartment'] = grid
    return replace(config, **changes)


def check_levels(config, settings: ConvergenceSettings) -> None:
    """Refuse, before anything runs, a refinement whose finest level cannot be built."""
    level_config(config, settings, settings.max_levels - 1)


def quantities(summary: dict) -> dict[str, float]:
    """The figures judged: every damage figure of summary.json per surface and compartment, and
    the last analysed cycle's peak pressure and largest contact area per surface."""
    out = {}
    for surface, entry in summary['surfaces'].items():
        out.update({f'{surface}/{key}': float(entry[key]) for key in SUMMARY_KEYS})
        for compartment, values in entry.get('compartments', {}).items():
            out.update({f'{surface}/{compartment}/{key}': float(values[key]) for key in SUMMARY_KEYS})
    for surface, figures in summary.get('last_cycle', {}).items():
        out.update({f'{surface}/last_cycle/{key}': float(value) for key, value in figures.items()})
    return out


def relative_change(before: float, after: float) -> float:
    scale = max(abs(before), abs(after))
    return 0.0 if scale < ZERO else abs(after - before) / scale


def observed_order(coarse: float, medium: float, fine: float) -> float | None:
    """p of the last three levels; None where it is undefined (no change, or a change of sign)."""
    first, second = medium - coarse, fine - medium
    if abs(first) < ZERO or abs(second) < ZERO or first * second < 0:
        return None
    return float(np.log2(abs(first) / abs(second)))


def richardson(medium: float, fine: float, order: float | None) -> float | None:
    if order is None or order <= 0:
        return None
    return float(fine + (fine - medium) / (2 ** order - 1))


def judge(values: list[float], tolerance: float) -> dict:
    """One figure's record: sequence, last change, order, limit, converged flag."""
    change = relative_change(values[-2], values[-1])
    order = observed_order(*values[-3:]) if len(values) >= 3 else None
    limit = richardson(values[-2], values[-1], order)
    record = {'values': values, 'last_change': change, 'observed_order': order, 'richardson': limit,
              'converged': bool(change < tolerance)}
    record['finest_from_limit'] = None if limit is None else relative_change(limit, values[-1])
    return record


@dataclass
class Convergence:
    settings: ConvergenceSettings
    levels: list[dict] = field(default_factory=list)        # per level: steps, grid
    sequences: dict[str, list[float]] = field(default_factory=dict)

    def add(self, config, figures: dict[str, float]) -> None:
        self.levels.append({'steps': config.step_count, 'grid_per_compartment': config.grid_per_compartment})
        for name, value in figures.items():
            self.sequences.setdefault(name, []).append(value)

    def figures(self) -> dict[str, dict]:
        return {name: judge(values, self.settings.tolerance) for name, values in self.sequences.items()}

    @property
    def converged(self) -> bool:
        return len(self.levels) >= MIN_LEVELS and all(r['converged'] for r in self.figures().values())

    def as_dict(self) -> dict:
        figures = self.figures()
        return {'refine': self.settings.refine, 'tolerance': self.settings.tolerance,
                'max_levels': self.settings.max_levels, 'levels': self.levels, 'converged': self.converged,
                'not_converged': sorted(name for name, r in figures.items() if not r['converged']),
                'figures': figures}


def converge(run_level, config, settings: ConvergenceSettings = ConvergenceSettings(), progress=None):
    """Run run_level(config) -> summary dict at rising refinement until converged (or max_levels).

    Returns (Convergence, the finest level's summary, its config). progress, if
    given, is called with (level, config) before each run."""
    check_levels(config, settings)
    record = Convergence(settings)
    for level in range(settings.max_levels):
        refined = level_config(config, settings, level)
        if progress:
            progress(level, refined)
        result = run_level(refined)
        record.add(refined, quantities(result))
        if record.converged:
            break
    return record, result, refined


def report_lines(record: Convergence) -> list[str]:
    """The printed report: one line per figure, saying plainly which have not converged."""
    data = record.as_dict()
    levels = ', '.join(f'S={lv["steps"]} grid={lv["grid_per_compartment"]}' for lv in data['levels'])
    lines = [f'convergence ({data["refine"]}, tolerance {100 * data["tolerance"]:g} %): levels {levels}']
    for name, r in sorted(data['figures'].items()):
        values = ' '.join(f'{v:.5g}' for v in r['values'])
        limit = 'n/a' if r['richardson'] is None else f'{r["richardson"]:.5g}'
        order = 'n/a' if r['observed_order'] is None else f'{r["observed_order"]:.2f}'
        verdict = 'converged' if r['converged'] else 'NOT CONVERGED'
        lines.append(f'  {name}: {values}; last change {100 * r["last_change"]:.2f} %, p {order}, '
                     f'limit {limit}: {verdict}')
    if data['converged']:
        lines.append('all figures converged')
    else:
        lines.append(f'NOT CONVERGED after {len(data["levels"])} levels: {", ".join(data["not_converged"])}')
    return lines
