"""The wear node's worn geometry of one surface as CDR: the Mesh and the damage Marker.

Built in the wear node's own thread, or, in knee-sim run, on the painter processes
(knee_wear_core.run.parallel.ContactPool.submit_call): there they take no interpreter lock from the
node process, whose executor carries each step's damage to the next cycle. The messages are
the same wherever they are built (tests/test_contact_pool.py).
"""
import numpy as np
from visualization_msgs.msg import Marker

from knee_wear_core.wear.worn import vertex_damage_mm, worn_mesh

from ..messages.conversions import colour_ramp, header
from ..messages.fast_cdr import marker_cdr, mesh_cdr

MM = 1e-3


def worn_geometry_cdr(surface, damage_mm: np.ndarray, t_ns: int) -> dict[str, bytes]:
    """{'mesh': shape_msgs/Mesh, 'marker': visualization_msgs/Marker} of the surface worn by damage_mm."""
    mesh = worn_mesh(surface.pair.casting, surface.elements, damage_mm)
    return {'mesh': mesh_cdr(mesh.vertices * MM, mesh.faces), 'marker': damage_marker(surface, mesh, damage_mm, t_ns)}


def worn_geometry_cdr_of(recipe, name: str, damage_mm: np.ndarray, t_ns: int) -> dict[str, bytes]:
    """worn_geometry_cdr in another process, on the joint built there from its recipe (once)."""
    from knee_wear_core.run.parallel import joint_for
    surface = next(s for s in joint_for(recipe).surfaces if s.name == name)
    return worn_geometry_cdr(surface, damage_mm, t_ns)


def damage_marker(surface, mesh, damage_mm: np.ndarray, t_ns: int) -> bytes:
    """TRIANGLE_LIST of the worn surface, each vertex coloured by its interpolated damage depth (CDR)."""
    depth = vertex_damage_mm(surface.pair.casting, surface.elements, damage_mm)
    marker = Marker(header=header(surface.name, t_ns), ns=f'{surface.name}/damage', id=0, type=Marker.TRIANGLE_LIST,
                    action=Marker.ADD)
    marker.pose.orientation.w = 1.0
    marker.scale.x = marker.scale.y = marker.scale.z = 1.0
    corners = mesh.faces.ravel()
    return marker_cdr(marker, mesh.vertices[corners] * MM, colour_ramp(depth[corners], float(max(depth.max(), 1e-9))))
