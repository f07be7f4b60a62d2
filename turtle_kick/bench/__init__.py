"""
Layer 7, ``turtle-kick bench``: timings of every layer, measured, not asserted by tests.

Each section is a module of this package with ``run(quick: bool) -> list[Measurement]``.
"""
from __future__ import annotations

from dataclasses import dataclass
import importlib
import time
from typing import Callable

from turtle_kick.nodes.heap import freeze_heap

SECTIONS = ('free_ball', 'kicker', 'planner', 'moving', 'shooting', 'estimation', 'nodes')


@dataclass(frozen=True)
class Measurement:
    """One benchmark number with its goal (``better`` is 'lower' or 'higher')."""

    section: str
    name: str
    value: float
    unit: str
    goal: float | None = None
    better: str = 'lower'

    @property
    def meets_goal(self) -> bool | None:
        if self.goal is None:
            return None
        return self.value <= self.goal if self.better == 'lower' else self.value >= self.goal


def best_time(function: Callable[[], object], repeats: int) -> float:
    """Return the fastest of ``repeats`` wall-clock runs of ``function``, in seconds."""
    best = float('inf')
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def per_call_times(function: Callable[[], object], calls: int,
                   clock: Callable[[], float] = time.perf_counter,
                   pause: float = 0.0) -> list[float]:
    """
    Seconds of each of ``calls`` runs of ``function`` on ``clock`` (default: wall clock).

    With ``time.process_time`` the CPU time of this process: what the call costs, without the
    time other processes took the core (on a shared machine the wall clock's tail is theirs).
    ``pause``: seconds to sleep after each call, untimed (a node between two messages: the
    call then finds the caches cold). The heap is frozen first, as every node's is before it
    spins (:func:`~turtle_kick.nodes.heap.freeze_heap`): a full garbage collection of the
    bench's unfrozen heap (30-70 ms) would land in one call's time.
    """
    freeze_heap()
    times = []
    for _ in range(calls):
        start = clock()
        function()
        times.append(clock() - start)
        if pause:
            time.sleep(pause)
    return times


def run(sections: tuple[str, ...] = SECTIONS, quick: bool = False) -> list[Measurement]:
    results = []
    for name in sections:
        results.extend(importlib.import_module(f'turtle_kick.bench.{name}').run(quick))
    return results
