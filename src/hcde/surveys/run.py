"""Running a survey: chunks of points on local processes or a Dask cluster, with checkpoints.

One code path for every engine: the points still to do are cut into chunks,
each chunk is submitted as one task (the survey, a frozen picklable object,
and the points' parameter values: never an Actuator), and the chunks are
gathered as they complete. Engines:

- in this process (``workers=1``);
- local processes (``workers=N``, :class:`concurrent.futures.ProcessPoolExecutor`;
  the default, with N = the usable cores);
- Dask distributed: an existing scheduler (``scheduler="tcp://host:8786"``) or
  a local cluster on loopback (``local_cluster=N``: ``N`` single-threaded
  worker processes). Dask is the optional extra ``pip install ".[cluster]"``,
  imported only here and only when asked for.

Every point is a deterministic function of its parameter values, and the
results are ordered by point index, so the numbers do not depend on the
engine or the number of workers. Each finished chunk is appended to
``OUT/checkpoint.jsonl`` (flushed and fsynced); running the same survey on
the same ``OUT`` again computes only the points that are missing, so a
killed survey loses at most the chunks in flight. A checkpoint of another
survey (a different design, parameters, metrics or steps) is refused.
"""

from __future__ import annotations

import contextlib
import json
import math
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from hcde.errors import ConfigError, DataError
from hcde.surveys._warmup import warm_up
from hcde.surveys.metrics import evaluate_point, outcome, output_names
from hcde.surveys.results import save_results, to_dataset
from hcde.surveys.spec import Survey

CHECKPOINT = "checkpoint.jsonl"
#: lock file of a running survey, next to its checkpoint
LOCK = ".survey.lock"
_FORMAT = 1
#: seconds a local Dask cluster may take to start its workers before that is an error
CLUSTER_START_TIMEOUT = 120.0


@dataclass
class SurveyResult:
    """What a run did: the records so far and, when complete, the Dataset.

    Built by :func:`run_survey`.

    Parameters
    ----------
    survey : Survey
        The survey run.
    records : dict
        Point index -> (outputs dict in SI, status).
    out : pathlib.Path or None
        The output directory (None: in memory).
    engine : str
        "inline", "processes" or "dask".
    workers : int
        Number of workers.
    computed : int, default 0
        Points computed by this run.
    resumed : int, default 0
        Points read back from the checkpoint.
    elapsed : float, default 0.0
        Wall time of this run [s].
    dataset : xarray.Dataset, optional
        The results when the survey is complete: one variable per output, SI, with
        ``units`` attributes, over the parameters (a grid) or the sample index.
    files : dict, optional
        "netcdf", "csv", "checkpoint" -> the files written.
    """

    survey: Survey
    records: dict  #: point index -> (outputs dict, status)
    out: Path | None
    engine: str  #: "inline", "processes", "dask"
    workers: int
    computed: int = 0  #: points computed by this run
    resumed: int = 0  #: points read back from the checkpoint
    elapsed: float = 0.0  #: wall time of this run [s]
    dataset: object = None  #: xarray.Dataset when the survey is complete
    files: dict = field(default_factory=dict)  #: "netcdf", "csv", "checkpoint" -> Path

    @property
    def complete(self) -> bool:
        """True when every point of the survey has a record."""
        return len(self.records) == self.survey.n_points

    def count(self, kind: str) -> int:
        """Number of points of one outcome among the records so far.

        Parameters
        ----------
        kind : str
            The outcome: "ok", "infeasible" or "failed"
            (:func:`hcde.surveys.metrics.outcome` of each point's status).

        Returns
        -------
        int
            Number of recorded points of that outcome (0 for any other ``kind``).
        """
        return sum(1 for _, status in self.records.values() if outcome(status) == kind)

    @property
    def failed(self) -> int:
        """Number of points whose computation failed (neither "ok" nor infeasible)."""
        return self.count("failed")

    @property
    def infeasible(self) -> int:
        """Number of points whose design cannot do what a metric asks (no rest state, the
        stroke not reached, a voltage above its maximum)."""
        return self.count("infeasible")

    def summary(self) -> dict:
        """What the run did, as plain data (the CLI's JSON).

        Returns
        -------
        dict
            ``survey``, ``points``, ``done``, ``ok``, ``infeasible``, ``failed``,
            ``computed``, ``resumed``, ``complete``, ``engine``, ``workers``,
            ``elapsed`` [s], ``designs_per_second`` and ``files``.
        """
        rate = self.computed / self.elapsed if self.elapsed > 0 else math.nan
        return {
            "survey": self.survey.name,
            "points": self.survey.n_points,
            "done": len(self.records),
            "ok": self.count("ok"),
            "infeasible": self.infeasible,
            "failed": self.failed,
            "computed": self.computed,
            "resumed": self.resumed,
            "complete": self.complete,
            "engine": self.engine,
            "workers": self.workers,
            "elapsed": self.elapsed,  # [s]
            "designs_per_second": rate,
            "files": {k: str(v) for k, v in self.files.items()},
        }


# --- the task --------------------------------------------------------------------------------


def run_chunk(survey: Survey, chunk: list) -> list:
    """Evaluate ``[(index, values), ...]``: ``[(index, outputs, status), ...]`` (never raises)."""
    return [(i, *evaluate_point(survey, values)) for i, values in chunk]


# --- checkpoints -----------------------------------------------------------------------------


class Checkpoint:
    """Finished points of one survey, one JSON line each, after a header line."""

    def __init__(self, path: Path, survey: Survey):
        self.path = Path(path)
        self.survey = survey
        self.fingerprint = survey.fingerprint()
        self.outputs = list(output_names(survey.metrics))

    def header(self) -> dict:
        return {"hcde_survey": _FORMAT, "fingerprint": self.fingerprint,
                "points": self.survey.n_points, "outputs": self.outputs}

    def load(self) -> dict:
        """Records already in the file (a torn last line is dropped from the file)."""
        if not self.path.exists():
            return {}
        data = self.path.read_bytes()
        end = data.rfind(b"\n") + 1
        if end < len(data):  # killed while writing a line: keep the whole lines only
            with open(self.path, "r+b") as fh:
                fh.truncate(end)
            data = data[:end]
        lines = data.decode("utf-8").splitlines()
        if not lines:
            return {}
        try:
            head = json.loads(lines[0])
        except json.JSONDecodeError:
            head = None
        if not isinstance(head, dict) or head.get("hcde_survey") != _FORMAT:
            raise DataError(f"{self.path}: not an hcde survey checkpoint")
        if head.get("fingerprint") != self.fingerprint:
            raise ConfigError(
                f"{self.path.parent}: holds the checkpoint of another survey (fingerprint "
                f"{head.get('fingerprint')}, this survey {self.fingerprint}); use another --out "
                "or delete that directory"
            )
        records = {}
        for n, line in enumerate(lines[1:], start=2):
            try:
                row = json.loads(line)
                i, status, values = int(row["i"]), str(row["s"]), row["v"]
            except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
                raise DataError(f"{self.path} line {n}: unreadable record ({exc})") from exc
            if not 0 <= i < self.survey.n_points or len(values) != len(self.outputs):
                raise DataError(f"{self.path} line {n}: record does not fit this survey")
            if i not in records:
                records[i] = ({k: math.nan if v is None else float(v)
                               for k, v in zip(self.outputs, values, strict=True)}, status)
        return records

    def start(self) -> None:
        """Create the file with its header unless it exists."""
        if not self.path.exists() or self.path.stat().st_size == 0:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with open(self.path, "w", encoding="utf-8") as fh:
                fh.write(json.dumps(self.header()) + "\n")
                fh.flush()
                os.fsync(fh.fileno())

    def append(self, rows: list) -> None:
        """Append finished points; they are on disk when this returns."""
        text = "".join(
            json.dumps({"i": int(i), "s": status,
                        "v": [None if not math.isfinite(values[k]) else values[k]
                              for k in self.outputs]}, allow_nan=False) + "\n"
            for i, values, status in rows
        )
        with _os_errors(self.path.parent), open(self.path, "a", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())


# --- engines ---------------------------------------------------------------------------------


class _Done:
    """A lazily computed result with the interface of a future (the inline engine)."""

    def __init__(self, fn, args):
        self._fn, self._args = fn, args

    def result(self):
        return self._fn(*self._args)


class _Inline:
    name = "inline"
    workers = 1

    def submit(self, fn, *args):
        return _Done(fn, args)

    def as_completed(self, futures):
        yield from futures

    def cancel(self, futures):
        pass

    def close(self, abort: bool = False):
        pass


class _Processes:
    name = "processes"

    def __init__(self, workers: int):
        methods = multiprocessing.get_all_start_methods()
        if "forkserver" in methods:
            # the fork server starts without threads, imports hcde once and warms up the
            # compiled kernels; every worker is forked from it ready to compute
            ctx = multiprocessing.get_context("forkserver")
            ctx.set_forkserver_preload(["hcde.surveys._warmup"])
        else:  # pragma: no cover - Windows
            ctx = multiprocessing.get_context("spawn")
        self.workers = workers
        # each worker exits by itself when this process dies (SIGKILL leaves no clean-up)
        self._pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                         initializer=_watch_parent, initargs=(os.getpid(),))

    def submit(self, fn, *args):
        return self._pool.submit(fn, *args)

    def as_completed(self, futures):
        return as_completed(futures)

    def cancel(self, futures):
        for f in futures:
            f.cancel()

    def close(self, abort: bool = False):
        """Shut the pool down; ``abort``: terminate the workers at once (interrupted run)."""
        if abort:
            procs = list((getattr(self._pool, "_processes", None) or {}).values())
            for proc in procs:
                try:
                    proc.terminate()
                except (OSError, AttributeError):  # pragma: no cover - already gone
                    pass
            self._pool.shutdown(wait=False, cancel_futures=True)
            for proc in procs:
                proc.join(timeout=5)
            return
        self._pool.shutdown(wait=True, cancel_futures=True)


class _Dask:
    name = "dask"

    def __init__(self, *, scheduler: str | None = None, local_cluster: int | None = None,
                 timeout: float = 15.0, start_timeout: float = CLUSTER_START_TIMEOUT):
        try:
            # optional: Dask comes with the cluster extra
            import distributed
        except ModuleNotFoundError as exc:  # pragma: no cover - depends on the install
            raise ConfigError(
                "Dask is not installed: pip install \".[cluster]\" (dask[distributed])"
            ) from exc
        self._distributed = distributed
        self._cluster = None
        if scheduler is not None:
            try:
                self._client = distributed.Client(scheduler, timeout=timeout)
            except (OSError, TimeoutError) as exc:
                message = " ".join(str(exc).split()) or type(exc).__name__
                raise ConfigError(f"scheduler {scheduler}: cannot connect: {message}") from exc
        else:
            self._cluster = _start_local_cluster(distributed, local_cluster, start_timeout)
            self._client = distributed.Client(self._cluster, timeout=timeout)
        info = self._client.scheduler_info()
        self.workers = sum(w.get("nthreads", 1) for w in info.get("workers", {}).values()) or 1
        self._scattered = {}
        # load the compiled kernels on every worker at once, before the first task
        try:
            self._client.run(_warm_up_worker)
        except Exception as exc:  # noqa: BLE001 - e.g. hcde not installed on the workers
            self.close()
            raise ConfigError(f"the Dask workers cannot run hcde: {type(exc).__name__}: "
                              f"{' '.join(str(exc).split())}") from exc

    def submit(self, fn, survey, chunk):
        key = id(survey)
        if key not in self._scattered:  # the survey travels once to each worker
            # under a key of its own (hash=False): a survey resumed on the same scheduler
            # never shares the data of an earlier client whose keys are being released
            self._scattered[key] = self._client.scatter(survey, broadcast=True, hash=False)
        return self._client.submit(fn, self._scattered[key], chunk, pure=False)

    def as_completed(self, futures):
        return self._distributed.as_completed(futures)

    def cancel(self, futures):
        if futures:
            self._client.cancel(list(futures))

    def close(self, abort: bool = False):
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def _start_local_cluster(distributed, workers: int, timeout: float):
    """A LocalCluster of ``workers`` processes on loopback, or a one-line ConfigError if it
    has not started within ``timeout`` seconds (an overloaded machine would otherwise
    wait with no word). The start runs in a daemon thread, so that waiting can end."""

    box: dict = {}

    def start():
        try:
            box["cluster"] = distributed.LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True,
                # the scheduler's HTTP server on a free port of loopback, without the
                # dashboard: dashboard_address=None would still bind port 8787, and fail (a
                # UserWarning) where another Dask cluster of the machine holds it
                host="127.0.0.1", dashboard_address="127.0.0.1:0",
                scheduler_kwargs={"dashboard": False}, silence_logs=40,
            )
        except BaseException as exc:  # noqa: BLE001 - reported in the caller's thread
            box["error"] = exc

    thread = threading.Thread(target=start, name="hcde-dask-start", daemon=True)
    thread.start()
    thread.join(timeout)
    if thread.is_alive():
        raise ConfigError(f"the local Dask cluster of {workers} workers did not start within "
                          f"{timeout:g} s; use fewer workers (--local-cluster) or --workers")
    if "error" in box:
        exc = box["error"]
        raise ConfigError(f"the local Dask cluster of {workers} workers did not start: "
                          f"{type(exc).__name__}: {' '.join(str(exc).split())}") from exc
    return box["cluster"]


def max_workers() -> int:
    """The most local workers a survey may start: the machine's cores (at least 2)."""
    return max(2, os.cpu_count() or 1)


def check_worker_count(count: int, option: str) -> None:
    """A one-line ConfigError for more workers than :func:`max_workers`: on an
    oversubscribed machine a cluster takes minutes to start, or never does."""
    limit = max_workers()
    if count > limit:
        raise ConfigError(f"{option}: {count} workers are more than the {os.cpu_count()} cores "
                          f"of this machine; give at most {limit}")


def _watch_parent(parent: int, period: float = 1.0) -> None:
    """Worker initializer: a daemon thread that ends the worker once ``parent`` is gone.

    It polls ``os.getppid()`` (the worker's own parent, the fork server or the main
    process, changes when that dies) and whether the main process ``parent`` exists.
    """

    ppid = os.getppid()

    def watch():
        while True:
            time.sleep(period)
            gone = os.getppid() != ppid
            if not gone:
                try:
                    os.kill(parent, 0)
                except ProcessLookupError:
                    gone = True
                except OSError:  # pragma: no cover - exists, owned by another user
                    pass
            if gone:
                os._exit(1)

    threading.Thread(target=watch, name="hcde-parent-watch", daemon=True).start()


@contextlib.contextmanager
def terminate_on_sigterm():
    """SIGTERM raises SystemExit(143) in the main thread while in this block, so that the
    engine is shut down (workers terminated) and the checkpoint kept; no-op elsewhere."""

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def on_term(signum, frame):
        raise SystemExit(128 + signum)

    previous = signal.signal(signal.SIGTERM, on_term)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _warm_up_worker() -> None:
    warm_up()


def usable_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1


def make_engine(*, workers: int | None = None, scheduler: str | None = None,
                local_cluster: int | None = None, todo: int | None = None):
    """The engine for the options (see the module docstring).

    By default as many local processes as usable cores, but not more than the
    ``todo`` points (a single point runs in this process).
    """
    if scheduler is not None and local_cluster is not None:
        raise ConfigError("give either a scheduler address or a local cluster size, not both")
    if local_cluster is not None and (not isinstance(local_cluster, int) or local_cluster < 1):
        raise ConfigError(f"local cluster size must be an integer >= 1, got {local_cluster!r}")
    if local_cluster is not None:
        check_worker_count(local_cluster, "local cluster size")
    if scheduler is not None or local_cluster is not None:
        return _Dask(scheduler=scheduler, local_cluster=local_cluster)
    if workers is None:
        workers = usable_cores() if todo is None else max(1, min(usable_cores(), todo))
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ConfigError(f"workers must be an integer >= 1, got {workers!r}")
    check_worker_count(workers, "workers")
    return _Inline() if workers == 1 else _Processes(workers)


# --- the run ---------------------------------------------------------------------------------


def run_survey(survey: Survey, out: str | os.PathLike | None = None, *,
               workers: int | None = None, scheduler: str | None = None,
               local_cluster: int | None = None, chunk_size: int | None = None,
               progress: bool | None = None, max_points: int | None = None,
               on_chunk: Callable | None = None, write: bool = True) -> SurveyResult:
    """Run (or resume) a survey and, once complete, save ``OUT/survey.nc`` and ``OUT/survey.csv``.

    A point whose physics fails (no rest state, a metric beyond a fold) is recorded
    with its status and NaN outputs; it never stops the survey.

    Parameters
    ----------
    survey : Survey
        The survey.
    out : str or os.PathLike, optional
        Directory of the checkpoint and results (None: in memory, no resume).
    workers : int, optional
        Local processes (1: in this process; default: the usable cores).
    scheduler : str, optional
        Address of a Dask scheduler ("tcp://host:8786").
    local_cluster : int, optional
        Number of workers of a Dask cluster started on loopback.
    chunk_size : int, optional
        Points per task (default: about 4 tasks per worker, at most 16 points).
    progress : bool, optional
        Show a tqdm bar on stderr (default: when stderr is a terminal).
    max_points : int, optional
        Stop once this run has computed at least that many points (for tests and
        partial runs; the checkpoint keeps them and the next run resumes).
    on_chunk : callable, optional
        Called with the list of finished rows after each checkpointed chunk.
    write : bool, default True
        Write the results files into ``out`` once the survey is complete.

    Returns
    -------
    SurveyResult
        The records and, when complete, the Dataset (SI, units in the attributes).

    Raises
    ------
    hcde.errors.ConfigError
        For invalid options, or another survey running on ``out``.
    hcde.errors.DataError
        If ``out`` is not a writable directory.

    Examples
    --------
    >>> from hcde.surveys import loads_survey, run_survey
    >>> survey = loads_survey('''
    ... [parameters]
    ... prestretch = { from = 3.0, to = 4.0, points = 2 }
    ... [metrics]
    ... max_voltage = {}
    ... ''')
    >>> result = run_survey(survey, workers=1, progress=False)   # in memory
    >>> result.complete, result.failed
    (True, 0)
    >>> result.dataset["max_voltage"].values.round().tolist()    # [V]
    [2287.0, 3047.0]
    """
    start = time.perf_counter()
    out = prepare_out(out) if out is not None else None
    with survey_lock(out):
        return _run_locked(survey, out, start, workers=workers, scheduler=scheduler,
                           local_cluster=local_cluster, chunk_size=chunk_size,
                           progress=progress, max_points=max_points, on_chunk=on_chunk,
                           write=write)


def _run_locked(survey, out, start, *, workers, scheduler, local_cluster, chunk_size,
                progress, max_points, on_chunk, write) -> SurveyResult:
    checkpoint = Checkpoint(out / CHECKPOINT, survey) if out is not None else None
    with _os_errors(out):
        records = checkpoint.load() if checkpoint is not None else {}
    resumed = len(records)
    points = survey.points()
    todo = [(i, values) for i, values in enumerate(points) if i not in records]
    if checkpoint is not None:
        with _os_errors(out):
            checkpoint.start()

    engine = None
    computed = 0
    try:
        if todo:
            engine = make_engine(workers=workers, scheduler=scheduler, local_cluster=local_cluster,
                                 todo=len(todo))
            size = chunk_size or max(1, min(16, math.ceil(len(todo) / (4 * engine.workers))))
            if not isinstance(size, int) or size < 1:
                raise ConfigError(f"chunk_size must be an integer >= 1, got {chunk_size!r}")
            chunks = [todo[k:k + size] for k in range(0, len(todo), size)]
            computed = _gather(engine, survey, chunks, records, checkpoint, progress,
                               max_points, on_chunk)
        engine_name = engine.name if engine is not None else "none"
        n_workers = engine.workers if engine is not None else 0
    except BaseException:  # SIGTERM (terminate_on_sigterm), Ctrl-C, an error: stop the workers
        if engine is not None:
            engine.close(abort=True)
            engine = None
        raise
    finally:
        if engine is not None:
            engine.close()
    result = SurveyResult(survey, records, out, engine_name, n_workers, computed, resumed)
    if checkpoint is not None:
        result.files["checkpoint"] = checkpoint.path
    if result.complete:

        result.dataset = to_dataset(survey, records)
        if write and out is not None:
            with _os_errors(out):
                result.files.update(save_results(result.dataset, out))
    result.elapsed = time.perf_counter() - start
    return result


@contextlib.contextmanager
def survey_lock(out: Path | None):
    """Hold an exclusive lock on ``OUT/.survey.lock`` while a survey runs there.

    A second survey on the same OUT fails at once with a one-line ConfigError naming the
    lock and the process that holds it, instead of computing the same points twice and
    appending them twice to the checkpoint. The lock is the kernel's (flock): it goes away
    with the process, so a killed survey leaves no stale lock behind.
    """
    try:
        # POSIX only: the lock is skipped where there is no fcntl
        import fcntl
    except ModuleNotFoundError:  # pragma: no cover - Windows: no flock, no lock
        fcntl = None
    if out is None or fcntl is None:
        yield
        return

    path = Path(out) / LOCK
    with _os_errors(out):
        handle = open(path, "a+", encoding="utf-8")  # noqa: SIM115 - closed below
    try:
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "another process"
            raise ConfigError(f"{out}: another survey is running on this directory (lock "
                              f"{path} held by {holder}); wait for it or use another "
                              "--out") from None
        handle.seek(0)
        handle.truncate()
        handle.write(f"pid {os.getpid()}\n")
        handle.flush()
        yield
    finally:
        handle.close()  # releases the lock


def prepare_out(out: str | os.PathLike) -> Path:
    """The output directory, created if needed; a one-line DataError if it cannot be."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise DataError(f"{out}: exists and is not a directory; give another --out")
    with _os_errors(out):
        out.mkdir(parents=True, exist_ok=True)
    if not os.access(out, os.W_OK | os.X_OK):
        raise DataError(f"{out}: output directory is not writable")
    return out


@contextlib.contextmanager
def _os_errors(out):
    """Turn an OSError on the output files into a one-line DataError."""
    try:
        yield
    except OSError as exc:
        target = exc.filename or out
        raise DataError(f"{target}: cannot write the survey output: "
                        f"{exc.strerror or type(exc).__name__}") from exc


def _gather(engine, survey, chunks, records, checkpoint, progress, max_points, on_chunk) -> int:
    # lazy: tqdm costs ~50 ms at import, and only long work shows a bar
    from tqdm import tqdm

    if progress is None:
        progress = sys.stderr.isatty()
    total = survey.n_points
    bar = tqdm(total=total, initial=len(records), desc=f"survey {survey.name}", unit="design",
               disable=not progress, file=sys.stderr, leave=False, dynamic_ncols=True)
    futures = [engine.submit(run_chunk, survey, chunk) for chunk in chunks]
    pending = set(range(len(futures)))
    index = {id(f): k for k, f in enumerate(futures)}
    computed = 0
    try:
        for future in engine.as_completed(futures):
            rows = future.result()
            pending.discard(index[id(future)])
            if checkpoint is not None:
                checkpoint.append(rows)
            for i, values, status in rows:
                records.setdefault(i, (values, status))
            computed += len(rows)
            bar.update(len(rows))
            if on_chunk is not None:
                on_chunk(rows)
            if max_points is not None and computed >= max_points:
                break
    finally:
        engine.cancel([futures[k] for k in pending])
        bar.close()
    return computed
