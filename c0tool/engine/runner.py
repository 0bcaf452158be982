"""Where a tune's runs execute: in this process, in local worker processes, or on Dask.

:class:`Runner` starts a run when asked and reports runs as they finish, so the search
can decide what to start next with each result (a bracket is refined as soon as its
ends are known, and the longest runs go first). Local workers are plain ``spawn``
processes, each with a pipe, rather than a ``concurrent.futures`` pool, so that the
parent can end them: on SIGTERM or Ctrl-C (:func:`interruptible`) the parent raises
:class:`Interrupted`, and leaving the runner's block terminates and joins every worker
(they also ignore SIGINT, so a Ctrl-C at a terminal reaches the parent only, and ask
Linux to end them if the parent dies without cleaning up).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import sys
import tempfile
import threading
import traceback
from dataclasses import dataclass, field
from multiprocessing.connection import wait as wait_any
from typing import Callable, Optional

from ..core.errors import InputError
from .spec import RunParams

__all__ = ["Job", "Interrupted", "interruptible", "deferred_signals", "Runner", "SimulatedRunner", "call"]


class Interrupted(Exception):
    """The tune was stopped by a signal (SIGTERM or SIGINT); ``exit_code`` is 128 + signal.

    :func:`c0tool.engine.tune.tune` fills in what it kept: ``runs_kept`` (in the results
    file), ``new_runs`` (made by the interrupted session) and ``results_path``.
    """

    def __init__(self, signum: int):
        self.signum = int(signum)
        self.exit_code = 128 + self.signum
        self.runs_kept: Optional[int] = None
        self.new_runs: Optional[int] = None
        self.results_path: Optional[str] = None
        super().__init__(signal.Signals(self.signum).name)


@contextlib.contextmanager
def interruptible():
    """Within this block SIGTERM and SIGINT raise :class:`Interrupted` in the main thread
    (so every ``finally`` runs: workers are ended, temporary folders removed); outside it
    the previous handlers are back. Off the main thread it does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise Interrupted(signum)

    old = {s: signal.signal(s, handler) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


@contextlib.contextmanager
def deferred_signals():
    """Hold SIGTERM and SIGINT back during this block (a file being replaced), then let
    them through; off the main thread, or where signals cannot be masked, it does nothing."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "pthread_sigmask"):
        yield
        return
    held = {signal.SIGTERM, signal.SIGINT}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@dataclass(frozen=True)
class Job:
    """One run to do: its identity in the results file, its parameters and its start.

    ``state`` None starts on the lattice and the exact profile (7); otherwise the run
    starts from that particle state (the final state of run ``source``). ``keep_state``
    asks the engine for the run's own final state. ``kind`` is ``search`` or
    ``criterion``; ``cost`` the steps it is expected to take (longest first).
    """

    key: str
    params: RunParams
    state: Optional[dict] = field(default=None, repr=False)
    source: Optional[str] = None
    keep_state: bool = False
    kind: str = "search"
    cost: float = 0.0


def call(engine, job: Job, build_dir) -> tuple:
    """One run (module level, so that a worker process or a Dask worker can receive it):
    (job, result, final state or None)."""
    kw = {"build_dir": build_dir}
    if job.state is not None:
        kw["initial_state"] = job.state
    if job.keep_state:
        res, state = engine(job.params, return_state=True, **kw)
        return job, res, state
    return job, engine(job.params, **kw), None


def _call_on_worker(engine, job: Job) -> tuple:
    """One run on a Dask worker: the build folder is the worker machine's own, shared by
    its runs (PySPH's compiler locks it while it builds)."""
    folder = os.path.join(tempfile.gettempdir(), f"c0tool-tune-build-{os.getuid()}")
    return call(engine, job, folder)


def _die_with_parent() -> None:
    """Ask Linux to send this process SIGTERM when its parent dies (prctl PR_SET_PDEATHSIG),
    so that even a SIGKILLed tune leaves no worker behind; elsewhere a no-op."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        pass


def _worker_main(conn, engine, build_dir) -> None:
    """A local worker: run each job the parent sends, send back (``ok``, result) or
    (``error``, text); stop at None or when the pipe closes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C and ends us
    _die_with_parent()
    preload = getattr(engine, "preload", None)
    if preload is not None:
        preload()  # imports while the parent compiles
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return
        if job is None:
            return
        try:
            out = call(engine, job, build_dir)
        except Exception as exc:  # sent to the parent, which raises it there
            conn.send(("error", (exc, "".join(traceback.format_exception(exc)))))
            continue
        conn.send(("ok", out))


class _Worker:
    def __init__(self, ctx, engine, build_dir):
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker_main, args=(child, engine, build_dir), daemon=True)
        self.proc.start()
        child.close()
        self.job: Optional[Job] = None

    def kill(self) -> None:
        if self.proc.is_alive():
            self.proc.terminate()
        self.proc.join(10)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join()
        self.conn.close()


def _died(w: "_Worker") -> str:
    """Why a local worker is gone, for the error the tune raises: its exit code (or the signal
    that killed it) and the run it was on."""
    w.proc.join(5)  # its pipe or sentinel can be seen before its exit code is
    code = w.proc.exitcode
    how = (f"killed by {signal.Signals(-code).name}" if code is not None and code < 0 and -code in
           signal.valid_signals() else f"exit code {code}")
    return f"a tune worker died ({how}) running c0 = {w.job.params.c0:.4g} U"


class Runner:
    """Runs jobs: in this process (``jobs`` 1), in ``jobs`` local processes, or on a Dask
    cluster (``scheduler``). :meth:`start` a job while :attr:`free` > 0, then
    :meth:`wait` for at least one to finish."""

    def __init__(self, engine, jobs: int, scheduler: Optional[str], build_dir: str):
        self.engine, self.jobs, self.scheduler, self.build_dir = engine, jobs, scheduler, build_dir
        self._workers: list[_Worker] = []
        self._queue: list[Job] = []  # serial: the one job to run in wait()
        self._client = None
        self._futures: dict = {}
        self.capacity = 1

    # -- lifetime
    def __enter__(self):
        if self.scheduler:
            self._connect()
        elif self.jobs > 1:
            ctx = multiprocessing.get_context("spawn")
            self._workers = [_Worker(ctx, self.engine, self.build_dir) for _ in range(self.jobs)]
            self.capacity = self.jobs
        return self

    def __exit__(self, *exc):
        for w in self._workers:  # on success they are idle; on an error or a signal, mid-run
            w.kill()
        self._workers = []
        if self._client is not None:
            for fut in self._futures:
                fut.cancel()
            self._client.close()
        return False

    def _connect(self) -> None:
        try:
            from distributed import Client
        except ImportError:
            raise InputError("scheduler needs the optional extra: pip install '.[dask]'") from None
        try:
            self._client = Client(self.scheduler, timeout="20s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"scheduler {self.scheduler}: cannot connect ({exc})") from None
        self.capacity = max(1, sum(self._client.nthreads().values()))

    # -- work
    @property
    def busy(self) -> list[Job]:
        if self._client is not None:
            return list(self._futures.values())
        if self._workers:
            return [w.job for w in self._workers if w.job is not None]
        return list(self._queue)

    @property
    def free(self) -> int:
        return self.capacity - len(self.busy)

    def start(self, job: Job) -> None:
        if self._client is not None:
            self._futures[self._client.submit(_call_on_worker, self.engine, job, pure=False)] = job
        elif self._workers:
            w = next(w for w in self._workers if w.job is None)
            w.job = job
            try:
                w.conn.send(job)
            except OSError:  # BrokenPipeError, ConnectionResetError: it died while idle
                raise RuntimeError(_died(w)) from None
        else:
            self._queue.append(job)

    def wait(self) -> list[tuple]:
        """Block until at least one running job finishes; its (job, result, state)."""
        if self._client is not None:
            from distributed import wait as dask_wait

            done = dask_wait(list(self._futures), return_when="FIRST_COMPLETED").done
            out = []
            for fut in done:
                self._futures.pop(fut)
                out.append(fut.result())
            return out
        if not self._workers:
            job = self._queue.pop(0)
            return [call(self.engine, job, self.build_dir)]
        return self._collect()

    def _collect(self) -> list[tuple]:
        busy = [w for w in self._workers if w.job is not None]
        ready = wait_any([w.conn for w in busy] + [w.proc.sentinel for w in busy])
        out = []
        for w in busy:
            if w.conn in ready or w.conn.poll():
                try:
                    status, payload = w.conn.recv()
                except (EOFError, OSError):  # the pipe closed under us: the worker died (a segfault)
                    raise RuntimeError(_died(w)) from None
                w.job = None
                if status == "error":
                    exc, text = payload
                    raise exc
                out.append(payload)
            elif w.proc.sentinel in ready:
                raise RuntimeError(_died(w))
        return out

    def prepare(self, prepare: Optional[Callable], params: RunParams) -> Optional[float]:
        """Compile the engine's code once, here, before any worker runs (local workers share
        the build folder; a Dask worker compiles into its own)."""
        if prepare is None or not self._workers:
            return None
        return prepare(params, self.build_dir)


class SimulatedRunner:
    """A runner on a virtual clock, for benchmarks on the replay engine: each run takes
    its result's own ``wall_time_s`` on one of ``jobs`` workers, and the one compile
    (``prepare``) takes ``compile_s``. Nothing runs in parallel for real."""

    def __init__(self, engine, jobs: int = 1, compile_s: float = 0.0):
        self.engine, self.capacity, self.compile_s = engine, int(jobs), float(compile_s)
        self.now = 0.0
        self._running: list[tuple] = []  # (finish time, order, job, (job, result, state))
        self._order = 0

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._running = []
        return False

    def clock(self) -> float:
        return self.now

    @property
    def busy(self) -> list[Job]:
        return [job for _, _, job, _ in self._running]

    @property
    def free(self) -> int:
        return self.capacity - len(self._running)

    def start(self, job: Job) -> None:
        out = call(self.engine, job, None)
        wall = out[1].wall_time_s if out[1].wall_time_s == out[1].wall_time_s else 0.0
        self._order += 1
        self._running.append((self.now + max(0.0, wall), self._order, job, out))

    def wait(self) -> list[tuple]:
        self._running.sort(key=lambda x: (x[0], x[1]))
        first = self._running.pop(0)
        self.now = max(self.now, first[0])
        return [first[3]]

    def prepare(self, prepare, params) -> float:
        self.now += self.compile_s
        return self.compile_s
