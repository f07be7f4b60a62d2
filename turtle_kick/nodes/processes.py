"""
Start and stop the node executables as separate processes (for the tests and the benchmark).

A node is started through its installed executable with a private environment (the caller's,
which must already hold ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE and ROS_LOG_DIR), its
output going to a log file; it is up when it has logged its ``ready`` line, and is stopped with
SIGINT as a user's Ctrl-C would.
"""
from __future__ import annotations

import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import tempfile
import time

PACKAGE = 'turtle_kick'


def node_executable(name: str) -> str:
    """
    Return the installed executable ``name``.

    That is the console script next to the interpreter (pip), else
    ``<prefix>/lib/turtle_kick/<name>``, the ament layout that ``ros2 run`` uses (colcon).
    """
    found = shutil.which(name, path=str(Path(sys.executable).parent))
    ament = Path(sys.prefix) / 'lib' / PACKAGE / name
    if found is None and ament.is_file() and os.access(ament, os.X_OK):
        found = str(ament)
    if found is None:
        raise FileNotFoundError(f'{name} is not installed (pip install -e . or colcon build)')
    return found


def ros_arguments(namespace: str | None = None, params_files=(), parameters=None) -> list[str]:
    """``--ros-args`` for a namespace, parameter files and single parameters (typed by value)."""
    args = ['--ros-args']
    if namespace:
        args += ['-r', f'__ns:={namespace}']
    for path in params_files:
        args += ['--params-file', str(path)]
    for name, value in (parameters or {}).items():
        args += ['-p', f'{name}:={value!r}' if isinstance(value, float) else f'{name}:={value}']
    return args


class NodeProcess:
    """One node executable running as a child process in ``namespace``, its log ``log_path``."""

    def __init__(self, executable: str, args=(), env: dict | None = None,
                 log_dir: str | None = None, namespace: str = ''):
        self.command, self.namespace = [executable, *args], namespace
        log_dir = log_dir or os.environ.get('ROS_LOG_DIR') or tempfile.gettempdir()
        os.makedirs(log_dir, exist_ok=True)     # as rclpy itself would
        handle, name = tempfile.mkstemp(prefix=Path(executable).name + '_', suffix='.log',
                                        dir=log_dir)
        os.close(handle)
        self.log_path = Path(name)
        with open(self.log_path, 'wb') as log:
            self.process = subprocess.Popen(self.command, stdin=subprocess.DEVNULL, stdout=log,
                                            stderr=subprocess.STDOUT,
                                            env={**(os.environ if env is None else env),
                                                 'PYTHONUNBUFFERED': '1'})

    @property
    def pid(self) -> int:
        return self.process.pid

    @property
    def alive(self) -> bool:
        return self.process.poll() is None

    def log(self) -> str:
        return self.log_path.read_text(errors='replace')

    def wait_ready(self, timeout: float = 60.0) -> 'NodeProcess':
        """Wait for the node's ``ready`` log line; RuntimeError (with the log) if it exits."""
        self.wait_log(']: ready:', timeout=timeout)
        return self

    def wait_log(self, text: str, after: int = 0, timeout: float = 60.0) -> None:
        """
        Wait until ``text`` is in the log beyond its first ``after`` characters.

        RuntimeError (with the log) if the process exits first or ``timeout`` passes.
        """
        deadline = time.monotonic() + timeout
        while text not in self.log()[after:]:
            if not self.alive:
                raise RuntimeError(f'{self.command[0]} exited with {self.process.returncode}:\n'
                                   f'{self.log()}')
            if time.monotonic() > deadline:
                raise RuntimeError(f"{self.command[0]}: no '{text}' in its log after "
                                   f'{timeout:g} s:\n{self.log()}')
            time.sleep(0.05)

    def wait_commanded(self, after: int = 0, timeout: float = 60.0, commands=None) -> None:
        """
        Wait until this kicker has matched a publisher of each of its ``commands``.

        ``commands``: topic names (default: the lever, fire-time and duty-cycle commands).
        Only log lines past its first ``after`` characters count (the length of :meth:`log`
        before a planner was started or restarted).
        """
        from turtle_kick.nodes import topics    # rclpy: not before the caller isolated DDS
        for topic in commands or (topics.LEVER_ANGLE_CMD, topics.FIRE_TIME,
                                  topics.DUTY_CYCLE_CMD):
            self.wait_log(topics.COMMAND_MATCHED.format(topic=topic, change='matched'), after,
                          timeout)

    def stop(self, timeout: float = 20.0, signum: int = signal.SIGINT) -> int:
        """Send ``signum``, wait for the exit; return the exit code (kill it after ``timeout``)."""
        if self.alive:
            self.process.send_signal(signum)
        try:
            return self.process.wait(timeout)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
            raise RuntimeError(f'{self.command[0]} ignored signal {signum} for {timeout:g} s:\n'
                               f'{self.log()}')


def start_node(name: str, namespace: str | None = None, params_files=(), parameters=None,
               env: dict | None = None) -> NodeProcess:
    """Start the installed node ``name`` (kick_planner, kicker_sim) and return its process."""
    return NodeProcess(node_executable(name), ros_arguments(namespace, params_files, parameters),
                       env, namespace=namespace or '')
