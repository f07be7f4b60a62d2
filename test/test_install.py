"""
Test that the package installs as ROS expects.

Colcon build + the ``ros2 run`` lookup, and a plain (non-editable) pip install that finds its
config outside the source tree.
"""
import os
from pathlib import Path
import shutil
import subprocess
import sys
import sysconfig

from conftest import REPO
import pytest
from turtle_kick.nodes.processes import NodeProcess

SOURCES = ('package.xml', 'setup.py', 'setup.cfg', 'pyproject.toml', 'resource', 'turtle_kick',
           'config', 'launch', 'README.md')
EXECUTABLES = ('turtle-kick', 'kick_planner', 'kicker_sim', 'opponents_sim')
NODES = ('kick_planner', 'kicker_sim', 'opponents_sim')


def copy_sources(destination: Path) -> Path:
    destination.mkdir(parents=True)
    for name in SOURCES:
        source = REPO / name
        if source.is_dir():
            shutil.copytree(source, destination / name,
                            ignore=shutil.ignore_patterns('__pycache__', '*.egg-info'))
        elif source.exists():
            shutil.copy2(source, destination / name)
    return destination


def ros2_run_path(prefix_path: str, package: str, executable: str) -> Path:
    """Resolve an executable the way ``ros2 run`` does (ament_index_python)."""
    code = ('import sys; from ament_index_python.packages import get_package_prefix;'
            'print(get_package_prefix(sys.argv[1]))')
    prefix = subprocess.run([sys.executable, '-c', code, package], check=True, text=True,
                            capture_output=True,
                            env={**os.environ, 'AMENT_PREFIX_PATH': prefix_path}
                            ).stdout.strip()
    return Path(prefix) / 'lib' / package / executable


@pytest.fixture(scope='module')
def colcon_install(tmp_path_factory):
    colcon = Path(sys.executable).parent / 'colcon'
    if not colcon.exists():
        pytest.fail('colcon is not installed (pip install colcon-common-extensions)')
    workspace = tmp_path_factory.mktemp('ws')
    copy_sources(workspace / 'src' / 'turtle_kick')
    subprocess.run([str(colcon), 'build', '--event-handlers', 'console_direct-'], cwd=workspace,
                   check=True, capture_output=True, text=True, timeout=300)
    return workspace / 'install'


def installed_env(install: Path) -> dict:
    site = (install / 'turtle_kick' / 'lib'
            / f'python{sys.version_info.major}.{sys.version_info.minor}' / 'site-packages')
    return {**os.environ, 'AMENT_PREFIX_PATH': str(install / 'turtle_kick'),
            'PYTHONPATH': str(site)}


def test_colcon_build_installs_index_marker_package_xml_config_and_launch(colcon_install):
    share = colcon_install / 'turtle_kick' / 'share'
    assert (share / 'ament_index' / 'resource_index' / 'packages' / 'turtle_kick').is_file()
    assert (share / 'turtle_kick' / 'package.xml').is_file()
    shipped = {p.name for p in (REPO / 'config').iterdir() if p.is_file()}
    assert shipped <= {p.name for p in (share / 'turtle_kick' / 'config').iterdir()}
    assert (share / 'turtle_kick' / 'launch' / 'turtle_kick.launch.py').is_file()


@pytest.mark.parametrize('executable', EXECUTABLES)
def test_ros2_run_resolves_each_executable(colcon_install, executable, tmp_path):
    path = ros2_run_path(str(colcon_install / 'turtle_kick'), 'turtle_kick', executable)
    assert path.is_file() and os.access(path, os.X_OK)
    out = subprocess.run([str(path), '--help'], capture_output=True, text=True, timeout=60,
                         cwd=tmp_path, env=installed_env(colcon_install))
    assert out.returncode == 0, out.stderr


@pytest.mark.parametrize('node', NODES)
def test_ros2_run_starts_each_node_and_sigint_stops_it_cleanly(colcon_install, node, tmp_path):
    path = ros2_run_path(str(colcon_install / 'turtle_kick'), 'turtle_kick', node)
    env = {k: v for k, v in installed_env(colcon_install).items() if k != 'TURTLE_KICK_CONFIG_DIR'}
    process = NodeProcess(str(path), ['--ros-args', '-r', f'__ns:=/install_{node}'], env,
                          log_dir=str(tmp_path))
    process.wait_ready()
    assert process.stop() == 0, process.log()


def test_colcon_install_reads_config_from_the_share_directory(colcon_install, tmp_path):
    code = ('from turtle_kick.files.config import config_dir; import turtle_kick; '
            'print(config_dir()); print(turtle_kick.__file__)')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, check=True,
                         cwd=tmp_path, env=installed_env(colcon_install)).stdout.split()
    assert out[0] == str(colcon_install / 'turtle_kick' / 'share' / 'turtle_kick' / 'config')
    assert out[1].startswith(str(colcon_install))


def test_plain_pip_install_finds_its_config_outside_the_source_tree(tmp_path):
    source = copy_sources(tmp_path / 'src')
    venv = tmp_path / 'venv'
    subprocess.run([sys.executable, '-m', 'venv', '--without-pip', str(venv)], check=True)
    python = venv / 'bin' / 'python'
    site = Path(subprocess.run([str(python), '-c',
                                'import sysconfig; print(sysconfig.get_paths()["purelib"])'],
                               check=True, capture_output=True, text=True).stdout.strip())
    # Dependencies come from the test environment; turtle_kick itself from this install only.
    (site / 'test_environment.pth').write_text(sysconfig.get_paths()['purelib'] + '\n')
    # --ignore-installed: the test environment's own turtle_kick is visible through the .pth
    # and must not be uninstalled.
    subprocess.run([str(python), '-m', 'pip', 'install', '--no-deps', '--no-build-isolation',
                    '--ignore-installed', '--quiet', str(source)], check=True, timeout=300,
                   capture_output=True)
    shutil.rmtree(source)
    out = subprocess.run([str(venv / 'bin' / 'turtle-kick'), 'aim', '--target', '5', '0', '1',
                          '--json'],
                         capture_output=True, text=True, cwd=tmp_path,
                         env={k: v for k, v in os.environ.items()
                              if k != 'TURTLE_KICK_CONFIG_DIR'})
    assert out.returncode == 0, out.stderr
    assert '"reachable": true' in out.stdout
