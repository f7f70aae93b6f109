"""Per-frame contact of a run's last analysed cycle, per surface and compartment, as
contact_frames.json: what `knee-sim compare` scores against a measured bag.

The same quantities as knee-sim run's /knee_sim/contact/<surface>/summary (force, area, centre of
pressure per compartment) and /knee_sim/contact/solved_pose, in the core's units (N, mm^2, mm)."""
import json
import os
from pathlib import Path

import numpy as np

FILE = 'contact_frames.json'


def surface_frames(times_s, results) -> dict:
    """{'time_s', 'pose' (F, 4, 4, mm), groups: {total|medial|lateral: force_n, area_mm2, cop_mm}}."""
    groups = {}
    for result in results:
        for group, s in {'total': result.summary, **result.compartments}.items():
            entry = groups.setdefault(group, {'force_n': [], 'area_mm2': [], 'cop_mm': []})
            entry['force_n'].append(float(s.total_force_n))
            entry['area_mm2'].append(float(s.contact_area_mm2))
            entry['cop_mm'].append([float(c) for c in s.cop_mm])
    return {'time_s': [float(t) for t in times_s], 'pose': [np.asarray(r.pose).tolist() for r in results],
            'groups': groups}


def write_frames(out_dir, frames: dict) -> Path:
    """Atomically, NaN (no contact: no centre of pressure) as JSON null."""
    path = Path(out_dir) / FILE
    partial = path.with_name(path.name + '.partial')
    partial.write_text(json.dumps(_nulls(frames)) + '\n')
    os.replace(partial, path)
    return path


def _nulls(value):
    if isinstance(value, dict):
        return {k: _nulls(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_nulls(v) for v in value]
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value
