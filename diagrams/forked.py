"""Independent tasks (writing figures and files) spread over forked processes.

`run_forked` runs a list of callables over ``jobs`` processes: the calling process and
``jobs - 1`` children forked from it (so the children see every object the tasks close over
without pickling them). Task 0 runs in the caller and task g in child g; after its first
task each process takes the next task not yet taken (a counter the processes share), so a
process that finishes early takes more of them. Used to render a run's figures on every
core. Where ``fork`` is not available, or ``jobs`` is 1, everything runs in the calling
process.
"""

from __future__ import annotations

import multiprocessing as mp
import traceback
from collections.abc import Callable, Sequence
from typing import Any

from blocks.compiled import compile_jobs

__all__ = ["TaskFailed", "default_jobs", "run_forked"]


class TaskFailed(RuntimeError):
    """A task failed in a forked child; the message holds the child's traceback."""


def default_jobs() -> int:
    """The cores this process may run on (``SMCOSIM_JOBS`` overrides;
    `blocks.compiled.compile_jobs`)."""
    return compile_jobs()


def _run_from(tasks: Sequence[Callable[[], Any]], first: int, taken: Any) -> None:
    """Run ``tasks[first]``, then every task the shared counter ``taken`` hands out."""
    i = first
    while i < len(tasks):
        tasks[i]()
        with taken.get_lock():
            i = taken.value
            taken.value += 1


def _child(tasks: Sequence[Callable[[], Any]], first: int, taken: Any, conn: Any) -> None:
    try:
        _run_from(tasks, first, taken)
    except BaseException as exc:  # report everything, Ctrl-C included, then exit
        conn.send(f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}")
    else:
        conn.send(None)
    finally:
        conn.close()


def run_forked(tasks: Sequence[Callable[[], Any]], jobs: int | None = None) -> None:
    """Run every task once, over ``jobs`` processes (None: `default_jobs`).

    Task 0 runs in the caller, task g (< jobs) in child g; the rest go to whichever process
    is free first, in the order given (put the longest first).

    Raises
    ------
    TaskFailed
        When a task failed in a child (its traceback in the message); the caller's own
        exceptions propagate as they are. Either way every child has ended on return.
    """
    jobs = min(default_jobs() if jobs is None else max(1, int(jobs)), len(tasks))
    if jobs <= 1 or "fork" not in mp.get_all_start_methods():
        for task in tasks:
            task()
        return
    ctx = mp.get_context("fork")
    taken = ctx.Value("l", jobs)  # the next task no process has taken
    children = []
    try:
        for g in range(1, jobs):
            mine, theirs = ctx.Pipe(duplex=False)
            proc = ctx.Process(target=_child, args=(tasks, g, taken, theirs), daemon=True)
            proc.start()
            theirs.close()
            children.append((proc, mine))
        _run_from(tasks, 0, taken)
        failures = []
        for proc, conn in children:
            try:
                msg = conn.recv()
            except EOFError:
                msg = ""
            proc.join()
            if msg == "":
                msg = f"the child process ended with exit code {proc.exitcode} and no report"
            if msg is not None:
                failures.append(msg)
        if failures:
            raise TaskFailed("a task failed in a forked process: " + "\n".join(failures))
    finally:
        for proc, conn in children:
            if proc.is_alive():
                proc.terminate()
            proc.join()
            conn.close()
