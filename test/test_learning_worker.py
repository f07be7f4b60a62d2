"""
Learning's flight estimates in a worker process (app/learning_worker.py), without ROS.

The worker must give what the learner gives in this process, turn its own errors into a refusal
with the traceback, ignore a terminal's Ctrl-C, and end when the node is killed outright.
"""
from concurrent.futures.process import BrokenProcessPool
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
from turtle_kick.app import worker_process
from turtle_kick.app.learning import FiredShot, LearnSettings, Measurement, ShotLearner
from turtle_kick.app.learning_worker import MeasureWorker
from turtle_kick.app.worker_process import PARENT_CHECK
from turtle_kick.files.static_map_file import load_checked_map
from turtle_kick.model.ball.path import ball_path
from turtle_kick.model.estimation.observations import ObservationModel, observe

INPUTS = (0.8, 0.2, 0.01, 0.0, 400.0)


@pytest.fixture(scope='module')
def learner():
    static_map, robot = load_checked_map()                    # air on turf
    return ShotLearner(static_map, robot.ball, None, LearnSettings())


@pytest.fixture(scope='module')
def worker(learner):
    worker = MeasureWorker(learner)
    yield worker
    worker.shutdown()


def observed(learner, seed=0):
    path = ball_path(learner.static_map.predict(np.array(INPUTS)), learner.ball)
    track = observe(path, ObservationModel(), np.random.default_rng(seed))
    return FiredShot(INPUTS, float(track.times[0]) - 0.01), track.times, track.positions


def test_the_worker_measures_what_the_learner_measures_here(learner, worker):
    shot, times, positions = observed(learner)
    here = learner.measure(shot, times, positions, {})
    there, failure = worker.submit(shot, times, positions, {}).result(timeout=60)
    assert failure is None and isinstance(here, Measurement) and isinstance(there, Measurement)
    for name in ('inputs', 'measured', 'predicted', 'variance'):
        np.testing.assert_array_equal(getattr(there, name), getattr(here, name))


def test_an_error_in_the_worker_is_a_refusal_with_its_traceback(learner, worker):
    shot, times, _ = observed(learner)
    refusal, failure = worker.submit(shot, times, np.zeros((len(times), 4)), {}).result(60)
    assert not refusal.applied and 'the flight estimate failed (ValueError' in refusal.reason
    assert 'Traceback' in failure and 'ValueError' in failure


def test_the_worker_ignores_ctrl_c_and_measures_on(learner, worker):
    pid = worker._worker.submit(os.getpid).result(timeout=60)
    assert pid != os.getpid()
    os.kill(pid, signal.SIGINT)
    shot, times, positions = observed(learner, seed=1)
    measurement, failure = worker.submit(shot, times, positions, {}).result(timeout=60)
    assert failure is None and isinstance(measurement, Measurement)


def test_a_worker_process_that_died_is_replaced_at_the_next_shot(learner):
    worker = MeasureWorker(learner)
    try:
        pid = worker._worker.submit(os.getpid).result(timeout=60)
        os.kill(pid, signal.SIGKILL)
        shot, times, positions = observed(learner)
        try:   # given to the dead process if the pool has not noticed yet, else to a new one
            worker.submit(shot, times, positions, {}).result(timeout=60)
        except BrokenProcessPool:
            pass
        measurement, failure = worker.submit(shot, times, positions, {}).result(timeout=60)
        assert failure is None and isinstance(measurement, Measurement)
        assert worker._worker.submit(os.getpid).result(timeout=60) != pid
    finally:
        worker.shutdown()


def test_the_worker_ends_when_its_node_is_killed_outright():
    node = subprocess.Popen([sys.executable, '-c', textwrap.dedent("""
        import os, time
        from turtle_kick.app.learning import LearnSettings, ShotLearner
        from turtle_kick.app.learning_worker import MeasureWorker
        from turtle_kick.files.static_map_file import load_checked_map
        if __name__ == '__main__':
            static_map, robot = load_checked_map()
            worker = MeasureWorker(ShotLearner(static_map, robot.ball, None, LearnSettings()))
            print(worker._worker.submit(os.getpid).result(timeout=60), flush=True)
            time.sleep(600)
        """)], stdout=subprocess.PIPE, text=True)
    try:
        pid = int(node.stdout.readline())
        os.kill(pid, 0)                                        # the worker runs
        node.kill()
        node.wait(timeout=10)
        deadline = time.monotonic() + 10 * PARENT_CHECK + 5.0
        while time.monotonic() < deadline:
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                return
            time.sleep(0.1)
        os.kill(pid, signal.SIGKILL)
        pytest.fail(f'the worker {pid} outlived its killed node')
    finally:
        node.kill()


def test_without_a_worker_process_it_measures_on_a_thread_and_says_why(learner, monkeypatch):
    def no_semaphores(*args, **kwargs):
        raise ImportError('This platform lacks a functioning sem_open implementation')
    monkeypatch.setattr(worker_process, 'ProcessPoolExecutor', no_semaphores)
    worker = MeasureWorker(learner)
    try:
        assert 'no worker process (ImportError: This platform lacks' in worker.fallback
        assert worker.warm_up().result(timeout=60)
        shot, times, positions = observed(learner)
        measurement, failure = worker.submit(shot, times, positions, {}).result(timeout=60)
        assert failure is None
        np.testing.assert_array_equal(measurement.measured,
                                      learner.measure(shot, times, positions, {}).measured)
    finally:
        worker.shutdown()
