"""A run scored against a measurement, as seed 002 Table 3 scores its model (RMSE, NRMSE = RMSE
over the measured peak, Pearson r with its p-value, centre-of-pressure distance, per compartment)
and as seed 003 scores kinematics (RMS translation and rotation error).

Frames are aligned by time from each series' first frame: the run's values are interpolated
linearly at the measured frames that fall within the run's time span."""
import math

import numpy as np
from scipy import stats

from ..errors import require

QUANTITIES = {'force_n': 'force (N)', 'area_mm2': 'contact area (mm²)'}


def error_metrics(model: np.ndarray, measured: np.ndarray) -> dict:
    """RMSE, NRMSE (over max |measured|), Pearson r and p; r and p None where either is constant."""
    model, measured = np.asarray(model, float), np.asarray(measured, float)
    keep = np.isfinite(model) & np.isfinite(measured)
    model, measured = model[keep], measured[keep]
    require(len(measured) > 0, 'no frame where both the run and the measurement have a value')
    rmse = float(np.sqrt(np.mean((model - measured) ** 2)))
    peak = float(np.max(np.abs(measured)))
    out = {'frames': int(len(measured)), 'rmse': rmse, 'nrmse': rmse / peak if peak > 0 else None,
           'measured_peak': peak, 'model_mean': float(model.mean()), 'measured_mean': float(measured.mean()),
           'pearson_r': None, 'p_value': None}
    if len(measured) >= 2 and np.ptp(model) > 0 and np.ptp(measured) > 0:
        result = stats.pearsonr(model, measured)
        out['pearson_r'], out['p_value'] = float(result.statistic), float(result.pvalue)
    return out


def cop_distance(model_mm: np.ndarray, measured_mm: np.ndarray) -> dict | None:
    """Mean and largest distance between the centres of pressure (mm) where both are known."""
    distance = np.linalg.norm(np.asarray(model_mm, float) - np.asarray(measured_mm, float), axis=1)
    distance = distance[np.isfinite(distance)]
    if not len(distance):
        return None
    return {'frames': int(len(distance)), 'mean_mm': float(distance.mean()), 'max_mm': float(distance.max())}


def kinematics_rms(model_poses: np.ndarray, measured_poses: np.ndarray) -> dict:
    """RMS of the translation error (mm) and of the rotation error angle (deg) over the frames."""
    translation = np.linalg.norm(model_poses[:, :3, 3] - measured_poses[:, :3, 3], axis=1)
    relative = np.einsum('fji,fjk->fik', model_poses[:, :3, :3], measured_poses[:, :3, :3])
    cosine = np.clip((np.trace(relative, axis1=1, axis2=2) - 1) / 2, -1.0, 1.0)
    angle = np.degrees(np.arccos(cosine))
    return {'frames': int(len(translation)), 'translation_rms_mm': float(np.sqrt(np.mean(translation ** 2))),
            'rotation_rms_deg': float(np.sqrt(np.mean(angle ** 2)))}


def at_times(times_s: np.ndarray, source_times_s: np.ndarray, values: np.ndarray) -> np.ndarray:
    """values (F, ...) sampled at source_times_s, linearly interpolated at times_s."""
    values = np.asarray(values, float)
    if len(source_times_s) == 1:
        return np.repeat(values[:1], len(times_s), axis=0)
    flat = values.reshape(len(source_times_s), -1)
    columns = [np.interp(times_s, source_times_s, flat[:, j]) for j in range(flat.shape[1])]
    return np.stack(columns, axis=1).reshape((len(times_s),) + values.shape[1:])


def compare(run: dict, measured: dict) -> dict:
    """Per measured surface and group: the error metrics of each quantity, the COP distance, and
    the kinematics where the measurement has poses."""
    out = {'surfaces': {}}
    for surface, meas in measured.items():
        require(surface in run, f'the run has no surface {surface!r} (it has {sorted(run)})')
        model = run[surface]
        span = model['time_s'][-1] if len(model['time_s']) > 1 else math.inf
        keep = meas['time_s'] <= span + 1e-9
        require(keep.any(), f'{surface}: no measured frame within the run\'s {span} s')
        times = meas['time_s'][keep]
        entry = {'frames': int(keep.sum()), 'groups': {}}
        entry['not_in_run'] = sorted(set(meas['groups']) - set(model['groups']))
        require(set(meas['groups']) & set(model['groups']),
                f'{surface}: no measured compartment {sorted(meas["groups"])} is in the run {sorted(model["groups"])}')
        for group, values in meas['groups'].items():
            if group not in model['groups']:
                continue
            ours = model['groups'][group]
            scores = {q: error_metrics(at_times(times, model['time_s'], ours[q]), values[q][keep])
                      for q in QUANTITIES}
            scores['cop_distance'] = cop_distance(at_times(times, model['time_s'], ours['cop_mm']),
                                                  values['cop_mm'][keep])
            entry['groups'][group] = scores
        if meas.get('pose') is not None and model.get('pose') is not None:
            entry['kinematics'] = kinematics_rms(_poses_at(times, model), meas['pose'][keep])
        out['surfaces'][surface] = entry
    return out


def _poses_at(times_s, series) -> np.ndarray:
    """The run's pose at the frame nearest each time (poses are not interpolated entrywise)."""
    index = np.abs(series['time_s'][None, :] - np.asarray(times_s)[:, None]).argmin(axis=1)
    return series['pose'][index]


def to_markdown(result: dict) -> str:
    """Seed 002 Table 3's layout: per surface and compartment, each quantity's scores."""
    lines = ['| surface | compartment | quantity | RMSE | NRMSE | Pearson r | p | COP distance mean / max (mm) |',
             '|---|---|---|---|---|---|---|---|']
    for surface, entry in result['surfaces'].items():
        for group, scores in entry['groups'].items():
            cop = scores['cop_distance']
            cop_text = f'{cop["mean_mm"]:.2f} / {cop["max_mm"]:.2f}' if cop else 'not measured'
            for key, label in QUANTITIES.items():
                s = scores[key]
                lines.append(f'| {surface} | {group} | {label} | {s["rmse"]:.4g} | {_number(s["nrmse"], ".3f")} | '
                             f'{_number(s["pearson_r"], ".3f")} | {_number(s["p_value"], ".3g")} | {cop_text} |')
        if 'kinematics' in entry:
            k = entry['kinematics']
            lines += ['', f'{surface} kinematics RMS over {k["frames"]} frames: translation '
                          f'{k["translation_rms_mm"]:.3f} mm, rotation {k["rotation_rms_deg"]:.3f} deg']
    lines += ['', 'r and p: none where a series is constant (a static test); NRMSE = RMSE / measured peak.']
    return '\n'.join(lines) + '\n'


def _number(value, spec: str) -> str:
    return '-' if value is None else format(value, spec)
