"""
The documentation against the code: parameter tables, links, and no history in user docs.

The parameter tables of doc/ros.md are generated from the nodes' declared ``PARAMETERS``;
``python test/test_docs.py`` rewrites them after a parameter changed.
"""
from pathlib import Path
import re
import sys

import pytest
from turtle_kick.nodes import kick_planner, kicker_sim, opponents_sim
from turtle_kick.nodes.runtime_parameters import PLANNER_TUNABLE
import yaml

REPO = Path(__file__).resolve().parent.parent
ROS_DOC = REPO / 'doc' / 'ros.md'
DOCS = [REPO / 'README.md', REPO / 'CHANGELOG.md', *sorted((REPO / 'doc').glob('*.md'))]
USER_DOCS = [doc for doc in DOCS if doc.name != 'CHANGELOG.md']
#: node name -> (declared parameters, the names changeable at runtime)
NODES = {'kick_planner': (kick_planner.PARAMETERS, PLANNER_TUNABLE),
         'kicker_sim': (kicker_sim.PARAMETERS, frozenset()),
         'opponents_sim': (opponents_sim.PARAMETERS, frozenset())}
TABLE = re.compile(r'(<!-- parameters: (\w+) -->\n)(.*?)(<!-- /parameters -->)', re.S)
LINK = re.compile(r'\[[^\]]*\]\(([^)\s]+)\)')
REGENERATE = 'regenerate the tables with: .venv/bin/python test/test_docs.py'


def _number(value) -> str:
    return str(int(value)) if isinstance(value, int) else f'{value:.6g}'


def _default(value) -> str:
    """Return ``value`` as a parameter file writes it (a float with a decimal point)."""
    if isinstance(value, bool):
        return f'`{str(value).lower()}`'
    if isinstance(value, float):
        text = _number(value)
        return f'`{text}`' if '.' in text or 'e' in text else f'`{text}.0`'
    return f'`"{value}"`' if isinstance(value, str) else f'`{_number(value)}`'


def parameter_table(params, tunable) -> str:
    """Return the markdown table of ``params``, as doc/ros.md holds it."""
    rows = ['| parameter | default | unit | range | changes | description |',
            '|---|---|---|---|---|---|']
    for p in params:
        span = (f'{_number(p.low)} .. {_number(p.high)}' if p.low is not None
                else ', '.join(p.choices))
        unit = '' if p.unit in ('', '1') else p.unit
        changes = 'at runtime' if p.name in tunable else 'restart'
        rows.append(f'| `{p.name}` | {_default(p.default)} | {unit} | {span} | {changes} | '
                    f'{p.description} |')
    return '\n'.join(rows) + '\n'


def generated(text: str) -> str:
    """Return ``text`` with every marked parameter table regenerated."""
    def table(match):
        params, tunable = NODES[match[2]]
        return match[1] + parameter_table(params, tunable) + match[4]
    return TABLE.sub(table, text)


def test_the_parameter_tables_are_the_declared_parameters():
    text = ROS_DOC.read_text()
    assert sorted(match[2] for match in TABLE.finditer(text)) == sorted(NODES), \
        'doc/ros.md must hold one marked parameter table per node'
    assert generated(text) == text, f'the parameter tables of doc/ros.md are stale: {REGENERATE}'


@pytest.mark.parametrize('node', sorted(NODES))
def test_the_shipped_parameter_files_give_the_documented_defaults(node):
    values = yaml.safe_load((REPO / 'config' / f'{node}.yaml').read_text())
    shipped = values[f'/**/{node}']['ros__parameters']
    defaults = {p.name: p.default for p in NODES[node][0]}
    assert {name: value for name, value in shipped.items() if defaults.get(name) != value} == {}


def _anchors(doc: Path) -> set:
    """Return the anchors of the headings of ``doc``, as GitHub makes them."""
    text = re.sub(r'```.*?```', '', doc.read_text(), flags=re.S)
    return {re.sub(r'[^\w\- ]', '', heading.strip().lower()).replace(' ', '-')
            for heading in re.findall(r'^#+ (.*)$', text, re.M)}


@pytest.mark.parametrize('doc', DOCS, ids=lambda doc: doc.name)
def test_every_relative_link_points_to_a_file_and_heading(doc):
    for target in LINK.findall(doc.read_text()):
        if re.match(r'[a-z]+:', target):
            continue
        name, _, anchor = target.partition('#')
        path = (doc.parent / name).resolve() if name else doc
        assert path.exists(), f'{doc.name}: the link {target!r} points to no file'
        assert not anchor or anchor in _anchors(path), \
            f'{doc.name}: the link {target!r} points to no heading of {path.name}'


@pytest.mark.parametrize('doc', USER_DOCS, ids=lambda doc: doc.name)
def test_no_history_in_user_documentation(doc):
    text = doc.read_text()
    issues = re.findall(r'\bissues? #?\d+', text, re.I)
    dates = re.findall(r'\b(?:19|20)\d\d-\d\d-\d\d\b', text)
    assert not issues and not dates, (
        f'{doc.name} names {issues + dates}: history belongs in CHANGELOG.md')


def _code_lines():
    """(path, line number, line) of every Python and YAML file of the package, tests and config."""
    for folder in ('turtle_kick', 'test', 'config', 'launch'):
        for path in sorted((REPO / folder).rglob('*')):
            if path.suffix in ('.py', '.yaml') and path.name != 'test_docs.py':
                for number, line in enumerate(path.read_text().splitlines(), 1):
                    yield path, number, line


def test_nothing_refers_to_a_design_file_outside_the_repository():
    stale = [f'{path.relative_to(REPO)}:{number}' for path, number, line in _code_lines()
             if 'DESIGN.md' in line]
    stale += ['README.md'] if 'DESIGN.md' in (REPO / 'README.md').read_text() else []
    assert not stale, f'DESIGN.md is not in the repository (see doc/design.md): {stale}'


def test_the_code_points_to_doc_pages_not_to_issue_numbers():
    """The issue tracker is not in the repository: docstrings and comments cite doc/ instead."""
    stale = [f'{path.relative_to(REPO)}:{number}' for path, number, line in _code_lines()
             if re.search(r'\bissues? #?\d+|\(issue[ :]', line, re.I)]
    assert not stale, f'issue numbers (cite a doc/ page instead): {stale}'


def test_the_design_tree_names_every_module():
    """doc/design.md's tree of the package names each module in its folder's entry."""
    text = (REPO / 'doc' / 'design.md').read_text()
    tree = text[text.index('```\nturtle_kick/'):]
    tree = tree[:tree.index('```', 4)]
    entries = re.split(r'\n(?=\s*[\w/, ]+/\s)', tree)       # one entry per folder line
    package = REPO / 'turtle_kick'
    whole = ('bench', 'cli', 'nodes')                # folders the tree names as a whole
    missing = []
    for module in sorted(package.rglob('*.py')):
        folder = module.parent.name
        if module.parent == package or module.name == '__init__.py' or folder in whole:
            continue
        entry = next((e for e in entries if re.search(rf'\b{folder}/', e)), '')
        if not re.search(rf'\b{module.stem}\b', entry):
            missing.append(str(module.relative_to(REPO)))
    assert not missing, f'not in the tree of doc/design.md: {missing}'


if __name__ == '__main__':
    ROS_DOC.write_text(generated(ROS_DOC.read_text()))
    sys.exit(0)
