"""A run over a bag: the replay pipeline, the contact worker pool, the cycle's shared file, the report.

The names below are loaded on first use, not at import: a spawned contact worker imports
run.parallel first, and should not import the engines before it has lowered its priority.
"""
from importlib import import_module

_API = {'ContactPool': 'parallel', 'Outcome': 'pipeline', 'PipelineConfig': 'pipeline', 'build_joint': 'pipeline',
        'simulate_bag': 'pipeline', 'write_outputs': 'report'}
__all__ = sorted(_API)


def __getattr__(name: str):
    if name not in _API:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    return getattr(import_module(f'.{_API[name]}', __name__), name)
