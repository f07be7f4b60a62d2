"""
launch/turtle_kick.launch.py against setup.py, config/ and package.xml, without ``launch``.

``launch`` and ``launch_ros`` come with a ROS install, not from PyPI, so the file is read with
``ast``: what it names must be what the package installs.
"""
import ast
from glob import glob
import os
import xml.etree.ElementTree as ElementTree

from conftest import REPO
import pytest

LAUNCH = REPO / 'launch' / 'turtle_kick.launch.py'


def _constants(tree: ast.Module) -> dict:
    """Return the module-level ``NAME = <literal>`` assignments of ``tree``."""
    return {node.targets[0].id: ast.literal_eval(node.value) for node in tree.body
            if isinstance(node, ast.Assign) and len(node.targets) == 1
            and isinstance(node.targets[0], ast.Name) and _is_literal(node.value)}


def _is_literal(node) -> bool:
    try:
        ast.literal_eval(node)
    except ValueError:
        return False
    return True


def _setup_keywords() -> dict:
    """Return the keyword arguments of setup.py's ``setup(...)``, evaluated in the repository."""
    tree = ast.parse((REPO / 'setup.py').read_text())
    call = next(node for node in ast.walk(tree) if isinstance(node, ast.Call)
                and getattr(node.func, 'id', None) == 'setup')
    names = {'PACKAGE': _constants(tree)['PACKAGE'], 'glob': glob, 'sorted': sorted}
    cwd = os.getcwd()
    os.chdir(REPO)
    try:
        return {keyword.arg: eval(compile(ast.Expression(keyword.value), 'setup.py', 'eval'),
                                  {'__builtins__': {}}, names)
                for keyword in call.keywords
                if keyword.arg in ('name', 'data_files', 'entry_points')}
    finally:
        os.chdir(cwd)


@pytest.fixture(scope='module')
def launch_file():
    tree = ast.parse(LAUNCH.read_text())
    return tree, _constants(tree)


def test_each_executable_is_a_console_script_with_a_shipped_parameter_file(launch_file):
    _, constants = launch_file
    scripts = {entry.split('=')[0].strip()
               for entry in _setup_keywords()['entry_points']['console_scripts']}
    assert set(constants['NODES']) == {'kick_planner', 'kicker_sim'}
    assert set(constants['OPPONENTS']) == {'opponents_sim'}
    for executable, params_file in {**constants['NODES'], **constants['OPPONENTS']}.items():
        assert executable in scripts, f'{executable} is no console_script of setup.py'
        assert (REPO / 'config' / params_file).is_file(), f'config/{params_file} is missing'


def test_the_nodes_are_of_this_package_and_read_its_share_directory(launch_file):
    tree, constants = launch_file
    name = ElementTree.parse(REPO / 'package.xml').getroot().findtext('name')
    assert constants['PACKAGE'] == name == _setup_keywords()['name']
    calls = [node for node in ast.walk(tree) if isinstance(node, ast.Call)]
    nodes = [call for call in calls if getattr(call.func, 'id', None) == 'Node']
    assert nodes and all({k.arg: getattr(k.value, 'id', None) for k in call.keywords}['package']
                         == 'PACKAGE' for call in nodes)
    shares = [call for call in calls
              if getattr(call.func, 'id', None) == 'get_package_share_directory']
    assert [getattr(call.args[0], 'id', None) for call in shares] == ['PACKAGE']


def test_a_namespace_argument_is_declared(launch_file):
    tree, _ = launch_file
    declared = [call.args[0].value for call in ast.walk(tree) if isinstance(call, ast.Call)
                and getattr(call.func, 'id', None) == 'DeclareLaunchArgument']
    assert declared == ['namespace', 'opponents']


def test_setup_installs_the_launch_directory():
    installed = dict(_setup_keywords()['data_files'])
    assert installed.get('share/turtle_kick/launch') == ['launch/turtle_kick.launch.py']


def test_package_xml_depends_on_what_the_launch_file_imports():
    depends = {element.text for element in ElementTree.parse(REPO / 'package.xml').getroot()
               .iter('exec_depend')}
    imported = {node.module.split('.')[0] for node in ast.parse(LAUNCH.read_text()).body
                if isinstance(node, ast.ImportFrom)}
    assert imported == {'ament_index_python', 'launch', 'launch_ros'}
    assert imported <= depends
