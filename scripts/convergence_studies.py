"""The figures of docs/wear.md's convergence section: progressive steps and element size.

Every run is what `knee-sim simulate BAG --steps S --set step_schedule=X ...` runs
(pipeline.simulate_bag on the shipped bag, then pipeline.summary), done in one process:
1. DM fluoroscopy gait, 1 Mc: steps 1, 2, 5, 10, 20, 40 (80) for each schedule: max damage, max
   creep, wear volume; the observed order and Richardson limit of the last three doublings.
2. Element size at the default schedule: grid_per_compartment 25, 50, 100 and one element per mesh
   triangle, on the DM and the patellofemoral bag: peak pressure and contact area of the unworn
   cycle, max damage.
3. Seed comparisons at converged settings: the patellofemoral non-progressive over progressive
   depth excess and area change (seed 000: +17-33 %, about -1 to -2 %), and the DM at 1 and 4.25 Mc
   per compartment against seed 004's retrieval (0.7 / 0.8 mm, 422 / 305 mm^2).
Run: .venv/bin/python scripts/convergence_studies.py [--quick]   (last line: one JSON object)
"""
import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

from knee_wear_core.run import pipeline
from knee_wear_core.bagio import open_bag
from knee_wear_core.run.convergence import judge
from knee_wear_core.run.report import cycle_figures
from knee_wear_core.experiments.studies import dm_joint, pf_joint

ROOT = Path(__file__).resolve().parents[1]
DM_BAG, PF_BAG = ROOT / 'bags' / 'dm_fluoro_gait', ROOT / 'bags' / 'force5_patellofemoral'
DM = pipeline.PipelineConfig(contact_workers=0)
PF = pipeline.PipelineConfig(geometry='patellofemoral', cycles=375_000, step_schedule='equal', contact_workers=0)
SURFACE_KEYS = ('max_damage_mm', 'max_creep_mm', 'max_wear_depth_mm', 'wear_volume_mm3', 'damaged_area_mm2')


def run(bag, config, joint=None) -> dict:
    """One simulation: summary figures per surface (and compartment), unworn contact figures."""
    built = joint or pipeline.build_joint(config)
    outcome = pipeline.simulate_bag(bag, config, built)
    result = {}
    for threshold in (config.damage_threshold_mm, 0.25):
        summary = pipeline.summary(replace(config, damage_threshold_mm=threshold), built, outcome.state, 0)
        for name, entry in summary['surfaces'].items():
            figures = result.setdefault(name, {})
            suffix = '' if threshold == config.damage_threshold_mm else '_0.25'
            for part, values in [('total', entry), *entry['compartments'].items()]:
                figures.setdefault(part, {}).update({key + suffix: round(values[key], 5) for key in SURFACE_KEYS})
    for name, figures in cycle_figures(outcome.cycle_summaries[0]).items():
        result[name]['unworn'] = {key: round(value, 4) for key, value in figures.items()}
    return result


def limits(values: list[float]) -> dict:
    record = judge(values, 0.02)
    return {key: (None if record[key] is None else round(record[key], 5))
            for key in ('observed_order', 'richardson', 'last_change')}


def step_table(bag, config, surface: str, steps_by_schedule: dict) -> dict:
    out = {}
    for schedule, steps in steps_by_schedule.items():
        rows = {}
        for s in steps:
            start = time.perf_counter()
            rows[s] = run(bag, replace(config, steps=s, step_schedule=schedule))
            total = rows[s][surface]['total']
            print(f'  {schedule:5s} S={s:3d}: max damage {total["max_damage_mm"]:.4f}  max creep '
                  f'{total["max_creep_mm"]:.4f}  wear volume {total["wear_volume_mm3"]:.3f} mm^3  '
                  f'({time.perf_counter() - start:.1f} s)', flush=True)
        last = steps[-3:]
        out[schedule] = {'runs': rows, 'limits': {key: limits([rows[s][surface]['total'][key] for s in last])
                                                  for key in ('max_damage_mm', 'max_creep_mm', 'wear_volume_mm3')}}
        print(f'  {schedule}: Richardson from S={last}: {out[schedule]["limits"]}', flush=True)
    return out


def element_study(bag, config, make_joint) -> dict:
    out = {}
    for grid in (25, 50, 100):
        out[f'grid {grid}'] = run(bag, replace(config, grid_per_compartment=grid))
        print(f'  grid {grid}: {_short(out[f"grid {grid}"])}', flush=True)
    out['triangles'] = run(bag, config, make_joint(elements='triangle'))
    print(f'  triangles: {_short(out["triangles"])}', flush=True)
    return out


def _short(result: dict) -> str:
    return '; '.join(f'{name} peak {r["unworn"]["peak_pressure_mpa"]:.2f} MPa area {r["unworn"]["max_contact_area_mm2"]:.0f}'
                     f' mm^2 max damage {r["total"]["max_damage_mm"]:.4f} mm' for name, r in result.items())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='fewer steps (a check that the script runs)')
    args = parser.parse_args()
    start = time.perf_counter()
    dm_bag, pf_bag = open_bag(DM_BAG), open_bag(PF_BAG)
    quick = args.quick
    figures = {}
    print('1. DM fluoroscopy gait, 1 Mc, by steps and schedule', flush=True)
    steps = (1, 2, 5) if quick else (1, 2, 5, 10, 20, 40)
    figures['dm_steps'] = step_table(dm_bag, DM, 'tibial_insert',
                                     {'equal': steps + (() if quick else (80,)), 'log': steps})
    print('2. element size (default schedule and steps)', flush=True)
    figures['dm_elements'] = element_study(dm_bag, DM, dm_joint) if not quick else {}
    figures['pf_elements'] = element_study(pf_bag, PF, pf_joint) if not quick else {}
    print('3. seed comparisons', flush=True)
    pf_steps = (2, 5, 10) if quick else (5, 10, 20, 40)
    figures['pf_steps'] = step_table(pf_bag, PF, 'patella', {'equal': pf_steps, 'log': pf_steps})
    figures['pf_non_progressive'] = run(pf_bag, replace(PF, mode='non-progressive'))
    figures['dm_4.25Mc'] = step_table(dm_bag, replace(DM, cycles=4.25e6), 'tibial_insert',
                                      {'log': (5, 10, 20) if quick else (10, 20, 40)})
    figures['wall_s'] = round(time.perf_counter() - start, 1)
    print(json.dumps(figures, sort_keys=True, default=float))


if __name__ == '__main__':
    main()
