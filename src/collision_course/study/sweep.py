"""Run a sweep: every run of a spec on local processes or a Dask cluster, one row each.

Rows are streamed to results.jsonl as runs finish (in whatever order the workers finish
them), so an interrupted sweep keeps its work and `resume` skips what is done. At the end the
rows are written to results.csv sorted by run index: the table never depends on the number
of workers or the order of completion. A run that raises is a row with its error; the sweep
goes on.
"""
from __future__ import annotations

import json
import os
import signal
import sys
import time
import traceback
import types
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass
from multiprocessing import active_children, get_context
from pathlib import Path
from typing import Any

from ..errors import UserError
from ..scenario import scenario_from_data
from ..sim.simulation import Simulation
from .metrics import MetricsCollector
from .recording import json_safe, prepare_out_dir, write_json
from .runner import run_to_folder
from .sweep_report import write_reports
from .sweep_spec import import_plugins, load_spec

RESULTS = "results.jsonl"


class WorkersLost(UserError):
    """The local worker processes died (killed, out of memory, a plug-in that exits): not one
    run failing but the pool, so the sweep stops, keeping its rows, instead of filling the
    table with copies of one error. Exit status 1, as a failing plug-in."""

    exit_code = 1
CONNECT_TIMEOUT = 10.0     # seconds; Dask's own default is 30 s, then a page of traceback


@dataclass(frozen=True)
class Task:
    """What a worker needs: plain data only, so it pickles to any process or machine."""

    index: int
    run_id: str
    scenario: str
    seed: int
    params: dict
    data: dict
    plugins: tuple[str, ...] = ()
    out: str | None = None      # write this run's files here (run_to_folder), or keep in memory


def execute(task: Task) -> dict:
    """Run one task and return its row; an exception becomes the row's `error`."""
    started = time.perf_counter()
    row = {"run": task.index, "run_id": task.run_id, "scenario": task.scenario, "seed": task.seed,
           **{f"param.{k}": v for k, v in task.params.items()}}
    try:
        metrics = _simulate(task)
        # the row's scenario stays the path as the spec gives it (metrics.json's is the name
        # inside the file), so a run that fails and one that succeeds share one group
        row.update(flatten({k: v for k, v in metrics.items() if k not in ("out", "scenario")}))
        row["error"] = ""
    except Exception as exc:  # recorded, never fatal: the sweep must go on
        row["error"] = f"{type(exc).__name__}: {exc}"
        row["traceback"] = traceback.format_exc(limit=5)
    row["wall_time_s"] = round(time.perf_counter() - started, 4)
    return json_safe(row)


def flatten(d: dict, prefix: str = "") -> dict:
    """Nested metrics ({"prediction": {"f1": ...}}) as flat columns ("prediction.f1")."""
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _simulate(task: Task) -> dict:
    import_plugins(list(task.plugins))
    sc = scenario_from_data(task.data, f"{task.scenario} (run {task.index})")
    if task.out:
        return run_to_folder(sc, task.out, force=True, freeze_gc=_OWN_WORKER)
    collector = MetricsCollector()
    sim = Simulation(sc, keep_events=False, listeners=[collector]).run(freeze_gc=_OWN_WORKER)
    return collector.summary(sim)


def read_rows(path: Path) -> dict[str, dict]:
    """Rows already recorded, by run_id (a torn last line from a crash is ignored)."""
    rows: dict[str, dict] = {}
    if not path.exists():
        return rows
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        rows[row["run_id"]] = row
    return rows


class Backend:
    """Where tasks run: `submit(task) -> future`, `close()`. Futures are concurrent.futures-like."""

    def __init__(self, workers: int | None = None, scheduler: Any = None,
                 connect_timeout: float = CONNECT_TIMEOUT):
        """`scheduler`: None for local processes, an address, or a `distributed.Client`."""
        self.client: Any = None                  # a distributed.Client (untyped: optional extra)
        self.pool: ProcessPoolExecutor | None = None
        self._own_client = isinstance(scheduler, str)
        if scheduler:
            self.client = connect(scheduler, connect_timeout) if self._own_client else scheduler
            self.workers = max(1, len(self.client.scheduler_info().get("workers", {})))
        else:
            self.workers = workers or os.cpu_count() or 1
            # spawn, not fork: the parent may hold threads (progress bar) and open pymunk spaces
            ctx = get_context("spawn")
            self._pids = ctx.SimpleQueue()        # each worker reports its pid, so close() can stop it
            self.pool = ProcessPoolExecutor(self.workers, mp_context=ctx, initializer=_worker_init,
                                            initargs=(self._pids,))

    def submit(self, task: Task):
        if self.client is not None:
            return self.client.submit(execute, task, pure=False)
        assert self.pool is not None
        with _main_not_reimported():      # a worker may start here (the pool starts them on demand)
            return self.pool.submit(execute, task)

    def wait_some(self, futures: set) -> tuple[set, set]:
        if self.client is not None:
            from distributed import wait as dwait
            res = dwait(list(futures), return_when="FIRST_COMPLETED")
            return set(res.done), set(res.not_done)
        done, pending = wait(futures, return_when=FIRST_COMPLETED)
        return done, pending

    def close(self, cancel: bool = False) -> None:
        """Shut down; with `cancel` (an interrupt) queued runs are dropped and running ones
        stopped at once: the workers are terminated, so the parent never waits for them."""
        if self.pool is not None:
            if cancel:
                # ProcessPoolExecutor cannot stop running calls (before Python 3.14's
                # terminate_workers): terminate our own children, known by the pids they reported,
                # and those of the pool's own table (a worker still starting has reported none,
                # and left alone it wakes after we are gone and prints a traceback)
                pids = set(getattr(self.pool, "_processes", None) or ())
                while not self._pids.empty():
                    pids.add(self._pids.get())
                procs = [p for p in active_children() if p.pid in pids]
                self.pool.shutdown(wait=False, cancel_futures=True)
                for proc in procs:
                    proc.terminate()
                for proc in procs:
                    proc.join(timeout=10)
            self.pool.shutdown(wait=True)
            self.pool = None
        if self.client is not None:          # run_tasks has cancelled its futures already
            if self._own_client:
                self.client.close()
            self.client = None


def connect(address: str, timeout: float):
    """A Dask client for `address`, or one line saying why not (nothing listening, a bad
    address, dask not installed) within `timeout` seconds."""
    try:
        from distributed import Client
    except ImportError:
        raise UserError(f"--scheduler {address}: needs Dask distributed "
                        f"(pip install 'collision-course[dask]')") from None
    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError) as exc:      # distributed's "Timed out trying to connect"
        raise UserError(f"--scheduler {address}: no Dask scheduler answered within {timeout:g} s "
                        f"({' '.join(str(exc).split()) or type(exc).__name__}); start one with "
                        f"`dask scheduler` or check the address (--connect-timeout waits longer)") from None
    except (ValueError, TypeError) as exc:
        raise UserError(f"--scheduler {address}: not a scheduler address, expected tcp://HOST:PORT "
                        f"({exc})") from None


@contextmanager
def _main_not_reimported():
    """While worker processes start, `__main__` is a blank module, so spawn does not import
    the user's script in every worker.

    A spawned worker re-imports the parent's main module (as `__mp_main__`); a script that
    calls `sweep()` without an `if __name__ == "__main__":` guard would then start a sweep in
    every worker, and every run would fail. The workers need nothing from it: a task carries
    the whole scenario document, and plug-ins come from the spec's `plugins:` modules, which
    each worker imports itself.
    """
    main = sys.modules.get("__main__")
    sys.modules["__main__"] = types.ModuleType("__main__")    # no __file__, no __spec__
    try:
        yield
    finally:
        if main is not None:
            sys.modules["__main__"] = main


_OWN_WORKER = False    # True in the pool's worker processes: their gc settings are ours to choose


def _worker_init(pids) -> None:
    """Workers leave Ctrl-C (sent to the whole process group) to the parent, which stops them;
    they report their pid so the parent can, and freeze the gc during runs (a process the sweep
    created; a Dask worker is the user's, and keeps its settings)."""
    global _OWN_WORKER
    _OWN_WORKER = True
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    pids.put(os.getpid())


def _result(future, task: Task) -> dict:
    """A worker that died (not the run raising) still gives a row, with the failure; local
    workers that died stop the sweep (`WorkersLost`): the pool cannot run the rest."""
    try:
        return future.result()
    except BrokenProcessPool as exc:
        raise _lost(exc) from None
    except Exception as exc:
        return json_safe({"run": task.index, "run_id": task.run_id, "scenario": task.scenario,
                       "seed": task.seed, **{f"param.{k}": v for k, v in task.params.items()},
                       "error": f"worker failed: {type(exc).__name__}: {exc}", "wall_time_s": None})


def _lost(exc: BaseException) -> WorkersLost:
    return WorkersLost(f"sweep: the worker processes stopped ({type(exc).__name__}: {exc}); the runs "
                       f"finished are kept in {RESULTS}, and the same command with --resume runs the rest")


def run_tasks(tasks: list[Task], backend: Backend, results: Path,
              on_row: Callable[[dict], None] = lambda row: None) -> None:
    """Run `tasks`, appending each row to `results` the moment it arrives."""
    if not tasks:
        return
    by_future: dict = {}
    queue = iter(tasks)
    limit = 2 * backend.workers + 2          # a bounded window: memory stays flat for big sweeps
    with open(results, "a", encoding="utf-8") as fh:
        try:
            try:
                _fill(by_future, queue, backend, limit)
                while by_future:
                    done, _ = backend.wait_some(set(by_future))
                    for fut in done:
                        row = _result(fut, by_future.pop(fut))
                        fh.write(json.dumps(row, allow_nan=False) + "\n")
                        fh.flush()
                        on_row(row)
                    _fill(by_future, queue, backend, limit)
            except BrokenProcessPool as exc:     # a submit to a pool that broke meanwhile
                raise _lost(exc) from None
        except BaseException:
            if backend.client is not None:      # Dask: ours to cancel one by one
                for fut in by_future:
                    fut.cancel()
            # a local pool drops its queued runs itself (shutdown with cancel_futures): a
            # future cancelled from here stays in its books, and on Python 3.11 the pool's
            # thread then fails on it with a traceback once the workers are terminated
            backend.close(cancel=True)
            raise


def _fill(by_future: dict, queue: Iterator[Task], backend: Backend, limit: int) -> None:
    while len(by_future) < limit:
        task = next(queue, None)
        if task is None:
            return
        by_future[backend.submit(task)] = task


def plan(runs, plugins: list[str], out: Path, resume: bool, keep_outputs: bool) -> tuple[list[Task], dict]:
    """The tasks still to do, and the rows already done (with --resume)."""
    results = out / RESULTS
    if results.exists() and not resume:
        raise UserError(f"--out {out}: it already holds sweep results; use --resume to continue "
                        f"them, or choose another folder")
    done = {k: r for k, r in read_rows(results).items() if not r.get("error")} if resume else {}
    tasks = [Task(r.index, r.run_id, r.scenario, r.seed, r.params, r.data, tuple(plugins),
                  str(out / "runs" / f"{r.index:05d}-{r.run_id}") if keep_outputs else None)
             for r in runs if r.run_id not in done]
    return tasks, done


def sweep(spec_path: str | Path, out: str | Path, *, workers: int | None = None,
          scheduler=None, resume: bool = False, keep_outputs: bool = False,
          progress: Callable[[int, int], None] | None = None, force: bool = False,
          connect_timeout: float = CONNECT_TIMEOUT,
          on_plan: Callable[[list], None] | None = None) -> list[dict]:
    """Validate the spec, run what is left, and write results.csv and the summary; the rows.

    `on_plan` sees every run of the spec once it is validated, before the output folder is
    touched, so the command can say how long they will take before the first one starts."""
    spec, runs = load_spec(spec_path)
    if on_plan:
        on_plan(runs)
    out = prepare_out_dir(out, force)
    tasks, done = plan(runs, spec.plugins, out, resume, keep_outputs)
    count = [len(runs) - len(tasks)]
    if progress:
        progress(count[0], len(runs))

    def on_row(row):
        count[0] += 1
        if progress:
            progress(count[0], len(runs))

    write_json(out / STATUS, status(len(runs), len(done), False))
    backend = Backend(workers, scheduler, connect_timeout) if tasks else None
    try:
        if backend is not None:
            run_tasks(tasks, backend, out / RESULTS, on_row)
            backend.close()
        rows = _rows(runs, out)
        write_reports(rows, list(spec.grid), out)
    except BaseException as exc:
        # interrupted (or worse), during the runs or while the tables and the plot are
        # written after them: the rows that arrived stay in results.jsonl for --resume, the
        # tables are written over them, and sweep.json says the sweep is partial and why
        if backend is not None:
            backend.close(cancel=True)
        rows = _rows(runs, out)
        write_json(out / STATUS, status(len(runs), sum(not r.get("error") for r in rows), False,
                                        f"{type(exc).__name__}: {exc}"))
        write_reports(rows, list(spec.grid), out, plots=False)
        raise
    write_json(out / STATUS, status(len(runs), sum(not r.get("error") for r in rows), True))
    return rows


STATUS = "sweep.json"


def status(total: int, ok: int, complete: bool, stopped: str | None = None) -> dict:
    """sweep.json: whether results.csv holds the whole sweep."""
    out: dict[str, Any] = {"complete": complete, "runs_total": total, "runs_ok": ok}
    if stopped:
        out["stopped_by"] = stopped
        out["resume"] = (f"run the same command with --resume to finish the remaining {total - ok} "
                         f"run{'s' if total - ok != 1 else ''}" if ok < total else
                         "every run is done: the same command with --resume writes the summary")
    return out


def _rows(runs, out: Path) -> list[dict]:
    index = {r.run_id: r.index for r in runs}       # the current spec's order, even on resume
    rows = [dict(r, run=index[r["run_id"]]) for r in read_rows(out / RESULTS).values()
            if r["run_id"] in index]
    rows.sort(key=lambda r: r["run"])
    return rows
