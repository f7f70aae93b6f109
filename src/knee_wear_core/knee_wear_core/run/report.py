"""What a run leaves behind: summary.json, worn meshes, and the maps and curves people look at.

Maps are drawn on the surface seen along its mean normal (for the insert: from above, anterior
up, as seed 004 Figures 4-2 and 4-4 show damage and pressure); curves show force, contact area
and peak pressure over the last analysed cycle.
"""
import json
import os
from pathlib import Path

import numpy as np

from ..contact.elements import _plane_basis
from ..joint.model import Joint
from ..joint.simulation import WearState
from ..wear.worn import export_worn, worn_mesh


def import_plotting() -> None:
    """The plotting stack: a pool's painter processes import it as they start (parallel.PAINTERS),
    as they draw the pictures at the end (write_outputs with a pool)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot  # noqa: F401
    import matplotlib.tri  # noqa: F401


def write_json(path: Path, data: dict) -> None:
    partial = path.with_name(path.name + '.partial')
    partial.write_text(json.dumps(data, indent=2, sort_keys=True, default=float) + '\n')
    os.replace(partial, path)


def write_outputs(out_dir, joint: Joint, state: WearState, summary: dict, cycle_curves: dict | None,
                  pool=None, drawing=None, triangulations=None) -> list[Path]:
    """summary.json, worn_<surface>.stl, damage/peak-pressure maps and cycle curves as PNG.

    pool: a ContactPool whose painter processes draw the pictures side by side while this
    process writes the rest (they have imported the plotting stack during the run).
    drawing: start_pictures' call for these pictures, begun earlier (then pool is not used)."""
    out = Path(out_dir)
    drawing = drawing or start_pictures(out, joint, state, cycle_curves, pool, triangulations)
    written = [out / 'summary.json']
    if cycle_curves:
        summary = {**summary, 'last_cycle': cycle_figures(cycle_curves)}
    write_json(written[0], summary)
    per_frame = {name: c['frames'] for name, c in (cycle_curves or {}).items() if 'frames' in c}
    if per_frame:
        from .frames import write_frames
        written.append(write_frames(out, per_frame))
    for surface in joint.surfaces:
        mesh = worn_mesh(surface.pair.casting, surface.elements, state.surfaces[surface.name].damage_mm)
        written.append(export_worn(mesh, out / f'worn_{surface.name}.stl'))
    return written + drawing()


def cycle_figures(cycle_curves: dict) -> dict:
    """Per surface, the last analysed cycle's peak pressure and largest contact area: the
    contact figures an element-size study judges, kept in summary.json beside the damage."""
    return {name: {'peak_pressure_mpa': float(np.max(c['peak_pressure_mpa'])),
                   'max_contact_area_mm2': float(np.max(c['contact_area_mm2']))}
            for name, c in cycle_curves.items()}


def start_triangulations(joint: Joint, pool) -> dict:
    """Each surface's map triangulation (map_triangles), begun on the pool's painters now, idle
    through most of a run: a natural femur's took 0.14 s of each of its two maps at the end.
    Returns surface name -> the call that gives it (empty without a pool)."""
    if pool is None:
        return {}
    drawings = {s.name: pool.submit_call(map_triangles, s.elements, s.pair.casting.medial_direction)
                for s in joint.surfaces}
    return {name: drawing.result for name, drawing in drawings.items()}


def start_pictures(out_dir, joint: Joint, state: WearState, cycle_curves: dict | None, pool=None,
                   triangulations: dict | None = None):
    """Begin drawing the PNGs on the pool's painters; returns the call that waits for their
    paths (which draws them here when there is no pool). A command can close its graph
    meanwhile. triangulations: start_triangulations' calls, begun earlier."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    calls = pictures(out, joint, state, cycle_curves, {name: get() for name, get in (triangulations or {}).items()})
    if pool is None:
        return lambda: [function(*args) for function, args in calls]
    drawings = [pool.submit_call(function, *args) for function, args in calls]
    return lambda: [drawing.result() for drawing in drawings]


def pictures(out: Path, joint: Joint, state: WearState, cycle_curves: dict | None,
             triangles: dict | None = None) -> list[tuple]:
    """(function, arguments) of every PNG, plain data so that a worker process can draw it.
    triangles: per surface its map_triangles, if found already."""
    calls = []
    for surface in joint.surfaces:
        medial = surface.pair.casting.medial_direction
        mesh = (triangles or {}).get(surface.name)
        calls.append((surface_map, (out / f'damage_{surface.name}.png', surface.elements,
                                    state.surfaces[surface.name].damage_mm,
                                    f'{surface.name}: total damage after {state.cycles:,.0f} cycles', 'damage (mm)',
                                    medial, mesh)))
        curves = (cycle_curves or {}).get(surface.name)
        if curves is not None:
            calls.append((surface_map, (out / f'peak_pressure_{surface.name}.png', surface.elements,
                                        np.asarray(curves['peak_pressure_map_mpa']),
                                        f'{surface.name}: peak pressure over the last cycle', 'pressure (MPa)',
                                        medial, mesh)))
            calls.append((cycle_plot, (out / f'cycle_{surface.name}.png', surface.name, curves)))
    return calls


def map_triangles(elements, medial_direction=None) -> np.ndarray:
    """The triangles (Delaunay, over the element centres as surface_map lays them out) a map is drawn on."""
    from matplotlib.tri import Triangulation
    (horizontal, vertical), _ = _map_plane(elements, medial_direction)
    return Triangulation(horizontal, vertical).triangles


def surface_map(path: Path, elements, values: np.ndarray, title: str, label: str, medial_direction=None,
                triangles=None) -> Path:
    """The values over the surface seen along its mean normal; medial to the left where known.
    triangles: map_triangles of these elements, if found already."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.tri import Triangulation
    (horizontal, vertical), (xlabel, ylabel) = _map_plane(elements, medial_direction)
    figure, ax = plt.subplots(figsize=(7, 5), dpi=110)
    shade = ax.tripcolor(Triangulation(horizontal, vertical, triangles), values, shading='gouraud', cmap='turbo')
    ax.set_aspect('equal')
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    figure.colorbar(shade, ax=ax, label=label, fraction=0.05, pad=0.03)
    figure.subplots_adjust(**MAP_MARGINS)
    _save(figure, path)
    return path


def _map_plane(elements, medial_direction=None) -> tuple:
    """((horizontal, vertical) of each element centre on the map plane, (x label, y label))."""
    axis = elements.normals.T @ elements.areas_mm2
    axis /= np.linalg.norm(axis)
    if medial_direction is not None:
        across = -(np.asarray(medial_direction, float) - (np.asarray(medial_direction, float) @ axis) * axis)
        across /= np.linalg.norm(across)
        along = np.cross(axis, across)
        xlabel, ylabel = 'medial  <-  mm  ->  lateral', _direction_label(along)
    else:
        along, across = _plane_basis(axis)
        xlabel = ylabel = 'mm'
    return (elements.centres_mm @ across, elements.centres_mm @ along), (xlabel, ylabel)


def _direction_label(direction: np.ndarray) -> str:
    """Axis label of the in-plane direction in the component frame (x anterior, y superior)."""
    names = (('posterior', 'anterior'), ('inferior', 'superior'), ('medial', 'lateral'))
    i = int(np.argmax(np.abs(direction)))
    low, high = names[i] if direction[i] > 0 else names[i][::-1]
    return f'{low}  <-  mm  ->  {high}'


def cycle_plot(path: Path, name: str, curves: dict) -> Path:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    t = np.asarray(curves['time_s'])
    percent = 100 * t / (t[-1] + (t[1] - t[0])) if len(t) > 1 else t
    figure, axes = plt.subplots(3, 1, figsize=(7, 7), dpi=110, sharex=True)
    for ax, key, label in zip(axes, ('force_n', 'contact_area_mm2', 'peak_pressure_mpa'),
                              ('contact force (N)', 'contact area (mm²)', 'peak pressure (MPa)')):
        ax.plot(percent, curves[key])
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].set_title(f'{name}: last analysed cycle')
    axes[-1].set_xlabel('% of cycle')
    figure.subplots_adjust(**CURVE_MARGINS)
    _save(figure, path)
    return path


MAP_MARGINS = {'left': 0.1, 'right': 0.9, 'bottom': 0.1, 'top': 0.93}
CURVE_MARGINS = {'left': 0.12, 'right': 0.97, 'bottom': 0.07, 'top': 0.95, 'hspace': 0.12}
"""Fixed margins where tight_layout would measure every label: it took half of each picture's time."""


PNG_COMPRESSION = 1
"""zlib level of the PNGs: at level 6 (Pillow's default) encoding took 0.13 s of a map's 0.45 s, at
level 1 0.05 s, for files a quarter larger (a smooth natural-femur map: 183 -> 227 kB)."""


def _save(figure, path: Path) -> None:
    import matplotlib.pyplot as plt
    figure.savefig(path, pil_kwargs={'compress_level': PNG_COMPRESSION})
    plt.close(figure)
