"""Independent tasks (writing figures and files) spread over forked processes.

`run_forked` runs a list of callables in ``jobs`` groups: the calling process runs the first
group, each other group runs in a child forked from it (so the children see every object the
tasks close over without pickling them). Used to render a run's figures on every core.
Where ``fork`` is not available, or ``jobs`` is 1, everything runs in the calling process.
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


def _child(tasks: Sequence[Callable[[], Any]], conn: Any) -> None:
    try:
        for task in tasks:
            task()
    except BaseException as exc:  # report everything, Ctrl-C included, then exit
        conn.send(f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}")
    else:
        conn.send(None)
    finally:
        conn.close()


def run_forked(tasks: Sequence[Callable[[], Any]], jobs: int | None = None) -> None:
    """Run every task once, over ``jobs`` processes (None: `default_jobs`).

    Tasks go to the groups in turn (task i to group i mod jobs); the caller runs group 0.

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
    children = []
    try:
        for g in range(1, jobs):
            mine, theirs = ctx.Pipe(duplex=False)
            proc = ctx.Process(target=_child, args=(tasks[g::jobs], theirs), daemon=True)
            proc.start()
            theirs.close()
            children.append((proc, mine))
        for task in tasks[0::jobs]:
            task()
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
