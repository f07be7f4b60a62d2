"""
The architecture contract (doc/design.md): imports only go down the layers, and the model is pure.

Every module under ``turtle_kick/`` is parsed with :mod:`ast`; each of its ``turtle_kick``
imports (absolute or relative, at module level or inside a function) must go to its own layer
or a lower one. ``turtle_kick/model`` imports only numpy, scipy, the standard library and
itself. A finding names the file, the line and the import.
"""
import ast
from pathlib import Path
import re
import subprocess
import sys

PACKAGE = Path(__file__).resolve().parent.parent / 'turtle_kick'
#: Layer of each folder of the package, lowest first (bench and cli share the top).
LAYERS = {'model': 1, 'files': 2, 'app': 3, 'analysis': 4, 'nodes': 5, 'demo': 6,
          'bench': 7, 'cli': 7}
#: The modules that stay at the package root: the package itself and ``python -m turtle_kick``.
ROOT_MODULES = {'__init__.py': 0, '__main__.py': max(LAYERS.values()) + 1}
MODEL_IMPORTS = {'numpy', 'scipy'}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix('').parts
    return '.'.join(parts[:-1] if parts[-1] == '__init__' else parts)


def imports(path: Path):
    """Yield (line, imported module) for every import in the file, relative ones resolved."""
    package = module_name(path).split('.')
    if path.name != '__init__.py':
        package = package[:-1]
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ''
            if node.level:
                base = '.'.join(package[:len(package) - node.level + 1] + ([base] if base else []))
            for alias in node.names:
                # ``from turtle_kick import x``: the layer is that of x.
                yield node.lineno, f'{base}.{alias.name}' if base == 'turtle_kick' else base


def layer(module: str):
    """Return the layer of a ``turtle_kick`` module (None for an unknown folder)."""
    parts = module.split('.')
    return 0 if len(parts) == 1 else LAYERS.get(parts[1])


def modules():
    return sorted(PACKAGE.rglob('*.py'))


def where(path: Path, line: int) -> str:
    return f'{path.relative_to(PACKAGE.parent)}:{line}'


def test_every_module_is_in_a_layer():
    """No module at the package root but __init__ and __main__, and no folder without a layer."""
    findings = [f'{where(path, 1)}: not in a layer folder ({", ".join(LAYERS)})'
                for path in modules()
                if (path.parent == PACKAGE and path.name not in ROOT_MODULES)
                or (path.parent != PACKAGE and layer(module_name(path)) is None)]
    assert not findings, '\n'.join(findings)


def test_each_layer_folder_names_its_layer():
    """The docstring of each layer's ``__init__.py`` names it: ``Layer N``."""
    findings = []
    for name, number in LAYERS.items():
        init = PACKAGE / name / '__init__.py'
        doc = ast.get_docstring(ast.parse(init.read_text())) if init.is_file() else None
        if not re.search(rf'\bLayer {number}\b', doc or ''):
            findings.append(f'{where(init, 1)}: docstring does not name "Layer {number}"')
    assert not findings, '\n'.join(findings)


def test_imports_go_down_the_layers():
    """A module imports from its own layer or a lower one (model < files < ... < bench, cli)."""
    findings = []
    for path in modules():
        name = module_name(path)
        own = ROOT_MODULES.get(path.name) if path.parent == PACKAGE else layer(name)
        for line, target in imports(path):
            if target.split('.')[0] != 'turtle_kick':
                continue
            theirs = layer(target)
            if theirs is None or (own is not None and theirs > own):
                findings.append(f'{where(path, line)}: imports {target} (layer {theirs}) '
                                f'from layer {own}')
    assert not findings, 'imports against the layer order:\n' + '\n'.join(findings)


def test_model_imports_only_numpy_scipy_and_itself():
    """``turtle_kick/model`` stays free of ROS, YAML and plotting: it is the paper's physics."""
    findings = []
    for path in sorted((PACKAGE / 'model').rglob('*.py')):
        for line, target in imports(path):
            top = target.split('.')[0]
            allowed = (top in MODEL_IMPORTS or top in sys.stdlib_module_names
                       or target == 'turtle_kick.model' or target.startswith('turtle_kick.model.'))
            if not allowed:
                findings.append(f'{where(path, line)}: imports {target}')
    assert not findings, 'model/ imports beyond numpy and scipy:\n' + '\n'.join(findings)


def test_plotting_only_in_analysis_and_above():
    """Plots (matplotlib) are drawn by the analysis layer and the ones above it, never below."""
    findings = [f'{where(path, line)}: imports {target}'
                for path in modules()
                if path.parent != PACKAGE and layer(module_name(path)) < LAYERS['analysis']
                for line, target in imports(path) if target.split('.')[0] == 'matplotlib']
    assert not findings, 'plots below the analysis layer:\n' + '\n'.join(findings)


def test_a_planner_that_does_not_log_shots_does_not_load_the_bag_format():
    # Start-up time of every kick_planner: rosbags is loaded only by a ShotLogger.
    code = ('import sys; import turtle_kick.nodes.kick_planner; '
            "print(sorted(name for name in sys.modules if name.split('.')[0] == 'rosbags'))")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True, timeout=120)
    assert out.stdout.strip() == '[]', out.stdout


def test_a_node_starts_without_scipys_heavy_modules():
    # Start-up time of every node: scipy.integrate, .optimize and .stats take ~1 s to load.
    code = ('import sys; import turtle_kick.nodes.kick_planner, turtle_kick.nodes.kicker_sim; '
            "print(sorted(name for name in ('scipy.integrate', 'scipy.optimize', 'scipy.stats') "
            'if name in sys.modules))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True, timeout=120)
    assert out.stdout.strip() == '[]', out.stdout
