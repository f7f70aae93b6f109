"""The sweep table, shaped like seed 000's Figures 6-7: per varied parameter and value, each
surface's result and its change from the nominal run, absolute and relative."""
import csv
import io
import math
from pathlib import Path

from . import store
from .plan import NOMINAL, Run

QUANTITIES = {  # summary key: (heading, unit)
    'max_damage_mm': ('max damage', 'mm'),
    'max_wear_depth_mm': ('max wear depth', 'mm'),
    'damaged_area_mm2': ('damaged area', 'mm²'),
    'wear_volume_mm3': ('wear volume', 'mm³'),
}
COLUMNS = ['run', 'parameter', 'value', 'surface', 'quantity', 'result', 'nominal', 'change', 'change_percent']


def rows(runs: list[Run], out: Path) -> list[dict]:
    """One row per run (finished ones), surface and quantity; the nominal run must be finished."""
    summaries = {r.name: store.read_summary(out, r.name) for r in runs if store.finished(out, r.name)}
    nominal = summaries.get(NOMINAL)
    if nominal is None:
        return []
    table = []
    for run in runs:
        summary = summaries.get(run.name)
        if summary is None:
            continue
        for surface, values in summary['surfaces'].items():
            for key in QUANTITIES:
                result, reference = values[key], nominal['surfaces'][surface][key]
                change = result - reference
                table.append({'run': run.name, 'parameter': run.parameter, 'value': run.value, 'surface': surface,
                              'quantity': key, 'result': result, 'nominal': reference, 'change': change,
                              'change_percent': 100 * change / reference if reference else math.nan})
    return table


def to_csv(table: list[dict]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, COLUMNS, lineterminator='\n')
    writer.writeheader()
    for row in table:
        writer.writerow({k: (f'{v:.6g}' if isinstance(v, float) else v) for k, v in row.items()})
    return buffer.getvalue()


def to_markdown(table: list[dict]) -> str:
    """One table per surface: a row per run, per quantity its result (change, change %)."""
    parts = []
    for surface in dict.fromkeys(r['surface'] for r in table):
        head = ['parameter', 'value'] + [f'{QUANTITIES[k][0]} ({QUANTITIES[k][1]})' for k in QUANTITIES]
        lines = [f'### {surface}', '', '| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
        for run in dict.fromkeys(r['run'] for r in table if r['surface'] == surface):
            cells = {r['quantity']: r for r in table if r['surface'] == surface and r['run'] == run}
            first = next(iter(cells.values()))
            lines.append('| ' + ' | '.join([first['parameter'], first['value'] or '-']
                                           + [_cell(cells[k]) for k in QUANTITIES]) + ' |')
        parts.append('\n'.join(lines))
    return '\n\n'.join(parts) + '\n'


def _cell(row: dict) -> str:
    if row['run'] == NOMINAL:
        return f'{row["result"]:.4g}'
    percent = '' if math.isnan(row['change_percent']) else f', {row["change_percent"]:+.1f} %'
    return f'{row["result"]:.4g} ({row["change"]:+.3g}{percent})'


def write_tables(table: list[dict], out: Path) -> list[Path]:
    paths = [Path(out) / 'sweep_table.csv', Path(out) / 'sweep_table.md']
    for path, text in zip(paths, (to_csv(table), to_markdown(table))):
        partial = path.with_name(path.name + '.partial')
        partial.write_text(text)
        partial.replace(path)
    return paths
