"""Test-wide setup. DDS stays on this machine and on a private domain, set before rclpy loads."""
import os
from pathlib import Path
import sys
import tempfile

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
# Each pytest-xdist worker (gw0, gw1, ...; one worker without xdist) has a block of four
# domains from the base: its tests', its demos', its node bench's and a spare (a second demo
# side by side). Two suites side by side need bases at least 4 x their workers apart.
_WORKER = int(os.environ.get('PYTEST_XDIST_WORKER', 'gw0')[2:] or 0)
_BASE = int(os.environ.get('TURTLE_KICK_TEST_DOMAIN_ID', 1 + os.getpid() % 100))
_DOMAINS = [str((_BASE - 1 + 4 * _WORKER + i) % 100 + 1) for i in range(4)]
for _name, _domain in zip(('ROS_DOMAIN_ID', 'TURTLE_KICK_DEMO_DOMAIN_ID',
                           'TURTLE_KICK_BENCH_DOMAIN_ID', 'TURTLE_KICK_TEST_SPARE_DOMAIN_ID'),
                          _DOMAINS):
    os.environ[_name] = _domain
os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='turtle_kick_roslog_'))
# Learned corrections (kick_planner's default learn:=true) stay in the test run's own ROS home.
os.environ['ROS_HOME'] = tempfile.mkdtemp(prefix='turtle_kick_roshome_')

import pytest  # noqa: E402

REPO = Path(__file__).resolve().parent.parent


class CliRunner:
    """
    Run the ``turtle-kick`` command line; each call returns a ``subprocess.CompletedProcess``.

    A call runs ``turtle_kick.cli.main`` in this process (the imports are paid once, not per
    call) with its own stdout and stderr, Python's default warning filters (a warning is a line on
    stderr, as in a fresh interpreter) and an uncaught exception as exit code 1 with its
    traceback on stderr. :meth:`subprocess` runs ``python -m turtle_kick`` for real: for the
    commands that start rclpy or set up DDS (the demo, ``bench --section nodes``) and for the
    entry point itself.
    """

    def __call__(self, *args, check=False):
        import contextlib
        import io
        import subprocess
        import traceback
        import warnings

        from turtle_kick.cli import main
        argv = [str(arg) for arg in args]
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), \
                warnings.catch_warnings():
            warnings.resetwarnings()
            warnings.simplefilter('default')
            for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning,
                             ResourceWarning):
                warnings.simplefilter('ignore', category)
            warnings.showwarning = _warning_to_stderr
            try:
                code = main(argv)
            except SystemExit as exit_:
                code = exit_.code if isinstance(exit_.code, int) else int(exit_.code is not None)
                if isinstance(exit_.code, str):
                    sys.stderr.write(exit_.code + '\n')
            except Exception:
                traceback.print_exc()
                code = 1
        result = subprocess.CompletedProcess(['turtle-kick', *argv], code, out.getvalue(),
                                             err.getvalue())
        if check:
            result.check_returncode()
        return result

    @staticmethod
    def subprocess(*args, check=False):
        """Run ``python -m turtle_kick ARGS`` in a subprocess."""
        import subprocess
        return subprocess.run([sys.executable, '-m', 'turtle_kick', *map(str, args)],
                              capture_output=True, text=True, timeout=120, check=check)


def _warning_to_stderr(message, category, filename, lineno, file=None, line=None):
    import warnings
    sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


@pytest.fixture
def run_cli():
    """Return the ``turtle-kick`` command line, run in this process (:class:`CliRunner`)."""
    return CliRunner()


#: The test modules that start nodes or exchange messages over DDS (the slow tier).
ROS_MODULES = ('test_nodes_', 'test_demo', 'test_install', 'test_calibration_round_trip')


def pytest_configure(config):
    """Register the markers (ament_lint's own plugin registers ``linter`` on a ROS install)."""
    config.addinivalue_line('markers', 'linter: a ROS code-style check (ament_flake8, pep257)')
    config.addinivalue_line('markers', 'ros: starts nodes or talks over DDS (the DDS tier; '
                            '-m "not ros" runs everything else)')
    config.addinivalue_line('markers', 'slow: takes seconds (every ros test, the calibration '
                            'and learning runs over many estimated flights, the integrated plane '
                            'crossing, the moving solvers against the fixed point); the fast '
                            'tier is -m "not slow", the whole suite runs them all')


def pytest_collection_modifyitems(config, items):
    """
    Mark every test of a module that starts nodes or talks over DDS ``ros`` and ``slow``.

    Those modules run first, each as a whole (stable order): they are the long ones and mostly
    wait on real-time shots, so that pytest-xdist's workers (one module at a time, ``--dist
    loadfile``) fill the rest of the time with the others and end together.
    """
    for item in items:
        if item.module.__name__.startswith(ROS_MODULES):
            item.add_marker(pytest.mark.ros)
            item.add_marker(pytest.mark.slow)
    items.sort(key=lambda item: item.get_closest_marker('ros') is None)
