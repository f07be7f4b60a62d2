"""
Learning's flight estimates in a process of their own, beside the planner's.

A flight estimate (:meth:`ShotLearner.measure <turtle_kick.app.learning.ShotLearner.measure>`)
takes 0.1-1 s of Python and numpy in air. On a thread of the planner's process it shares the
interpreter's lock with the planner: a plan that starts while an estimate runs waits for the
lock and then gets it only every few milliseconds (``sys.getswitchinterval()``, 5 ms). In a
process of its own the estimate runs on the other core and the planner keeps its own
(``turtle-kick bench --section planner``: a plan 20 ms after the last, alone, beside an estimate
on a thread and beside one in a process).

The process is started with ``spawn`` (forking a process that runs DDS threads is unsafe), once,
with the learner's map, ball and settings; each shot sends its observations and gets back the
:class:`~turtle_kick.app.learning.Measurement` or the refusal. It ignores SIGINT (a Ctrl-C in a
terminal reaches the whole process group: the node, not its worker, decides when to stop).
Where no process can be made (no POSIX semaphores, e.g. a container without ``/dev/shm``) the
estimates run on a thread of this process instead, and :attr:`MeasureWorker.fallback` says why.
"""
from __future__ import annotations

from concurrent.futures import Future, ProcessPoolExecutor, ThreadPoolExecutor
from concurrent.futures.process import BrokenProcessPool
import multiprocessing
import os
import signal
import threading
import time
import traceback

from turtle_kick.app.learning import FiredShot, ShotLearner
from turtle_kick.model.map.online_correction import Update

#: Seconds between two checks of the worker process that the node still runs.
PARENT_CHECK = 0.5
#: The worker process's learner (set by :func:`_start`, in that process only).
_LEARNER: ShotLearner | None = None


def _start(static_map, ball, settings) -> None:
    """
    In the worker process: ignore SIGINT, end with the node, make the learner.

    The learner leaves the correction be (the node applies each measurement). A node killed
    outright (SIGKILL) cannot stop its worker, which waits on a queue it holds both ends of: a
    watch ends it once it is no longer the node's child.
    """
    global _LEARNER
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_end_with, args=(os.getppid(),), daemon=True).start()
    _LEARNER = ShotLearner(static_map, ball, None, settings)


def _end_with(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_CHECK)
    os._exit(0)


def _ready(learner: ShotLearner | None = None) -> bool:
    return (learner or _LEARNER) is not None


def _measure(shot: FiredShot, times, positions, dropped,
             learner: ShotLearner | None = None) -> tuple[object, str | None]:
    """
    In the worker: the measurement or refusal, and a traceback if it failed.

    By the worker process's learner, or by ``learner`` on the fallback thread.
    """
    try:
        return (learner or _LEARNER).measure(shot, times, positions, dropped), None
    except Exception as error:  # noqa: BLE001 - learning must never stop the kicker
        return (Update(False, f'the flight estimate failed ({type(error).__name__}, see the '
                              'log): shot not used'), traceback.format_exc())


class MeasureWorker:
    """One worker process measuring fired shots for a :class:`ShotLearner` (its map and ball)."""

    def __init__(self, learner: ShotLearner):
        #: Why the estimates run on a thread of this process instead ('' in a process).
        self.fallback = ''
        self._learner = learner
        self._in_thread = None                  # the learner, where the estimates run on a thread
        try:
            self._pool = self._process_pool()
        except (OSError, ImportError, NotImplementedError) as error:   # e.g. no sem_open
            self.fallback = (f'no worker process ({type(error).__name__}: {error}): the '
                             'flight estimates run on a thread and slow the planner meanwhile')
            self._in_thread = learner
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix='shot_learning')

    def _process_pool(self) -> ProcessPoolExecutor:
        learner = self._learner
        return ProcessPoolExecutor(
            max_workers=1, mp_context=multiprocessing.get_context('spawn'), initializer=_start,
            initargs=(learner.static_map, learner.ball, learner.settings))

    def warm_up(self) -> Future:
        """Start the process now (its imports take ~1 s), not at the first shot."""
        return self._pool.submit(_ready, self._in_thread)

    def submit(self, shot: FiredShot, times, positions, dropped) -> Future:
        """
        Measure a shot in the worker process (or on the fallback thread).

        The future's result is (:meth:`ShotLearner.measure`'s result, None) or (a refusal,
        the traceback of the error that stopped the estimate). A process that died before
        (the future of its estimate raised ``BrokenProcessPool``) is replaced by a new one.
        """
        arguments = (_measure, shot, list(times), list(positions), dict(dropped),
                     self._in_thread)
        try:
            return self._pool.submit(*arguments)
        except BrokenProcessPool:
            self._pool.shutdown(wait=False)
            self._pool = self._process_pool()
            return self._pool.submit(*arguments)

    def shutdown(self, wait: bool = True) -> None:
        """Let the estimate in progress finish (``wait``) and stop the process."""
        self._pool.shutdown(wait=wait, cancel_futures=not wait)
