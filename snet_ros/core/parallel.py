# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Independent tasks in this process, on N local worker processes, or on a Dask cluster.

The experiments' runs, ExpSize's model sizes and replay's recordings do not depend on each
other, so :class:`TaskRunner` sends them to workers and gathers the results in task order:

- ``jobs=1`` (the default): one after another in this process;
- ``jobs=N``: N spawned worker processes (:class:`concurrent.futures.ProcessPoolExecutor`);
- ``scheduler='tcp://host:8786'``: the workers of a Dask distributed cluster (the optional
  extra ``pip install snet_ros[cluster]``).

Every task runs with its BLAS libraries on one thread, in all three modes: N workers with
multi-threaded BLAS would oversubscribe the cores, and the same thread count everywhere keeps
the floating-point reductions, and so the results, the same as with ``jobs=1``. Each task
carries its own seed, so the order in which workers finish changes nothing.

A task function is called as ``fn(*args, say=say)``: ``say(text)`` reports progress. With
``jobs=1`` it goes straight to the runner's sink; from a worker the lines come back with the
task's result and are passed on when it finishes.
"""

import concurrent.futures
import multiprocessing
import os

from ._threads import blas_threads, pin_blas_threads

__all__ = ['TaskRunner', 'WorkerSetupError', 'BLAS_ENV_VARS']

#: Thread-count variables of the BLAS and OpenMP runtimes, set to 1 in every worker so that a
#: library loaded after the worker started also runs on one thread.
BLAS_ENV_VARS = ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS',
                 'BLIS_NUM_THREADS', 'VECLIB_MAXIMUM_THREADS', 'NUMEXPR_NUM_THREADS')


class WorkerSetupError(ValueError):
    """The workers cannot be had: dask.distributed is missing or the scheduler is unreachable."""


def _init_worker():
    """Worker start-up: every BLAS on one thread for the worker's lifetime."""
    for name in BLAS_ENV_VARS:
        os.environ[name] = '1'
    pin_blas_threads(1)


def _remote_task(fn, args):
    """Run one task in a worker; return ``(result, progress lines)``."""
    _init_worker()          # idempotent; a Dask worker has no initialiser of ours
    lines = []
    return fn(*args, say=lines.append), lines


class TaskRunner:
    """Runs independent tasks locally, on worker processes or on a Dask cluster.

    Parameters
    ----------
    jobs : int, default=1
        Worker processes on this machine; 1 runs the tasks in this process.
    scheduler : str, optional
        Address of a Dask distributed scheduler (``tcp://host:8786``); overrides ``jobs``.
    say : callable, optional
        Receives each progress line of the tasks (``say(text)``).
    connect_timeout_s : float, default=30
        How long to wait for the Dask scheduler.

    Use it as a context manager (or call :meth:`close`): the worker processes, or the Dask
    client, live until then and serve every :meth:`map`.
    """

    def __init__(self, jobs=1, scheduler=None, say=None, connect_timeout_s=30.0):
        if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
            msg = f'TaskRunner (jobs): expected an int >= 1, got {jobs!r}'
            raise ValueError(msg)
        if scheduler is not None and (not isinstance(scheduler, str) or not scheduler.strip()):
            msg = f'TaskRunner (scheduler): expected an address such as tcp://host:8786, ' \
                  f'got {scheduler!r}'
            raise ValueError(msg)
        self.jobs = jobs
        self.scheduler = scheduler
        self.say = say if say is not None else (lambda text: None)
        self.connect_timeout_s = float(connect_timeout_s)
        self._pool = None
        self._client = None

    @property
    def mode(self):
        """``'local'``, ``'processes'`` or ``'dask'``."""
        if self.scheduler is not None:
            return 'dask'
        return 'processes' if self.jobs > 1 else 'local'

    def describe(self):
        """Say where the tasks ran, as a JSON-friendly dict."""
        return {'mode': self.mode, 'jobs': self.jobs, 'scheduler': self.scheduler,
                'blas_threads_per_task': 1}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        """Stop the worker processes or close the Dask client."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        if self._client is not None:
            self._client.close()
            self._client = None

    def _executor(self):
        if self.mode == 'processes' and self._pool is None:
            # spawn: a fresh interpreter per worker, no copy of the parent's threads or state
            self._pool = concurrent.futures.ProcessPoolExecutor(
                max_workers=self.jobs, mp_context=multiprocessing.get_context('spawn'),
                initializer=_init_worker)
        if self.mode == 'dask' and self._client is None:
            try:
                from distributed import Client
            except ImportError as err:
                msg = ('--scheduler needs dask.distributed, which is not installed: '
                       "pip install 'snet_ros[cluster]' (or 'dask[distributed]')")
                raise WorkerSetupError(msg) from err
            try:
                self._client = Client(self.scheduler, timeout=self.connect_timeout_s)
            except (OSError, TimeoutError, ValueError) as err:
                msg = (f'--scheduler: cannot reach the Dask scheduler at {self.scheduler} '
                       f'({type(err).__name__}: {" ".join(str(err).split())})')
                raise WorkerSetupError(msg) from err
        return self._pool if self.mode == 'processes' else self._client

    def map(self, fn, tasks, say=None):
        """``[fn(*args, say=...) for args in tasks]``, computed by the workers.

        Parameters
        ----------
        fn : callable
            A module-level function (workers import it by name).
        tasks : iterable of tuple
            The positional arguments of each call (picklable for workers).
        say : callable, optional
            Receives the tasks' progress lines instead of the runner's ``say``.

        Returns
        -------
        list
            The results in the order of ``tasks``. The first task to raise cancels the tasks
            not yet started (those running finish) and its exception is raised here.
        """
        tasks = [tuple(args) for args in tasks]
        say = say if say is not None else self.say
        if self.mode == 'local':
            with blas_threads(1):
                return [fn(*args, say=say) for args in tasks]
        executor = self._executor()
        results = [None] * len(tasks)
        if self.mode == 'processes':
            futures = {executor.submit(_remote_task, fn, args): k for k, args in enumerate(tasks)}
            done_iter = concurrent.futures.as_completed(futures)
        else:
            from distributed import as_completed
            futures = {executor.submit(_remote_task, fn, args, pure=False): k
                       for k, args in enumerate(tasks)}
            done_iter = as_completed(list(futures))
        try:
            for future in done_iter:
                result, lines = future.result()
                for line in lines:
                    say(line)
                results[futures[future]] = result
        except BaseException:
            for future in futures:
                future.cancel()
            raise
        return results
