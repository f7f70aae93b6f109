"""The numbers reported for issue 3: seed 000's progressive effect and seed 004's DM damage.

1. Patellofemoral (seed 000): parametric two-facet geometry, E 1.5 MPa, v 0.45, k 2.5e-5; first
   the static medial/lateral split at 30 deg flexion and 423 N (seed 000 Table 1: 182 N
   155 mm^2 / 241 N 280 mm^2), then the Force 5 gait test (the femur turned against the patella
   by the machine's flexion channel, JAM's knee flexion, under JAM's patellar force), 375,000
   cycles: non-progressive (step 1 x 375,000) against progressive (10 x 37,500), per surface: max
   wear depth, wear area (> 0.01 mm), wear volume; then, on the coarse test grid, the same and the
   sensitivity of the effect to the foundation stiffness (Poisson ratio) and to driving the patella
   by JAM's in-vivo patellar flexion instead of the machine's flexion.
2. DM implant (seed 004): load mode, 70/30, UHMWPE E 463 MPa, v 0.46, k 2.2e-7, 5 mm, creep on,
   10 progressive steps to 1 million cycles (and 4.25 million, the retrieval's ~51 months),
   per compartment: max wear / creep / total damage, damaged area above 0.01 and 0.25 mm (seed
   004's retrieval threshold), wear and damage volume; then, on the unworn gait cycle, the crossing
   intensity s* and the standard-condition temperature rise (Table 4-3; Table 4-4: 9.1 K gait).
Run: .venv/bin/python scripts/wear_studies.py [--quick]   (last line: one JSON object)
"""
import argparse
import json
import time

import numpy as np

from knee_wear_core.wear.crossing import crossing
from knee_wear_core.experiments.designs import PatellofemoralDesign
from knee_wear_core.wear.heat import STANDARD_CONDITION, heat_flux_w_m2, temperature_rise
from knee_wear_core.wear.sliding_velocity import frame_durations_s, sliding_velocity
from knee_wear_core.contact.pressure import Material
from knee_wear_core.experiments.profiles import dm_gait_cycle, pf_gait_cycle
from knee_wear_core.joint.simulation import apply_step, simulate
from knee_wear_core.experiments.studies import PF_MATERIAL, dm_joint, pf_joint, pf_static_split
from knee_wear_core.wear.worn import surface_report

PF_CYCLES = 375_000


def pf_effect(design, per_compartment, material=PF_MATERIAL, cycle=None) -> dict:
    """Non-progressive vs progressive (10 steps) summaries per surface."""
    joint = pf_joint(design, per_compartment, material=material)
    cycle = cycle or pf_gait_cycle(design)
    progressive = simulate(joint, cycle, PF_CYCLES, steps=10)
    non = apply_step(progressive.states[0], progressive.damages[0], PF_CYCLES)
    out = {'elements': {s.name: len(s.elements) for s in joint.surfaces}}
    for s in joint.surfaces:
        pair = [surface_report(s.elements, st.surfaces[s.name].wear_depth_mm, st.surfaces[s.name].creep_mm)['total']
                for st in (non, progressive.final)]
        out[s.name] = {'non_progressive': _short(pair[0]), 'progressive': _short(pair[1]),
                       'depth_excess_pct': 100 * (pair[0].max_wear_depth_mm / pair[1].max_wear_depth_mm - 1),
                       'area_change_pct': 100 * (pair[0].damaged_area_mm2 / pair[1].damaged_area_mm2 - 1)}
    return out


def _short(summary) -> dict:
    return {'max_depth_mm': round(summary.max_wear_depth_mm, 4), 'area_mm2': round(summary.damaged_area_mm2, 1),
            'volume_mm3': round(summary.wear_volume_mm3, 2)}


def print_pf(label: str, result: dict) -> None:
    for name in ('patella', 'trochlea'):
        r = result[name]
        print(f'  {label:28s} {name:8s} depth non-prog {r["non_progressive"]["max_depth_mm"]:.3f} / prog '
              f'{r["progressive"]["max_depth_mm"]:.3f} mm (+{r["depth_excess_pct"]:.1f} %), area '
              f'{r["non_progressive"]["area_mm2"]:.0f} / {r["progressive"]["area_mm2"]:.0f} mm^2 '
              f'({r["area_change_pct"]:+.1f} %), volume {r["progressive"]["volume_mm3"]:.0f} mm^3')


def pf_study(quick: bool) -> dict:
    print('seed 000 patellofemoral, 375,000 cycles (seed: depth femur 0.35 / 0.30, patella 0.84 / 0.63 mm '
          'non-prog / prog; area femur 1845 / 1845, patella 676 / 684 mm^2)')
    fine = PatellofemoralDesign(resolution_mm=1.0 if quick else 0.5)
    static = pf_static_split(fine, 20 if quick else 50)
    print(f'  static {static["force_n"]:.0f} N at {static["flexion_deg"]:.0f} deg flexion: ' + ', '.join(
        f'{side} {static[side]["axial_force_n"]:.0f} N {static[side]["area_mm2"]:.0f} mm^2'
        for side in ('medial', 'lateral')) + ' (seed 000 measured: medial 182 N 155 mm^2, lateral 241 N 280 mm^2)')
    main = pf_effect(fine, 20 if quick else 50)
    print_pf(f'nominal {main["elements"]}', main)
    coarse = PatellofemoralDesign(resolution_mm=1.0)
    sensitivity = {'test_grid': pf_effect(coarse, 20)}
    print_pf('test grid (coarse)', sensitivity['test_grid'])
    for poisson in (0.46, 0.47, 0.48):
        try:
            sensitivity[f'poisson_{poisson}'] = pf_effect(coarse, 20, Material(1.5, poisson))
        except Exception as error:  # report a case that does not solve, keep the others
            sensitivity[f'poisson_{poisson}'] = {'error': str(error)}
            print(f'  v = {poisson}: {error}')
            continue
        print_pf(f'v = {poisson} (coarse grid)', sensitivity[f'poisson_{poisson}'])
    sensitivity['patellar_flexion_drive'] = pf_effect(coarse, 20, cycle=pf_gait_cycle(coarse, drive='patellar_flexion'))
    print_pf('in-vivo pf_flex_r (coarse)', sensitivity['patellar_flexion_drive'])
    return {'static': static, 'nominal': main, 'sensitivity': sensitivity}


def dm_report(joint, state, threshold_mm) -> dict:
    s = state.surfaces['tibial_insert']
    report = surface_report(joint.primary.elements, s.wear_depth_mm, s.creep_mm, threshold_mm)
    return {side: {k: (round(v, 4) if isinstance(v, float) else v) for k, v in r.as_dict().items()}
            for side, r in report.items()}


def print_dm(label: str, report: dict) -> None:
    for side in ('medial', 'lateral', 'total'):
        r = report[side]
        print(f'  {label:16s} {side:8s} wear {r["max_wear_depth_mm"]:.3f}  creep {r["max_creep_mm"]:.3f}  total '
              f'{r["max_damage_mm"]:.3f} mm  area(>{r["threshold_mm"]} mm) {r["damaged_area_mm2"]:.0f} mm^2  '
              f'wear volume {r["wear_volume_mm3"]:.1f}  damage volume {r["damage_volume_mm3"]:.1f} mm^3')


def dm_study(quick: bool) -> dict:
    print('seed 004 DM implant (retrieval ~4.25 Mc: total depth 0.7 / 0.8 mm, area 422 / 305 mm^2 medial / lateral; '
          'gait-only 70/30 prediction: wear 0.6 / 0.7, creep 0.6 / 0.4, total 1.1 / 1.0 mm, area 360 / 304 mm^2)')
    per = 20 if quick else 50
    out = {}
    for cycles in (1e6, 4.25e6):
        joint = dm_joint(per)
        start = time.perf_counter()
        sim = simulate(joint, dm_gait_cycle(), cycles, steps=10)
        label = f'{cycles / 1e6:g} Mc'
        out[label] = {f'threshold_{t}': dm_report(joint, sim.final, t) for t in (0.01, 0.25)}
        out[label]['wall_s'] = round(time.perf_counter() - start, 2)
        for t in (0.01, 0.25):
            print_dm(label, out[label][f'threshold_{t}'])
    out['elements'] = len(joint.primary.elements)
    out.update(dm_crossing_and_heat(dm_joint(per)))
    return out


def dm_crossing_and_heat(joint) -> dict:
    """s* and the Table 4-3 temperature rise on the unworn gait cycle."""
    cycle = dm_gait_cycle()
    frames = joint.run_cycle(cycle)['tibial_insert']
    elements = joint.primary.elements
    loaded = frames.pressure_mpa > 0
    velocity = sliding_velocity(frames.times_s, frames.poses, frames.target_points_mm, elements.normals,
                                frames.period_s, where=loaded)
    durations = frame_durations_s(frames.times_s, frames.period_s)
    medial = joint.primary.pair.casting.medial_direction
    motion = crossing(frames.pressure_mpa, velocity, durations, elements.normals, medial)
    flux = heat_flux_w_m2(frames.pressure_mpa, np.linalg.norm(velocity, axis=-1), durations,
                          STANDARD_CONDITION.cycle_time_s)
    heat = temperature_rise(flux, elements.centres_mm, elements.areas_mm2)
    contact = motion.tribological_intensity_mpa_mm > 0
    top = np.argsort(motion.tribological_intensity_mpa_mm)[-20:]
    result = {'s_star_max': round(float(motion.s_star.max()), 4),
              's_star_median_in_contact': round(float(np.median(motion.s_star[contact])), 4),
              's_star_p95_in_contact': round(float(np.percentile(motion.s_star[contact], 95)), 4),
              's_star_mean_top20_intensity': round(float(motion.s_star[top].mean()), 4),
              'cross_shear_max': round(float(motion.cross_shear.max()), 4),
              'heat_max_rise_k': round(heat.max_rise_k, 3), 'heat_iterations': heat.iterations,
              'heat_converged': heat.converged, 'heat_flux_max_w_m2': round(float(flux.max()), 1)}
    print(f'  crossing s* (seed 004 gait max 0.04): max {result["s_star_max"]}, '
          f'median {result["s_star_median_in_contact"]}, 95th percentile {result["s_star_p95_in_contact"]} '
          f'over elements in contact, mean {result["s_star_mean_top20_intensity"]} at the 20 of highest '
          f'tribological intensity; CS max {result["cross_shear_max"]}')
    print(f'  standard-condition temperature rise max {result["heat_max_rise_k"]} K (seed 004 gait at 1 Hz: 9.1 K), '
          f'{heat.iterations} iterations, converged {heat.converged}')
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='coarse grids only (as the tests use)')
    args = parser.parse_args()
    start = time.perf_counter()
    figures = {'pf': pf_study(args.quick), 'dm': dm_study(args.quick)}
    figures['wall_s'] = round(time.perf_counter() - start, 1)
    print(json.dumps(figures, sort_keys=True, default=float))


if __name__ == '__main__':
    main()
