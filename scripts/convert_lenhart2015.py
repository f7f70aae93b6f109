"""Convert the lenhart2015 natural knee (OpenSim-JAM) into the project's data and test fixtures.

Reads SOURCE (the folder holding lenhart2015.osim, fluoro_kinematics.mot, the STLs, jam_results/)
and writes:
- src/knee_wear_core/knee_wear_core/data/lenhart2015/: each cartilage surface JAM used, in its
  own body's frame (binary STL, metres, triangles in JAM's order) and JAM's per-triangle thickness
  (text, metres, one line per triangle), with the model, the motion and the licences;
- tests/fixtures/lenhart2015/: JAM's vertices at its six frames (float32, as JAM wrote them) and triangles,
  the STL patella and tibia (for checks independent of frame 0), one JAM .vtp file as JAM wrote it,
  and JAM's per-triangle contact results at the six frames (jam_pressure.npz: each pair's pressure
  in Pa and proximity in m on each mesh of the pair, float32 as JAM wrote them).
The vertices of JAM's frame 0 (t = 1.10 s) are mapped back into the body frames through the
model's joints at that frame's coordinates (knee_wear_core.opensim). Prints what it checked.
Run: .venv/bin/python scripts/convert_lenhart2015.py SOURCE
"""
import argparse
import gzip
import json
import shutil
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from knee_wear_core.geometry.vtp import read_vtp
from knee_wear_core.opensim import load_model, read_motion
from knee_wear_core.opensim.jam import ground_poses, into_body, onto_ground

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / 'src/knee_wear_core/knee_wear_core/data/lenhart2015'
FIXTURES = ROOT / 'tests/fixtures/lenhart2015'
FRAMES = (0, 1, 2, 4, 5, 6)
"""The JAM frames shipped (frame K at 1.10 + 0.01 K s)."""
BODIES = {'femur': 'femur_distal_r', 'tibia': 'tibia_proximal_r', 'patella': 'patella_r'}
PAIRS = {'femur': ('TF', 'PF'), 'tibia': ('TF',), 'patella': ('PF',)}
"""The contact forces of the model (TF_contact, PF_contact) whose results each mesh's files hold."""
COPIED = ('lenhart2015.osim', 'fluoro_kinematics.mot', 'LICENSE-opensim-jam.txt', 'LICENSE-jam-resources.txt')


def jam_file(source: Path, mesh: str, frame: int) -> Path:
    return source / 'jam_results' / f'fluoro_contact_{mesh}Mesh_dynamic_ground_ground_{frame}.vtp'


def write_surface(name: str, vertices: np.ndarray, triangles: np.ndarray, thickness: np.ndarray) -> None:
    mesh = trimesh.Trimesh(vertices, triangles, process=False)
    mesh.export(DATA / f'{name}_cartilage.stl')
    (DATA / f'{name}_cartilage_thickness_m.txt').write_text(''.join(f'{v:.9g}\n' for v in thickness))


def contact_results(frames: list) -> dict:
    """Per mesh and pair, (6, F) float32: tri.pressure_<pair>_contact (Pa), tri.proximity_<pair>_contact (m)."""
    out = {}
    for name, mesh_frames in frames.items():
        for pair in PAIRS[name]:
            for field, unit in (('pressure', 'pa'), ('proximity', 'm')):
                out[f'{name}_{field}_{pair}_{unit}'] = np.stack(
                    [f.cell_data[f'tri.{field}_{pair}_contact'] for f in mesh_frames]).astype(np.float32)
    return out


def convert(source: Path) -> dict:
    model, motion = load_model(source / 'lenhart2015.osim'), read_motion(source / 'fluoro_kinematics.mot')
    times = [round(1.10 + 0.01 * k, 2) for k in FRAMES]
    DATA.mkdir(parents=True, exist_ok=True)
    FIXTURES.mkdir(parents=True, exist_ok=True)
    report, fixture, every = {}, {'times_s': np.array(times)}, {}
    for name, body in BODIES.items():
        frames = every[name] = [read_vtp(jam_file(source, name, k)) for k in FRAMES]
        poses = ground_poses(model, motion, body, times)
        local = into_body(frames[0].points, poses[0])
        thickness = np.stack([f.cell_data['tri.thickness'] for f in frames])
        assert all(np.array_equal(f.triangles, frames[0].triangles) for f in frames), name
        write_surface(name, local, frames[0].triangles, thickness[0])
        fixture[f'{name}_points'] = np.stack([f.points for f in frames]).astype(np.float32)
        fixture[f'{name}_triangles'] = frames[0].triangles.astype(np.int32)
        report[name] = {'triangles': len(frames[0].triangles), 'vertices': len(local),
                        'thickness_same_every_frame': bool(np.all(thickness == thickness[0])),
                        'thickness_mm_min_max': [float(thickness[0].min() * 1e3), float(thickness[0].max() * 1e3)],
                        'max_vertex_distance_m': [float(np.linalg.norm(onto_ground(local, p) - f.points, axis=1).max())
                                                  for p, f in zip(poses, frames)]}
    for name in ('patella', 'tibia'):
        stl = trimesh.load(source / f'lenhart2015-R-{name}-cartilage.stl')
        fixture[f'{name}_stl_vertices'] = np.asarray(stl.vertices, np.float32)
        fixture[f'{name}_stl_faces'] = np.asarray(stl.faces, np.int32)
        ours = trimesh.load(DATA / f'{name}_cartilage.stl')
        _, surface, _ = trimesh.proximity.closest_point(stl, ours.vertices)
        report[name]['stl_triangles'] = len(stl.faces)
        report[name]['to_stl_surface_max_m'] = float(surface.max())
        report[name]['to_nearest_stl_vertex_max_m'] = float(cKDTree(stl.vertices).query(ours.vertices)[0].max())
    np.savez_compressed(FIXTURES / 'jam_vertices.npz', **fixture)
    np.savez_compressed(FIXTURES / 'jam_pressure.npz', times_s=np.array(times), **contact_results(every))
    with open(jam_file(source, 'patella', 0), 'rb') as raw, gzip.GzipFile(
            FIXTURES / 'jam_patella_frame0.vtp.gz', 'wb', mtime=0) as packed:
        shutil.copyfileobj(raw, packed)
    for name in COPIED:
        shutil.copyfile(source / name, DATA / name)
    return report


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('source', type=Path)
    print(json.dumps(convert(parser.parse_args().source), indent=1))


if __name__ == '__main__':
    main()
