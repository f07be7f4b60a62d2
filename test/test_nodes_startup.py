"""
Check that starting and stopping a node executable never ends in a traceback.

Bad ROS arguments give one line and exit code 2; a SIGINT or SIGTERM at any moment of the
start (importing, constructing, spinning) gives exit code 0.
"""
import signal
import subprocess
import threading
import time

import pytest
from turtle_kick.nodes.processes import node_executable
from turtle_kick.nodes.runtime_parameters import PLANNER_TUNABLE


def run(tmp_path, *args):
    return subprocess.run([node_executable('kick_planner'), *args], capture_output=True,
                          text=True, timeout=60, cwd=tmp_path)


@pytest.mark.parametrize('args, words', [
    (['--params-file', '/nonexistent.yaml'], '/nonexistent.yaml'),
    (['--params-file', 'broken.yaml'], 'broken.yaml'),
    (['-p', 'frame_id:='], 'frame_id:='),
    (['-p', 'ball_file:=binary.yaml'], 'binary.yaml: cannot read'),
], ids=['missing params file', 'broken yaml', 'empty -p value', 'binary ball file'])
def test_bad_ros_arguments_give_one_line_and_exit_2(tmp_path, args, words):
    (tmp_path / 'broken.yaml').write_text('a: [b\n')
    (tmp_path / 'binary.yaml').write_bytes(bytes(range(128, 256)))
    out = run(tmp_path, '--ros-args', *args)
    lines = [line for line in (out.stdout + out.stderr).splitlines() if line.strip()]
    assert out.returncode == 2, lines
    assert len(lines) == 1 and 'cannot start' in lines[0] and words in lines[0], lines


def test_help_labels_the_runtime_parameters_tunable_and_the_others_read_only(tmp_path):
    out = run(tmp_path, '--help')
    assert out.returncode == 0, out.stderr
    labels = {line.split()[0]: line for line in out.stdout.splitlines()
              if line.startswith('  ') and '(default ' in line}
    tunable = {name for name, line in labels.items() if '(tunable at runtime)' in line}
    assert tunable == PLANNER_TUNABLE
    assert all('(read-only: restart to change)' in labels[name]
               for name in set(labels) - tunable), labels


def start_planners(cwd, count: int = 2):
    """Start ``count`` kick_planner processes at once; return [(process, its start time)]."""
    started = []
    for _ in range(count):
        process = subprocess.Popen([node_executable('kick_planner')], stdout=subprocess.PIPE,
                                   stderr=subprocess.STDOUT, text=True, cwd=cwd)
        started.append((process, time.monotonic()))
    return started


@pytest.fixture(scope='module')
def ready(tmp_path_factory) -> float:
    """
    Return how long kick_planner takes here from its start to its ready line [s].

    Two start at once, as the tests start them (one core each on two, if nothing else runs).
    """
    times = []

    def wait_ready(process, began):
        for line in process.stdout:
            if ']: ready:' in line:
                times.append(time.monotonic() - began)
                return

    started = start_planners(tmp_path_factory.mktemp('ready'))
    readers = [threading.Thread(target=wait_ready, args=pair) for pair in started]
    for reader in readers:
        reader.start()
    for reader in readers:
        reader.join(timeout=60)
    for process, _ in started:
        process.send_signal(signal.SIGINT)
        process.communicate(timeout=60)
    assert len(times) == 2
    return sum(times) / 2


#: When the signal comes, as a fraction of the time to the ready line: importing the modules
#: (numpy, scipy, rclpy) takes the first half or so, constructing the node the rest. The
#: planners start two at a time, each signalled at its own moment.
MOMENTS = (0.3, 0.5, 0.6, 0.7, 0.75, 0.8, 0.85, 0.9)


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM, signal.SIGHUP],
                         ids=['SIGINT', 'SIGTERM', 'SIGHUP'])
def test_a_stop_signal_during_the_start_exits_0_without_a_traceback(tmp_path, ready, signum):
    for moments in zip(MOMENTS[0::2], MOMENTS[1::2]):
        started = start_planners(tmp_path)
        for moment, (process, began) in zip(moments, started):
            # the moment of the signal is the point of the test
            time.sleep(max(began + moment * ready - time.monotonic(), 0.0))
            process.send_signal(signum)
        for moment, (process, _) in zip(moments, started):
            output, _ = process.communicate(timeout=60)
            where = f'signal at {moment:g} of {ready:.2f} s'
            assert process.returncode == 0, f'{where}: {output}'
            assert 'Traceback' not in output, f'{where}: {output}'
            assert len(output.strip().splitlines()) <= 3, f'{where}: {output}'
