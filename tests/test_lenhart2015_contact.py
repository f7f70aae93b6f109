"""The natural knee's per-triangle pressures against OpenSim-JAM's own, at its six shipped frames.

JAM's tri.pressure_TF_contact (tibia, femur) and tri.pressure_PF_contact (patella, femur) and its
proximities (tests/fixtures/lenhart2015/jam_pressure.npz, float32 as JAM wrote them) against the
shipped experiment solved at the bag time of each frame (bag row K = JAM frame K). Each pair is
compared on each of its meshes, the femur twice (once per pair). Resultant force |sum p A n| and
contact area within 3 %, peak within 5 % (the issue's tolerances); NRMSE = RMS of the difference
over triangles loaded in either, over JAM's peak. Measured: force and area within 0.25 %, peak
within 0.01 %, NRMSE <= 0.033 (the femur under the patella, where JAM's history-dependent search
picks another triangle; docs/experiments.md).
"""
from pathlib import Path

import numpy as np
import pytest

from knee_wear_core.bagio import open_bag
from knee_wear_core.experiments.generate import shipped_experiment
from knee_wear_core.run.frame import frame_cycle
from knee_wear_core.run.pipeline import PipelineConfig, build_joint

REPO = Path(__file__).resolve().parents[1]
JAM = np.load(REPO / 'tests' / 'fixtures' / 'lenhart2015' / 'jam_pressure.npz')
FRAMES = (0, 1, 2, 4, 5, 6)
PAIRS = {'tibiofemoral': 'TF', 'patellofemoral': 'PF'}


def figures(pressure_pa: np.ndarray, areas_m2: np.ndarray, normals: np.ndarray) -> tuple[float, float, float]:
    """(resultant force N, contact area mm^2, peak MPa)."""
    load = pressure_pa * areas_m2
    return float(np.linalg.norm(load @ normals)), float(areas_m2[pressure_pa > 0].sum() * 1e6), float(pressure_pa.max() / 1e6)


@pytest.fixture(scope='module')
def table():
    config = PipelineConfig(geometry='lenhart2015')
    bag, joint = open_bag(REPO / 'bags' / 'lenhart2015_natural_gait'), build_joint(config)
    rows = []
    for index, frame in enumerate(FRAMES):
        per_side = joint.side_frames(frame_cycle(bag, config, frame * 0.01), range(1))  # each pair on its own
        for side, results in zip(joint.sides, per_side):
            mesh, pair = side.pair.casting.name, PAIRS[side.pair_name]
            ours = results[0].pressure_mpa * 1e6
            jam = JAM[f'{mesh}_pressure_{pair}_pa'][index].astype(float)
            e = side.pair.elements
            loaded = (ours > 0) | (jam > 0)
            nrmse = float(np.sqrt(np.mean((ours[loaded] - jam[loaded]) ** 2)) / jam.max())
            rows.append((frame, pair, mesh, figures(ours, e.areas_mm2 * 1e-6, e.normals),
                         figures(jam, e.areas_mm2 * 1e-6, e.normals), nrmse))
    print('\nK pair mesh     force N (ours/JAM)   area mm2 (ours/JAM)   peak MPa (ours/JAM)   NRMSE')
    for frame, pair, mesh, (f, a, p), (jf, ja, jp), nrmse in rows:
        print(f'{frame} {pair} {mesh:8s} {f:8.1f} {jf:8.1f}  {a:8.1f} {ja:8.1f}  {p:7.3f} {jp:7.3f}  {nrmse:.4f}')
    return rows


def test_every_shipped_frame_and_mesh_is_compared(table):
    assert len(table) == 4 * len(FRAMES)
    assert all(jam[0] > 500 for *_, jam, _ in table)  # every pair loaded in every frame


def test_force_and_area_within_3_percent_and_peak_within_5_percent_of_jams(table):
    for frame, pair, mesh, ours, jam, _ in table:
        force, area, peak = (o / j - 1 for o, j in zip(ours, jam))
        assert abs(force) < 0.03 and abs(area) < 0.03 and abs(peak) < 0.05, (frame, pair, mesh, ours, jam)


def test_per_triangle_pressures_follow_jams(table):
    for frame, pair, mesh, *_, nrmse in table:
        assert nrmse < (0.005 if pair == 'TF' or mesh == 'patella' else 0.05), (frame, pair, mesh, nrmse)


def test_the_deepest_crossing_is_not_jams_proximity_where_the_patella_edge_crosses_the_femur_twice():
    """Why the file says proximity: nearest: the default (the deepest crossing facing the element)
    puts the patella's peak at frame 0 27 % above JAM's."""
    from knee_wear_core.experiments.assemble import build_joint as assemble
    from knee_wear_core.experiments.schema import read_experiment
    from dataclasses import replace
    spec = read_experiment(shipped_experiment('lenhart2015'))
    spec = replace(spec, pairs=tuple(replace(p, proximity='deepest', max_proximity_mm=None) for p in spec.pairs))
    joint = assemble(spec)
    config = PipelineConfig(geometry='lenhart2015')
    cycle = frame_cycle(open_bag(REPO / 'bags' / 'lenhart2015_natural_gait'), config, 0.0)
    per_side = joint.side_frames(cycle, range(1))
    patella = next(r for s, r in zip(joint.sides, per_side) if s.pair.casting.name == 'patella')[0]
    assert patella.pressure_mpa.max() / (JAM['patella_pressure_PF_pa'][0].max() / 1e6) > 1.2
