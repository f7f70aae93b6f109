"""Which runs a sweep makes: the nominal run, then each --vary value alone (one at a time, as
seed 000 varies one pose parameter at a time) or every combination (grid).

Every run's parameters are checked here, before any work starts, so that a misspelt name or a
value out of range is refused at once rather than after hours of the other runs."""
import itertools
import re
from dataclasses import dataclass, fields

from ..errors import InputError, require
from ..run.pipeline import PipelineConfig

NOMINAL = 'nominal'
NOT_VARIED = ('contact_workers',)   # a setting of the machine, not of the study: results do not depend on it


@dataclass(frozen=True)
class Run:
    name: str             # its folder in the sweep's DIR
    changes: tuple        # ((parameter, value), ...) from the nominal
    parameter: str        # for the table: the varied parameter(s), or 'nominal'
    value: str


def parse_vary(items: list[str]) -> dict[str, list]:
    """['E=1.0,2.0', ...] -> {name: [typed values]}, typed as PipelineConfig types the name."""
    kinds = {f.name: type(f.default) for f in fields(PipelineConfig)}
    out = {}
    for item in items:
        name, sep, text = item.partition('=')
        name = name.strip()
        require(sep and text.strip(), f'--vary {item!r}: expected NAME=VALUE[,VALUE...]')
        require(name in kinds and name not in NOT_VARIED,
                f'--vary {item!r}: unknown parameter {name!r}; known: {sorted(set(kinds) - set(NOT_VARIED))}')
        require(name not in out, f'--vary {name} given twice')
        out[name] = [_typed(name, kinds[name], v.strip()) for v in text.split(',')]
    require(out, 'give at least one --vary NAME=VALUE[,VALUE...]')
    return out


def _typed(name: str, kind: type, text: str):
    try:
        return kind(text)
    except ValueError:
        raise InputError(f'--vary {name}: {text!r} is not a {kind.__name__}') from None


def plan(base: dict, vary: dict[str, list], grid: bool = False) -> list[Run]:
    """The nominal run first, then the varied ones; a run equal to one already planned is dropped."""
    nominal = PipelineConfig.from_mapping(base)
    combos = ([dict(zip(vary, values)) for values in itertools.product(*vary.values())] if grid
              else [{name: value} for name, values in vary.items() for value in values])
    runs, seen = [Run(NOMINAL, (), NOMINAL, '')], {_key(nominal)}
    for combo in combos:
        config = PipelineConfig.from_mapping({**base, **combo})
        if _key(config) in seen:
            continue
        seen.add(_key(config))
        changes = tuple((name, value) for name, value in combo.items() if getattr(nominal, name) != value)
        runs.append(Run(run_name(changes), changes, ', '.join(n for n, _ in changes),
                        ', '.join(_text(v) for _, v in changes)))
    return runs


def _key(config: PipelineConfig) -> tuple:
    return tuple(getattr(config, f.name) for f in fields(config) if f.name not in NOT_VARIED)


def run_name(changes) -> str:
    """A folder name that says the run's values: 'pose_offset_x_mm=-1__modulus_mpa=2'."""
    if not changes:
        return NOMINAL
    return '__'.join(f'{name}={re.sub(r"[^A-Za-z0-9.+-]", "_", _text(value))}' for name, value in changes)


def _text(value) -> str:
    return f'{value:g}' if isinstance(value, float) else str(value)
