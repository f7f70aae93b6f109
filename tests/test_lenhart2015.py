"""The natural knee imported through the OpenSim importer lands on OpenSim-JAM's own meshes.

JAM's vertices at its six shipped frames (tests/fixtures/lenhart2015, float32 as JAM wrote them)
against the shipped cartilage surfaces (data/lenhart2015, in their body frames) posed by the
shipped bag's poses; the femur is placed in ground through the model's pelvis and hip, as JAM's
files are in ground. Frame 0 is where the surfaces were mapped from, so the patella STL (the
upstream mesh, independent of JAM's output) and the tibia STL's surface check that frame too.
"""
from pathlib import Path

import numpy as np
import pytest
import trimesh
from bag_reference import ours, with_mcap_ros2, with_rosbags
from scipy.spatial import cKDTree

from knee_wear_core.bagio import open_bag
from knee_wear_core.bagio.check import check_experiment
from knee_wear_core.bagio.contract import FLUOROSCOPY, PATELLA
from knee_wear_core.experiments.bags import make_bags
from knee_wear_core.experiments.designs import data_file
from knee_wear_core.geometry.transforms import invert, quaternion_to_matrix
from knee_wear_core.opensim import load_model, read_motion
from knee_wear_core.opensim.jam import ground_poses, onto_ground

REPO = Path(__file__).resolve().parents[1]
BAG = REPO / 'bags' / 'lenhart2015_natural_gait'
JAM = np.load(REPO / 'tests' / 'fixtures' / 'lenhart2015' / 'jam_vertices.npz')
FRAMES = (0, 1, 2, 4, 5, 6)
TOLERANCE_M = 2e-7
"""JAM's float32 vertices (6e-8 m at 0.5 m from the origin) plus the bag's 1e-7 m rounding."""


def surface(name: str) -> trimesh.Trimesh:
    return trimesh.load(data_file('lenhart2015', f'{name}_cartilage.stl'), process=False)


def bag_poses(topic: str) -> np.ndarray:
    series = check_experiment(open_bag(BAG), [FLUOROSCOPY, PATELLA]).poses[topic]
    poses = np.tile(np.eye(4), (len(series.times_ns), 1, 1))
    poses[:, :3, :3] = [quaternion_to_matrix(*q) for q in series.quaternion_xyzw]
    poses[:, :3, 3] = series.translation_m
    return poses[list(FRAMES)]  # bag row k is JAM frame k: both 10 ms apart from 1.10 s


@pytest.fixture(scope='module')
def femur_in_ground():
    model = load_model(data_file('lenhart2015', 'lenhart2015.osim'))
    motion = read_motion(data_file('lenhart2015', 'fluoro_kinematics.mot'))
    return ground_poses(model, motion, 'femur_distal_r', JAM['times_s'])


def distances(name: str, body_in_ground: np.ndarray) -> list[float]:
    """Largest distance between our posed triangle corners and JAM's, triangle for triangle."""
    corners = np.asarray(surface(name).triangles).reshape(-1, 3)
    jam_corners = JAM[f'{name}_points'][:, JAM[f'{name}_triangles'].ravel()]
    return [float(np.linalg.norm(onto_ground(corners, pose) - jam, axis=1).max())
            for pose, jam in zip(body_in_ground, jam_corners)]


def test_importer_poses_put_each_mesh_on_jams_vertices_at_the_six_frames(femur_in_ground):
    tibia = femur_in_ground @ np.array([invert(p) for p in bag_poses(FLUOROSCOPY)])
    patella = femur_in_ground @ bag_poses(PATELLA)
    table = {name: distances(name, poses) for name, poses in
             (('femur', femur_in_ground), ('tibia', tibia), ('patella', patella))}
    print('\nlargest vertex distance (um) per mesh at JAM frames', FRAMES)
    for name, row in table.items():
        print(f'{name:8s}', ' '.join(f'{d * 1e6:7.3f}' for d in row))
    for name, row in table.items():
        assert max(row) < TOLERANCE_M, (name, row)


def test_surfaces_are_the_meshes_jam_used_and_the_upstream_stls_where_those_match():
    patella, tibia = surface('patella'), surface('tibia')
    assert [len(surface(n).faces) for n in ('femur', 'tibia', 'patella')] == [29782, 11192, 6052]
    stl = JAM['patella_stl_vertices'].astype(float)
    assert cKDTree(stl).query(patella.vertices)[0].max() < 1e-7  # same vertices, 3110 of them
    upstream = trimesh.Trimesh(JAM['tibia_stl_vertices'].astype(float), JAM['tibia_stl_faces'], process=False)
    assert len(upstream.faces) == 8602
    assert trimesh.proximity.closest_point(upstream, tibia.vertices)[1].max() < 1e-7  # a finer mesh of one surface


def test_thickness_is_one_value_per_triangle_in_metres():
    for name, count in (('femur', 29782), ('tibia', 11192), ('patella', 6052)):
        thickness = np.loadtxt(data_file('lenhart2015', f'{name}_cartilage_thickness_m.txt'))
        assert thickness.shape == (count,) and 0.0009 < thickness.min() and thickness.max() < 0.006


def test_bag_make_regenerates_the_natural_gait_bit_for_bit(tmp_path):
    (made,) = make_bags(tmp_path, ['lenhart2015_natural_gait'])
    for file_name in ('metadata.yaml', 'lenhart2015_natural_gait_0.mcap'):
        assert (made / file_name).read_bytes() == (BAG / file_name).read_bytes(), file_name
    metadata = check_experiment(open_bag(made)).metadata
    assert metadata['cycle_period_s'] == 1.24 and metadata['cycles_represented'] == 10_000
    assert any('fluoro_kinematics.mot (sha256' in s for s in metadata['sources'])


def test_rosbags_and_mcap_ros2_read_the_natural_gait_as_we_do():
    mine = ours(BAG)
    for theirs in (with_rosbags(BAG), with_mcap_ros2(BAG)):
        assert {t: [(n, d) for n, d, _ in v] for t, v in theirs.items()} == {
            t: [(n, d) for n, d, _ in v] for t, v in mine.items()}
        assert all(a[2] == b[2] for t in theirs for a, b in zip(theirs[t], mine[t]))
    frames = {m[2]['header']['frame_id'] + '>' + m[2]['child_frame_id'] for v in mine.values() for m in v[:1]}
    assert frames == {'tibia_proximal_r>femur_distal_r', 'femur_distal_r>patella_r'}
