"""CSV tables of recordings: header names with units, numeric rows, `# key: value` directives.

A column's unit comes from its header (`flexion [deg]`, `flexion (deg)`) or from an option;
values are converted to SI. Every refusal names the file, the row (line number) and the column.
"""
import csv
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import InputError, require

UNITS = {  # unit -> (quantity, factor to SI)
    's': ('time', 1.0), 'ms': ('time', 1e-3),
    'm': ('length', 1.0), 'mm': ('length', 1e-3), 'cm': ('length', 1e-2), 'um': ('length', 1e-6),
    'rad': ('angle', 1.0), 'deg': ('angle', np.pi / 180.0),
    'N': ('force', 1.0), 'kN': ('force', 1e3), 'lbf': ('force', 4.4482216152605),
    'N m': ('torque', 1.0), 'N*m': ('torque', 1.0), 'Nm': ('torque', 1.0), 'N mm': ('torque', 1e-3),
    'N*mm': ('torque', 1e-3), 'Nmm': ('torque', 1e-3),
}
SI = {'time': 's', 'length': 'm', 'angle': 'rad', 'force': 'N', 'torque': 'N m'}
LABEL = re.compile(r'^\s*(.*?)\s*(?:\[([^\]]*)\]|\(([^)]*)\))\s*$')


@dataclass(frozen=True)
class Table:
    path: Path
    names: list[str]  # column names without units
    units: dict[str, str]  # column -> unit given in the header
    rows: np.ndarray  # (N, columns), as written
    directives: dict[str, str]
    line_numbers: np.ndarray  # of each row in the file, 1-based

    def values(self, name: str) -> np.ndarray:
        """One column as written."""
        require(name in self.names, f'{self.path}: missing column {name!r} (columns: {", ".join(self.names)})')
        return self.rows[:, self.names.index(name)]

    def column(self, name: str, unit: str | None, quantity: str | None = None) -> np.ndarray:
        """One column in SI; the unit from the option, else from the header."""
        values = self.values(name)
        unit = unit or self.units.get(name)
        require(unit is not None, f'{self.path}: column {name}: no unit (write it in the header, `{name} [unit]`, '
                'or give it as an option)')
        return values * factor(unit, quantity, f'{self.path}: column {name}')

    def increasing(self, times: np.ndarray, name: str) -> None:
        steps = np.flatnonzero(np.diff(times) <= 0)
        require(steps.size == 0, f'{self.path}: row {int(self.line_numbers[steps[0] + 1]) if steps.size else 0}, '
                f'column {name}: time does not increase')


def factor(unit: str, quantity: str | None, where: str) -> float:
    """SI factor of a unit, refusing an unknown one or one of the wrong quantity."""
    require(unit in UNITS, f'{where}: unknown unit {unit!r} (known: {", ".join(UNITS)})')
    kind, scale = UNITS[unit]
    require(quantity is None or kind == quantity, f'{where}: unit {unit} is a {kind}, a {quantity} is needed')
    return scale


def quantity_of(unit: str, where: str) -> str:
    factor(unit, None, where)
    return UNITS[unit][0]


def _split_label(label: str) -> tuple[str, str | None]:
    match = LABEL.match(label)
    if match is None:
        return label.strip(), None
    return match.group(1), (match.group(2) or match.group(3)).strip()


def _number(text: str, path: Path, line: int, column: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InputError(f'{path}: row {line}, column {column}: not a number: {text.strip()!r}') from None
    require(np.isfinite(value), f'{path}: row {line}, column {column}: not finite: {text.strip()!r}')
    return value


def read_table(path) -> Table:
    """Read a CSV (comma, semicolon or tab separated); `#` lines before the header are directives."""
    path = Path(path)
    require(path.is_file(), f'{path}: no such file')
    lines = path.read_text().splitlines()
    directives, start = {}, 0
    while start < len(lines) and (lines[start].startswith('#') or not lines[start].strip()):
        key, _, value = lines[start].lstrip('#').partition(':')
        if value:
            directives[key.strip().lower()] = value.strip()
        start += 1
    require(start < len(lines), f'{path}: no header line')
    dialect = csv.Sniffer().sniff(lines[start], delimiters=',;\t')
    labels = [_split_label(label) for label in next(csv.reader([lines[start]], dialect))]
    names = [name for name, _ in labels]
    require(len(set(names)) == len(names), f'{path}: a column name appears twice in the header')
    rows, numbers = [], []
    for offset, fields in enumerate(csv.reader(lines[start + 1:], dialect)):
        line = start + 2 + offset
        if not fields or not ''.join(fields).strip():
            continue
        require(len(fields) == len(names), f'{path}: row {line} has {len(fields)} values, the header {len(names)}')
        rows.append([_number(text, path, line, name) for text, name in zip(fields, names)])
        numbers.append(line)
    require(len(rows) > 0, f'{path}: no rows')
    return Table(path, names, {n: u for n, u in labels if u}, np.array(rows), directives, np.array(numbers))
