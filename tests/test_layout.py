"""The packages' plan holds: imports run one way, from the higher layers down, and never in a loop.

Every import is read from the source (function-level ones too, where the engines are imported
late on purpose), so a lazy import that would close a loop is caught like a top-level one.
"""
import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / 'src'
LAYERS = {
    # a subpackage may import its own modules and those of lower layers only
    # opensim (.osim/.mot kinematics) sits on geometry and under bagio, whose importers read OpenSim motions
    'knee_wear_core': [['errors'], ['geometry'], ['opensim'], ['bagio', 'contact'], ['wear'], ['joint'],
                       ['experiments'], ['run']],
    # live (the Foxglove server and bridge) serves what the nodes publish; the bridge is a node of its own
    'knee_sim_ros': [['allocator'], ['parameters'], ['messages'], ['nodes'], ['live'], ['commands'], ['cli']],
}


def modules(package: str) -> dict[str, Path]:
    root = SRC / package / package
    found = {}
    for path in root.rglob('*.py'):
        parts = list(path.relative_to(root.parent).with_suffix('').parts)
        if parts[-1] == '__init__':
            parts = parts[:-1]
        found['.'.join(parts)] = path
    return found


def imports_of(name: str, path: Path, known: set[str]) -> set[str]:
    """The project modules `name` imports (a name imported from a package counts as its module)."""
    package = name if path.name == '__init__.py' else name.rsplit('.', 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ''
            if node.level:
                parts = package.split('.')
                base = '.'.join(parts[:len(parts) - node.level + 1] + ([node.module] if node.module else []))
            found.add(base)
            found.update(f'{base}.{alias.name}' for alias in node.names)
    return {m for m in found if m in known and m != name}


def graph() -> dict[str, set[str]]:
    everything = {**modules('knee_wear_core'), **modules('knee_sim_ros')}
    return {name: imports_of(name, path, set(everything)) for name, path in everything.items()}


def layer(module: str) -> tuple[str, int, str] | None:
    top, *rest = module.split('.')
    if not rest:
        return None
    for rank, names in enumerate(LAYERS[top]):
        if rest[0] in names:
            return top, rank, rest[0]
    raise AssertionError(f'{module}: not in any layer of {top}; add it to LAYERS')


def test_every_module_belongs_to_a_layer():
    for module in graph():
        layer(module)


@pytest.mark.parametrize('package', sorted(LAYERS))
def test_imports_only_go_down_the_layers(package):
    wrong = []
    for module, imported in graph().items():
        here = layer(module)
        if here is None or here[0] != package:
            continue
        for other in imported:
            there = layer(other)
            if there is None or there[0] != package or there[2] == here[2]:
                continue
            if there[1] >= here[1]:
                wrong.append(f'{module} -> {other}')
    assert not wrong, 'imports up or across the layers:\n' + '\n'.join(sorted(wrong))


def test_the_physics_core_never_imports_the_ros_shell():
    wrong = [f'{m} -> {o}' for m, imported in graph().items() if m.startswith('knee_wear_core')
             for o in imported if o.startswith('knee_sim_ros')]
    assert not wrong


def test_no_module_imports_itself_through_a_loop():
    edges = {m: {o for o in imported if not _is_package_of(o, m)} for m, imported in graph().items()}
    loops = []
    state = {}

    def visit(node, path):
        state[node] = 'open'
        for nxt in sorted(edges[node]):
            if state.get(nxt) == 'open':
                loops.append(' -> '.join(path[path.index(nxt):] + [nxt]))
            elif nxt not in state:
                visit(nxt, path + [nxt])
        state[node] = 'done'

    for node in sorted(edges):
        if node not in state:
            visit(node, [node])
    assert not loops, 'import loops:\n' + '\n'.join(loops)


def _is_package_of(package: str, module: str) -> bool:
    """A module's own package __init__ runs on import; that is not the module importing it."""
    return module.startswith(package + '.')


def test_the_checker_sees_a_loop_and_an_upward_import(tmp_path, monkeypatch):
    """The checks can fail: a made-up pair of modules that import each other, one of them upwards."""
    root = tmp_path / 'knee_wear_core' / 'knee_wear_core'
    for sub in ('contact', 'run'):
        (root / sub).mkdir(parents=True)
        (root / sub / '__init__.py').write_text('')
    (root / '__init__.py').write_text('')
    (root / 'contact' / 'pair.py').write_text('from ..run import pipeline\n')
    (root / 'run' / 'pipeline.py').write_text('from ..contact.pair import x\n')
    (tmp_path / 'knee_sim_ros' / 'knee_sim_ros').mkdir(parents=True)
    (tmp_path / 'knee_sim_ros' / 'knee_sim_ros' / '__init__.py').write_text('')
    monkeypatch.setattr(__import__(__name__), 'SRC', tmp_path)
    with pytest.raises(AssertionError, match='contact.pair -> knee_wear_core.run.pipeline'):
        test_imports_only_go_down_the_layers('knee_wear_core')
    with pytest.raises(AssertionError, match='import loops'):
        test_no_module_imports_itself_through_a_loop()
