"""OpenSim storage files (.mot, .sto): a header ending in `endheader`, then a table of columns.

Coordinates are found by their name (`knee_flex_r`) or by OpenSim 4's state path
(`/jointset/knee_r/knee_flex_r/value`); angles are converted to radians where the header says
`inDegrees=yes`.
"""
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError, require


@dataclass(frozen=True)
class Motion:
    path: Path
    times_s: np.ndarray
    columns: dict[str, np.ndarray]
    in_degrees: bool

    def coordinate(self, joint: str, name: str, rotational: bool) -> np.ndarray:
        """One coordinate's values (SI: rad or m) over the motion."""
        for label in (f'/jointset/{joint}/{name}/value', name):
            if label in self.columns:
                values = self.columns[label]
                return np.radians(values) if rotational and self.in_degrees else values
        raise InputError(f'{self.path}: no column for coordinate {name} of joint {joint} '
                         f'(looked for /jointset/{joint}/{name}/value and {name})')


def _header(lines: list[str], path: Path) -> tuple[dict[str, str], int]:
    for index, line in enumerate(lines):
        if line.strip().lower() == 'endheader':
            pairs = [entry.split('=', 1) for entry in lines[:index] if '=' in entry]
            return {key.strip().lower(): value.strip() for key, value in pairs}, index + 1
    raise InputError(f'{path}: no `endheader` line: not an OpenSim storage file')


def _row(text: str, width: int, path: Path, line_number: int, labels: list[str]) -> list[float]:
    fields = text.split('\t') if '\t' in text else text.split()
    require(len(fields) == width, f'{path}: row {line_number} has {len(fields)} values, the header {width} columns')
    row = []
    for label, value in zip(labels, fields):
        try:
            row.append(float(value))
        except ValueError:
            raise InputError(f'{path}: row {line_number}, column {label}: not a number: {value!r}') from None
    return row


def read_motion(path) -> Motion:
    """Read a .mot/.sto table; refuses ragged or non-numeric rows and time that does not increase."""
    path = Path(path)
    require(path.is_file(), f'{path}: no such motion file')
    lines = path.read_text().splitlines()
    header, start = _header(lines, path)
    require(start < len(lines), f'{path}: no column labels after endheader')
    labels = lines[start].split('\t') if '\t' in lines[start] else lines[start].split()
    labels = [label.strip() for label in labels]
    require(labels[0].lower() == 'time', f'{path}: first column must be time, not {labels[0]!r}')
    rows = [_row(text, len(labels), path, start + 2 + i, labels)
            for i, text in enumerate(lines[start + 1:]) if text.strip()]
    require(len(rows) > 0, f'{path}: no rows')
    table = np.array(rows)
    bad = np.argwhere(~np.isfinite(table))
    require(bad.size == 0, f'{path}: row {start + 2 + int(bad[0, 0])}, column {labels[int(bad[0, 1])]}: '
            'not finite' if bad.size else '')
    backwards = np.flatnonzero(np.diff(table[:, 0]) <= 0)
    require(backwards.size == 0, f'{path}: row {start + 3 + int(backwards[0])}, column time: time does not '
            'increase' if backwards.size else '')
    return Motion(path, table[:, 0], {label: table[:, i] for i, label in enumerate(labels)},
                  header.get('indegrees', 'no').lower() == 'yes')
