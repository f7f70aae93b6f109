"""Writing a mesh so that reading it back gives the same numbers: binary PLY of float64 vertices.

STL and trimesh's own PLY export hold float32 vertices; a generated design written that way
would not be the design any more to 1e-7 relative. load_mesh reads these files like any other.
"""
from pathlib import Path

import numpy as np
import trimesh


def write_ply(path, mesh: trimesh.Trimesh) -> Path:
    """Vertices as double, faces as uint8 count + int32 indices, little-endian; order and winding kept."""
    path = Path(path)
    vertices = np.ascontiguousarray(mesh.vertices, '<f8')
    faces = np.asarray(mesh.faces, '<i4')
    header = ('ply\nformat binary_little_endian 1.0\n'
              f'element vertex {len(vertices)}\nproperty double x\nproperty double y\nproperty double z\n'
              f'element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n')
    rows = np.empty(len(faces), dtype=[('n', 'u1'), ('v', '<i4', (3,))])
    rows['n'], rows['v'] = 3, faces
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(header.encode('ascii') + vertices.tobytes() + rows.tobytes())
    return path
