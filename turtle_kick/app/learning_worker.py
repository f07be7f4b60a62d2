"""
Learning's flight estimates in a process of their own, beside the planner's.

A flight estimate (:meth:`ShotLearner.measure <turtle_kick.app.learning.ShotLearner.measure>`)
takes 0.1-1 s of Python and numpy in air: on a thread of the planner's process a plan that
starts meanwhile would wait for it (``turtle-kick bench --section planner``: a plan 20 ms after
the last, alone, beside an estimate on a thread and beside one in a process). So it runs in a
worker process (:func:`~turtle_kick.app.worker_process.process_pool`), started once with the
learner's map, ball and settings; each shot sends its observations and gets back the
:class:`~turtle_kick.app.learning.Measurement` or the refusal. Where no process can be made
the estimates run on a thread of this process instead, and :attr:`MeasureWorker.fallback`
says why.
"""
from __future__ import annotations

from concurrent.futures import Future
import traceback

from turtle_kick.app.learning import FiredShot, ShotLearner
from turtle_kick.app.worker_process import Worker
from turtle_kick.model.map.online_correction import Update

#: The worker process's learner (set by :func:`_start`, in that process only).
_LEARNER: ShotLearner | None = None


def _start(static_map, ball, settings) -> None:
    """In the worker process: make the learner (it leaves the correction to the node)."""
    global _LEARNER
    _LEARNER = ShotLearner(static_map, ball, None, settings)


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
        self._worker = Worker('shot_learning', _start,
                              (learner.static_map, learner.ball, learner.settings))
        #: Why the estimates run on a thread of this process instead ('' in a process).
        self.fallback = (f'{self._worker.fallback}: the flight estimates run on a thread and '
                         'slow the planner meanwhile' if self._worker.fallback else '')
        self._in_thread = learner if self.fallback else None   # the thread's learner

    def warm_up(self) -> Future:
        """Return a future that is True once the worker can measure (its learner made)."""
        return self._worker.submit(_ready, self._in_thread)

    def submit(self, shot: FiredShot, times, positions, dropped) -> Future:
        """
        Measure a shot in the worker process (or on the fallback thread).

        The future's result is (:meth:`ShotLearner.measure`'s result, None) or (a refusal,
        the traceback of the error that stopped the estimate). A process that died before
        (the future of its estimate raised ``BrokenProcessPool``) is replaced by a new one.
        """
        return self._worker.submit(_measure, shot, list(times), list(positions), dict(dropped),
                                   self._in_thread)

    def shutdown(self, wait: bool = True) -> None:
        """Let the estimate in progress finish (``wait``) and stop the process."""
        self._worker.shutdown(wait)
