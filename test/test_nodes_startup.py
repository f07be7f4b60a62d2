"""
Starting and stopping a node executable never ends in a traceback (issue 9): bad ROS
arguments give one line and exit code 2; a SIGINT or SIGTERM at any moment of the start
(importing, constructing, spinning) gives exit code 0.
"""
import signal
import subprocess
import time

import pytest
from turtle_kick.nodes.processes import node_executable


def run(tmp_path, *args):
    return subprocess.run([node_executable('kick_planner'), *args], capture_output=True,
                          text=True, timeout=60, cwd=tmp_path)


@pytest.mark.parametrize('args, words', [
    (['--params-file', '/nonexistent.yaml'], '/nonexistent.yaml'),
    (['--params-file', 'broken.yaml'], 'broken.yaml'),
    (['-p', 'frame_id:='], 'frame_id:='),
], ids=['missing params file', 'broken yaml', 'empty -p value'])
def test_bad_ros_arguments_give_one_line_and_exit_2(tmp_path, args, words):
    (tmp_path / 'broken.yaml').write_text('a: [b\n')
    out = run(tmp_path, '--ros-args', *args)
    lines = [line for line in (out.stdout + out.stderr).splitlines() if line.strip()]
    assert out.returncode == 2, lines
    assert len(lines) == 1 and 'cannot start' in lines[0] and words in lines[0], lines


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
@pytest.mark.parametrize('delay', [0.05, 0.2, 0.35, 0.6, 1.0])
def test_a_stop_signal_during_the_start_exits_0_without_a_traceback(tmp_path, signum, delay):
    process = subprocess.Popen([node_executable('kick_planner')], stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True, cwd=tmp_path)
    time.sleep(delay)       # the moment of the signal is the point of the test
    process.send_signal(signum)
    output, _ = process.communicate(timeout=60)
    assert process.returncode == 0, output
    assert 'Traceback' not in output and len(output.strip().splitlines()) <= 3, output
