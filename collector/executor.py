"""Run one function over many items in worker processes: on this machine, or on a Ray cluster.

`start_executor` starts the workers; its `map_unordered` yields each item's result as soon
as it is done, so the caller stores it
before the next one arrives (the evaluation's results.jsonl, the demos' recordings) and an
interrupted run loses only the items in flight. Two backends, one contract:

- local (the default): `workers` spawned processes of this machine, or this process when
  `workers` is 1; `WorkerSetup` runs once in each before its first item.
- Ray (`ray_address` "auto" or the HOST:PORT of a running cluster's head): every item is a
  Ray task of one CPU, scheduled over the whole cluster; `workers` does not apply.

Why tasks and not one actor per CPU: a task that a dead node or worker took with it is run
again by Ray, while an actor's queue dies with the actor; tasks spread over nodes as they
join; and the one thing an actor would buy, loading a policy once per process, a task gets
too: Ray reuses its worker processes, and each process runs the setup on its first item
only (`_ray_task`). The setup travels once through the object store (`ray.put`), and is
fetched by a worker only when it has not run it yet, so an item costs one task submission:
milliseconds, against the seconds a simulated trial or demo takes.

Files travel as bytes: a worker writes its outputs into a scratch folder of its own machine
and returns their contents; the driver writes them with `write_returned_file`, so the output
folder lives on the driver's machine only and needs no shared storage.
"""

from __future__ import annotations

import logging
import multiprocessing
import multiprocessing.pool
import os
import socket
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, TypeVar

Item = TypeVar("Item")
Result = TypeVar("Result")

RAY_INSTALL_HINT = "pip install 'avil[ray]'"
RAY_CONNECT_TIMEOUT_S = 3.0  # how long the head's GCS port may take to answer


class ExecutorError(Exception):
    """The work cannot be sent out: Ray is missing or its cluster does not answer."""


@dataclass(frozen=True)
class ExecutorConfig:
    """Where the items run."""

    workers: int = 2  # local worker processes; 1: in this process. Ray ignores it
    ray_address: str | None = None  # "auto" or HOST:PORT of a Ray head; None: this machine

    def __post_init__(self) -> None:
        if self.workers < 1:
            raise ValueError(f"workers must be at least 1, got {self.workers}")


@dataclass(frozen=True)
class WorkerSetup:
    """What a worker process runs once before its first item: `function(*args)`. Both must
    pickle: `function` by reference (a module-level function), `args` by value."""

    function: Callable[..., None]
    args: tuple[Any, ...] = ()

    def run(self) -> None:
        self.function(*self.args)


class Executor(Protocol):
    """Workers that are up: `map_unordered(task, items)` yields `task(item)` for every item,
    in the order they finish."""

    def map_unordered(
        self, task: Callable[[Item], Result], items: Sequence[Item]
    ) -> Iterator[Result]: ...


@contextmanager
def start_executor(config: ExecutorConfig, setup: WorkerSetup) -> Iterator[Executor]:
    """Start the workers of `config`, or fail here (Ray missing, a head that does not
    answer), before the caller shows any progress. Leaving the block stops every item still
    running, also when an exception or Ctrl-C leaves it."""
    if config.ray_address is not None:
        with _RayExecutor.connect(config.ray_address, setup) as executor:
            yield executor
    elif config.workers == 1:
        setup.run()
        yield _InProcessExecutor()
    else:
        context = multiprocessing.get_context("spawn")
        with context.Pool(config.workers, initializer=setup.function, initargs=setup.args) as pool:
            yield _PoolExecutor(pool)


class _InProcessExecutor:
    def map_unordered(
        self, task: Callable[[Item], Result], items: Sequence[Item]
    ) -> Iterator[Result]:
        return map(task, items)


@dataclass(frozen=True)
class _PoolExecutor:
    pool: multiprocessing.pool.Pool

    def map_unordered(
        self, task: Callable[[Item], Result], items: Sequence[Item]
    ) -> Iterator[Result]:
        return self.pool.imap_unordered(task, items)


def write_returned_file(path: Path, data: bytes) -> None:
    """Write a file a worker returned, atomically: a hidden temp file beside it, synced, then
    renamed over `path`, then the folder synced; a kill leaves the old file or the new one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    temp = path.with_name(f".{path.name}.tmp")
    with open(temp, "wb") as file:
        file.write(data)
        file.flush()
        os.fsync(file.fileno())
    os.replace(temp, path)
    descriptor = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


class _RayExecutor:
    """Items as Ray tasks of one CPU each, all submitted at once and collected with
    `ray.wait` as they finish."""

    def __init__(self, ray: Any, setup: WorkerSetup) -> None:
        self._ray = ray
        self._remote_task = ray.remote(num_cpus=1)(_ray_task)
        # Nested in a list, the setup's reference reaches each task unresolved: a worker
        # fetches the setup only when it has not run it yet.
        self._setup_box = [ray.put(setup)]
        self._pending: list[Any] = []

    @classmethod
    @contextmanager
    def connect(cls, address: str, setup: WorkerSetup) -> Iterator[_RayExecutor]:
        """Connect to the cluster unless this process is connected already (then the
        connection stays), and cancel the items still pending on the way out."""
        ray = _import_ray()
        connected_here = not ray.is_initialized()
        if connected_here:
            _connect(ray, address)
        executor = None
        try:
            executor = cls(ray, setup)
            yield executor
        finally:
            if executor is not None:
                executor.cancel_pending()
            if connected_here:
                ray.shutdown()

    def map_unordered(
        self, task: Callable[[Item], Result], items: Sequence[Item]
    ) -> Iterator[Result]:
        self._pending = [self._remote_task.remote(self._setup_box, task, item) for item in items]
        while self._pending:
            finished, self._pending = self._ray.wait(self._pending, num_returns=1)
            yield self._ray.get(finished[0])

    def cancel_pending(self) -> None:
        for reference in self._pending:
            self._ray.cancel(reference, force=True)
        self._pending = []


def _import_ray() -> Any:
    try:
        import ray
    except ImportError as error:
        raise ExecutorError(f"running on Ray needs Ray installed: {RAY_INSTALL_HINT}") from error
    return ray


def _connect(ray: Any, address: str) -> None:
    """Connect this process to the cluster, or fail within seconds: `ray.init` itself keeps
    retrying an address that does not answer for minutes, so the head's GCS port is tried
    with a plain socket first."""
    # "auto" resolves as ray.init resolves it (RAY_ADDRESS, then the last `ray start` on this
    # machine); Ray exposes the resolution only privately.
    from ray._private.services import canonicalize_bootstrap_address_or_die

    try:
        resolved = canonicalize_bootstrap_address_or_die(address)
    except (ConnectionError, ValueError) as error:
        raise ExecutorError(f"Ray address {address!r}: {str(error).splitlines()[0]}") from error
    host, _, port = resolved.rpartition(":")
    try:
        socket.create_connection((host, int(port)), timeout=RAY_CONNECT_TIMEOUT_S).close()
    except (OSError, ValueError) as error:
        raise ExecutorError(
            f"Ray address {address!r}: no Ray head answers at {resolved} ({error}); "
            "start one with `ray start --head`"
        ) from error
    ray.init(address=resolved, logging_level=logging.WARNING)


_setup_in_process: str | None = None  # in a Ray worker: the object id of the setup it ran last


def _ray_task(setup_box: list[Any], task: Callable[[Item], Result], item: Item) -> Result:
    """One item in a Ray worker process, after the run's setup unless this process ran it
    already (the last setup run is kept, so two runs sharing a worker each get their own)."""
    import ray

    global _setup_in_process
    (setup_reference,) = setup_box
    if _setup_in_process != setup_reference.hex():
        ray.get(setup_reference).run()
        _setup_in_process = setup_reference.hex()
    return task(item)
