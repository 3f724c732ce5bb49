"""Where a grid's independent jobs run: local processes or Ray (one machine or a cluster).

:func:`run_jobs` is the one seam: it calls ``fn(*args)`` for every job on the chosen backend
(:data:`BACKENDS`), hands each result to ``on_result`` in the calling process as soon as that job
finishes, and returns the results in job order. ``"process"`` needs nothing beyond the standard
library (its workers are forked on Linux, or spawned as fresh interpreters once Ray has been
imported in the process); ``"ray"`` needs Ray (``pip install "sb3-latent-bonus[ray]"``).

To run a benchmark grid on a Ray cluster, install this package (same version, same Python, with
``[ray]``) on every machine; recent Ray (2.61) requires a shared token by default, so run ``ray
get-auth-token --generate`` once and copy ``~/.ray/auth_token`` to every machine.
Start the head with ``ray start --head`` on one machine and join the others with ``ray start
--address HEAD:6379``; put the output folder on a filesystem every node mounts at the same path
(each run writes its own folder there, and a folder that already holds results is not run again,
so an interrupted grid resumes); then run ``sb3-latent-bonus benchmark --backend ray --address
HEAD:6379 --out /shared/bench ...`` on any node. Each run is a Ray task asking for one CPU, so a
cluster with ``N`` CPUs runs ``N`` at once (``--n-jobs`` caps that); workers import ``fn`` by its
module, so it must be a function of an installed package (as the benchmark's runs are), and
paths in the jobs must be absolute or valid on every node.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import reprlib
import socket
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from types import ModuleType
from typing import Any, TypeVar

R = TypeVar("R")

BACKENDS = ("process", "ray")
RAY_INSTALL = 'pip install "sb3-latent-bonus[ray]"'

_repr = reprlib.Repr()
_repr.maxstring = _repr.maxother = 200
_repr.maxlevel = 3


def run_jobs(
    fn: Callable[..., R],
    jobs: Sequence[tuple[Any, ...]],
    backend: str = "process",
    n_jobs: int | None = None,
    address: str | None = None,
    on_result: Callable[[R], None] | None = None,
) -> list[R]:
    """Call ``fn(*args)`` for every ``args`` in ``jobs``, in parallel, and return the results in
    job order.

    :param fn: a module-level function of an importable module (it is pickled by reference to
        reach the workers).
    :param jobs: one tuple of positional arguments per call.
    :param backend: one of :data:`BACKENDS`. ``"process"``: a :class:`~concurrent.futures.ProcessPoolExecutor`
        on this machine (jobs run inline when there is one worker or one job). ``"ray"``: one Ray
        task per job, asking for one CPU, on a fresh local Ray instance (``address=None``) or the
        cluster at ``address``; a Ray instance already started in this process is used as it is.
    :param n_jobs: most jobs running at once (``None``: every CPU of this machine for
        ``"process"`` and for a local Ray instance, every CPU of the cluster otherwise).
    :param address: the Ray cluster to connect to (``"HOST:6379"``, ``"auto"`` for the one
        ``ray start`` started on this machine, or ``"ray://HOST:10001"``); ``"ray"`` only.
    :param on_result: called in this process with each result as its job finishes (in the order
        they finish), e.g. to print progress.
    :return: ``[fn(*args) for args in jobs]``.
    :raises ValueError: for an unknown ``backend``, ``n_jobs < 1``, or ``address`` without
        ``backend="ray"``.
    :raises ImportError: for ``backend="ray"`` when Ray is not installed.

    An exception raised by a job propagates as itself (a Ray task's as a ``RayTaskError`` that is
    also an instance of the original class), with the failing job's index and arguments added as
    a note (Python 3.11+). The other jobs: with ``"process"`` the queued ones never start and the
    running ones finish first; with ``"ray"`` every unfinished one is cancelled.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if n_jobs is not None and n_jobs < 1:
        raise ValueError(f"n_jobs must be >= 1 (or None for every CPU), got {n_jobs}")
    if address is not None and backend != "ray":
        raise ValueError(f'address is only used by backend="ray", got backend={backend!r} with address={address!r}')
    job_list = [tuple(args) for args in jobs]
    if not job_list:
        return []
    if backend == "process":
        return _run_processes(fn, job_list, n_jobs, on_result)
    return _run_ray(fn, job_list, n_jobs, address, on_result)


def _describe(fn: Callable[..., Any], index: int, n: int, args: tuple[Any, ...]) -> str:
    name = getattr(fn, "__qualname__", repr(fn))
    return f"in job {index} of {n}: {name}(*{_repr.repr(args)})"


def _add_note(exc: BaseException, note: str) -> None:
    if sys.version_info >= (3, 11):
        exc.add_note(note)


def _run_processes(
    fn: Callable[..., R],
    jobs: list[tuple[Any, ...]],
    n_jobs: int | None,
    on_result: Callable[[R], None] | None,
) -> list[R]:
    workers = min(n_jobs or os.cpu_count() or 1, len(jobs))
    results: dict[int, R] = {}
    if workers == 1:
        for i, args in enumerate(jobs):
            try:
                result = fn(*args)
            except Exception as e:
                _add_note(e, _describe(fn, i, len(jobs), args))
                raise
            results[i] = result
            if on_result is not None:
                on_result(result)
        return [results[i] for i in range(len(jobs))]
    # A forked worker of a process that had imported and started Ray was seen to die abruptly
    # (Ray's threads and signal handlers do not survive a fork): spawn fresh interpreters then.
    # Otherwise the platform's default start method, so scripts need no main guard on Linux.
    context = multiprocessing.get_context("spawn") if "ray" in sys.modules else None
    with ProcessPoolExecutor(workers, mp_context=context) as pool:
        futures: dict[Future[R], int] = {pool.submit(fn, *args): i for i, args in enumerate(jobs)}
        try:
            for future in as_completed(futures):
                i = futures[future]
                try:
                    result = future.result()
                except Exception as e:
                    _add_note(e, _describe(fn, i, len(jobs), jobs[i]))
                    raise
                results[i] = result
                if on_result is not None:
                    on_result(result)
        except BaseException:
            # Jobs already running finish (their folders stay complete); the queued ones never start.
            pool.shutdown(wait=True, cancel_futures=True)
            raise
    return [results[i] for i in range(len(jobs))]


def import_ray() -> ModuleType:
    """The ``ray`` module, or an :class:`ImportError` that says how to install it."""
    try:
        import ray
    except ImportError as e:
        raise ImportError(f'backend="ray" needs Ray: {RAY_INSTALL} (or use backend="process")') from e
    return ray


def _check_reachable(address: str, timeout: float = 10.0) -> None:
    """Fail fast on a ``HOST:PORT`` nothing listens on (``ray.init`` retries it for minutes)."""
    host, _, port = address.rpartition(":")
    if "://" in address or not host or not port.isdigit():
        return  # "auto", "ray://...": Ray resolves those itself
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout).close()
    except OSError as e:
        raise ConnectionError(
            f"no Ray cluster answers at address={address!r} ({e}); start its head with `ray start --head` "
            "and pass the HOST:PORT it prints (6379 by default)"
        ) from e


def _apply(fn: Callable[..., R], args: tuple[Any, ...]) -> R:
    """The body of every Ray task (so ``fn`` may be any picklable callable)."""
    return fn(*args)


def _run_ray(
    fn: Callable[..., R],
    jobs: list[tuple[Any, ...]],
    n_jobs: int | None,
    address: str | None,
    on_result: Callable[[R], None] | None,
) -> list[R]:
    ray = import_ray()
    started_here = not ray.is_initialized()
    if started_here:
        quiet: dict[str, Any] = {"logging_level": logging.WARNING}
        if address is None:
            # "local": always a fresh instance, never one found through RAY_ADDRESS or /tmp/ray
            # (num_cpus would be refused by an existing one).
            ray.init(address="local", num_cpus=n_jobs, include_dashboard=False, **quiet)
        else:
            _check_reachable(address)
            ray.init(address=address, **quiet)
    try:
        task = ray.remote(num_cpus=1)(_apply)
        limit = n_jobs or len(jobs)
        pending: dict[Any, int] = {}
        results: dict[int, R] = {}
        submitted = 0
        while pending or submitted < len(jobs):
            while submitted < len(jobs) and len(pending) < limit:
                pending[task.remote(fn, jobs[submitted])] = submitted
                submitted += 1
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                i = pending.pop(ref)
                try:
                    result = ray.get(ref)
                except Exception as e:
                    for other in pending:
                        with contextlib.suppress(Exception):
                            ray.cancel(other)
                    _add_note(e, _describe(fn, i, len(jobs), jobs[i]))
                    raise
                results[i] = result
                if on_result is not None:
                    on_result(result)
        return [results[i] for i in range(len(jobs))]
    finally:
        if started_here:
            ray.shutdown()
