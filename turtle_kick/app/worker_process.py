"""
A worker process beside a node's own, for work that would hold the interpreter's lock.

Python work on a thread of the planner's process shares the interpreter's lock with the
planner: a plan that starts meanwhile waits for the lock and then gets it only every few
milliseconds (``sys.getswitchinterval()``, 5 ms). :func:`process_pool` gives the work a process
of its own, on the other core: started with ``spawn`` (forking a process that runs DDS threads
is unsafe), at a lower priority than the nodes (``nice`` +:data:`NICENESS`: its work is in the
background, and the sensors' and the planner's processes come first on a busy machine), deaf
to SIGINT (a Ctrl-C in a terminal reaches the whole process group: the node,
not its worker, decides when to stop), and ending when the node is killed outright (SIGKILL: a
worker waits on a queue it holds both ends of, so a watch ends it once it is no longer the
node's child). :class:`Worker` holds one such process, starts a new one where it died, and
runs on a thread where no process can be made (no POSIX semaphores, e.g. a container without
``/dev/shm``), saying why.
"""
from __future__ import annotations

from concurrent.futures import Future, ProcessPoolExecutor, ThreadPoolExecutor
from concurrent.futures.process import BrokenProcessPool
import multiprocessing
import os
import signal
import threading
import time

#: Seconds between two checks of the worker process that the node still runs.
PARENT_CHECK = 0.5
#: How much lower the worker's scheduling priority is than its node's (``os.nice``).
NICENESS = 10
#: What :func:`process_pool` raises where this machine can make no worker process.
_NO_PROCESS = (OSError, ImportError, NotImplementedError)


class Worker:
    """
    One worker process (:func:`process_pool`), or a thread of this process where none can be made.

    The process starts when the worker is made (its imports, ~1 s, not at the first piece of
    work); ``initializer(*initargs)`` runs in each process it starts (not on the thread: the
    caller gives its calls there what the initializer would have made). :attr:`fallback` says
    why the work runs on a thread ('' in a process).
    """

    def __init__(self, name: str, initializer=None, initargs=()):
        self.fallback = ''
        self._start = (initializer, tuple(initargs))
        try:
            self._pool = process_pool(*self._start)
        except _NO_PROCESS as error:
            self.fallback = f'no worker process ({type(error).__name__}: {error})'
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix=name)
        self._pool.submit(int)                      # starts the process now

    def submit(self, function, *arguments) -> Future:
        """Run ``function(*arguments)`` there; a process that died before is replaced first."""
        try:
            return self._pool.submit(function, *arguments)
        except BrokenProcessPool:
            self._pool.shutdown(wait=False)
            self._pool = process_pool(*self._start)
            return self._pool.submit(function, *arguments)

    def shutdown(self, wait: bool = True) -> None:
        """Let the work in progress finish (``wait``, else drop what waits) and stop."""
        self._pool.shutdown(wait=wait, cancel_futures=not wait)


def process_pool(initializer=None, initargs=()) -> ProcessPoolExecutor:
    """Return a pool of one spawned worker that ignores SIGINT and ends with this process."""
    return ProcessPoolExecutor(
        max_workers=1, mp_context=multiprocessing.get_context('spawn'), initializer=_started,
        initargs=(initializer, tuple(initargs)))


def _started(initializer, initargs) -> None:
    """In the worker: lower its priority, ignore SIGINT, watch the node, then the caller's own."""
    os.nice(NICENESS)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_end_with, args=(os.getppid(),), daemon=True).start()
    if initializer is not None:
        initializer(*initargs)


def _end_with(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_CHECK)
    os._exit(0)
