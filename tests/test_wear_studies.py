"""The seeds' two wear studies on the shipped geometry, on coarse grids to stay fast.

scripts/wear_studies.py runs the same studies on the full grids and prints the reported numbers.
"""
import numpy as np
import pytest

from knee_wear_core.errors import InputError
from knee_wear_core.experiments.bags import jam_patellofemoral
from knee_wear_core.experiments.designs import PatellofemoralDesign, patella_pose
from knee_wear_core.experiments.profiles import dm_gait_cycle, pf_gait_cycle
from knee_wear_core.joint.simulation import apply_step, simulate
from knee_wear_core.experiments.studies import dm_joint, pf_joint, pf_static_split
from knee_wear_core.geometry.transforms import invert
from knee_wear_core.wear.worn import surface_report

PF_CYCLES = 375_000
BODY_WEIGHT_N = 69.98 * 9.80665


@pytest.fixture(scope='module')
def pf_runs():
    """Seed 000: 10 progressive steps of 37,500 cycles, and the non-progressive extrapolation of step 1."""
    design = PatellofemoralDesign(resolution_mm=1.0)
    joint = pf_joint(design, per_compartment=20)
    progressive = simulate(joint, pf_gait_cycle(design), PF_CYCLES, steps=10)
    non_progressive = apply_step(progressive.states[0], progressive.damages[0], PF_CYCLES)
    reports = {}
    for surface in joint.surfaces:
        reports[surface.name] = [surface_report(surface.elements, s.surfaces[surface.name].wear_depth_mm,
                                                s.surfaces[surface.name].creep_mm)['total']
                                 for s in (non_progressive, progressive.final)]
    return reports


def test_pf_non_progressive_wears_deeper_over_a_similar_area(pf_runs):
    """Seed 000's effect (issue 3): non-progressive > 1.10 x progressive depth, areas within 10 %.

    Force 5 kinematics (the femur turned against the patella by the machine's flexion channel,
    JAM's knee flexion): coarse grid patella +12.4 % depth, -4.8 % area, trochlea +10.8 %, -4.8 %;
    full grid (scripts/wear_studies.py) +12.8 / +11.4 %, -4.6 / -4.8 %. Seed 000: +17-33 %, -2 %.
    Driving the patella by JAM's in-vivo patellar flexion instead gives only +6-8 %.
    """
    for name, excess in (('patella', 1.10), ('trochlea', 1.09)):   # the criterion names the patella
        non, prog = pf_runs[name]
        assert excess * prog.max_wear_depth_mm < non.max_wear_depth_mm < 1.15 * prog.max_wear_depth_mm, name
        assert abs(non.damaged_area_mm2 / prog.damaged_area_mm2 - 1) < 0.10, name
        assert non.damaged_area_mm2 < prog.damaged_area_mm2, name   # -4.8 % on both surfaces


def test_pf_patellar_flexion_drive_stays_below_ten_percent():
    """The in-vivo sensitivity: the patella rotated by JAM's pf_flex_r (smaller range, less sliding)."""
    design = PatellofemoralDesign(resolution_mm=1.0)
    joint = pf_joint(design, per_compartment=20)
    progressive = simulate(joint, pf_gait_cycle(design, drive='patellar_flexion'), PF_CYCLES, steps=10)
    non_progressive = apply_step(progressive.states[0], progressive.damages[0], PF_CYCLES)
    depth = [s.surfaces['patella'].wear_depth_mm.max() for s in (non_progressive, progressive.final)]
    assert 1.04 * depth[1] < depth[0] < 1.10 * depth[1]   # coarse grid: +6.1 %


def test_pf_static_split_loads_the_lateral_facet_more():
    """Seed 000 Table 1 at 423 N: medial 182 N 155 mm^2, lateral 241 N 280 mm^2 (model: 188 / 235 N, 191 / 252 mm^2)."""
    static = pf_static_split(PatellofemoralDesign(resolution_mm=1.0), 20)
    medial, lateral = static['medial'], static['lateral']
    assert medial['axial_force_n'] + lateral['axial_force_n'] == pytest.approx(423, rel=1e-3)
    assert lateral['axial_force_n'] > 1.1 * medial['axial_force_n']
    assert lateral['area_mm2'] > 1.1 * medial['area_mm2']
    assert 0.40 < medial['axial_force_n'] / 423 < 0.5   # seed 000: 0.43


def test_pf_depths_against_seed_000(pf_runs):
    """Progressive depths under the Force 5 drive: patella 1.10, trochlea 0.36 mm (coarse grid).

    Deeper than seed 000's 0.63 / 0.30 mm and a patella / trochlea ratio of 3.1 against 2.10
    predicted, 2.17 measured: the machine's 71 deg flexion range slides farther than the in-vivo
    patellar flexion's 43 deg (volume 205 against 121 mm^3); nothing is recalibrated.
    """
    patella, trochlea = pf_runs['patella'][1], pf_runs['trochlea'][1]
    assert 0.9 < patella.max_wear_depth_mm < 1.3      # seed 000 progressive: 0.63 mm
    assert 0.25 < trochlea.max_wear_depth_mm < 0.45   # 0.30 mm
    assert 2.5 < patella.max_wear_depth_mm / trochlea.max_wear_depth_mm < 3.5   # 2.10 predicted, 2.17 measured
    assert patella.wear_volume_mm3 == pytest.approx(trochlea.wear_volume_mm3, rel=0.1)   # same k, same work


def test_dm_gait_cycle_load_is_seed_004_scaled():
    cycle = dm_gait_cycle()
    assert len(cycle) == 100 and cycle.period_s == pytest.approx(1.151)
    assert cycle.axial_force_n.min() == pytest.approx(0.25 * BODY_WEIGHT_N, rel=1e-6)
    assert cycle.axial_force_n.max() < 3.0 * BODY_WEIGHT_N and cycle.axial_force_n.max() > 2.9 * BODY_WEIGHT_N


def test_pf_gait_cycle_drops_the_artefact_and_keeps_uneven_times():
    cycle = pf_gait_cycle()
    assert cycle.axial_force_n.max() < 1000
    steps = np.diff(cycle.times_s)
    assert steps.max() == pytest.approx(2 * steps.min(), rel=1e-6)


def test_pf_gait_cycle_turns_the_femur_by_the_machine_flexion():
    """Default drive = the Force 5's flexion channel (JAM knee_flex_r), as in force5_patellofemoral."""
    jam, design = jam_patellofemoral(), PatellofemoralDesign()
    cycle, in_vivo = pf_gait_cycle(design), pf_gait_cycle(design, drive='patellar_flexion')
    for k in (0, 40, len(cycle) - 1):
        assert np.allclose(cycle.poses[k], invert(patella_pose(design, jam['flexion_rad'][k])), atol=1e-12)
        assert np.allclose(in_vivo.poses[k], invert(patella_pose(design, jam['patellar_flexion_rad'][k])), atol=1e-12)
    with pytest.raises(InputError, match='drive'):
        pf_gait_cycle(design, drive='tibial')


def test_dm_progressive_million_cycles_damages_both_compartments():
    joint = dm_joint(per_compartment=20)
    sim = simulate(joint, dm_gait_cycle(), 1e6, steps=10)
    state = sim.final.surfaces['tibial_insert']
    report = surface_report(joint.primary.elements, state.wear_depth_mm, state.creep_mm)
    for side in ('medial', 'lateral'):
        r = report[side]
        assert 0.01 < r.max_wear_depth_mm < r.max_damage_mm < 2.0
        assert r.max_creep_mm > r.max_wear_depth_mm       # creep dominates the first year (seed 004)
        assert 100 < r.damaged_area_mm2 < 1500 and r.wear_volume_mm3 > 0
    assert len(sim.states) == 11 and sim.final.cycles == 1e6
