"""The failed tasks of the batches a command ran, and their one-line summary.

A command (``lubdyn study``) runs a library function that runs one or more
batches (:func:`lubdyn.batch.run_batch`) and writes its tables; the function
returns its table, not the batch records. To still exit non-zero when a task of
a batch failed, the command wraps the call in :func:`collect_failures`: every
batch run inside the block adds its failed tasks (status ``"failed"``, also those
found failed in the results of an earlier call) to the list it yields. Outside
such a block nothing is collected. Standard library only.

Examples
--------
>>> with collect_failures() as failed:
...     note_tasks(3)
...     note_failure("phi0.90", "1a2b", "PackingError: cannot place 900 spheres")
>>> failed.total, failure_line(failed)
(3, '1 of 3 tasks failed: phi0.90 (scene 1a2b): PackingError: cannot place 900 spheres')
>>> note_failure("x", None, "ignored: no block is open")
"""

from __future__ import annotations

import contextlib
import contextvars
import textwrap
from collections.abc import Iterator
from dataclasses import dataclass

__all__ = ["FailedTask", "Failures", "collect_failures", "note_tasks", "note_failure",
           "failure_line"]


@dataclass(frozen=True)
class FailedTask:
    """One failed task: its id, the scene key of its scene (None when the task has
    none) and the error text."""

    id: str
    key: str | None
    error: str


class Failures(list):
    """The failed tasks (a list of :class:`FailedTask`) and ``total``, the number
    of tasks of the batches run in the block."""

    total: int = 0


_COLLECTOR: contextvars.ContextVar[Failures | None] = contextvars.ContextVar(
    "lubdyn_batch_failures", default=None)


@contextlib.contextmanager
def collect_failures() -> Iterator[Failures]:
    """Collect the failed tasks of every batch run inside the block (nested blocks
    each collect their own)."""
    failed = Failures()
    token = _COLLECTOR.set(failed)
    try:
        yield failed
    finally:
        _COLLECTOR.reset(token)


def note_tasks(n: int) -> None:
    """Count ``n`` more tasks in the open :func:`collect_failures` block (if any)."""
    failed = _COLLECTOR.get()
    if failed is not None:
        failed.total += int(n)


def note_failure(task_id: str, key: str | None, error) -> None:
    """Add a failed task to the open :func:`collect_failures` block (if any)."""
    failed = _COLLECTOR.get()
    if failed is not None:
        failed.append(FailedTask(str(task_id), key, str(error or "no error text")))


def failure_line(failed: list[FailedTask], total: int | None = None,
                 width: int = 600) -> str:
    """One line naming the failed tasks, each with its scene key and error
    (shortened at a word boundary to ``width`` characters in all); ``total``
    defaults to ``failed.total`` of a :class:`Failures`."""
    total = getattr(failed, "total", None) if total is None else total
    of = f" of {total}" if total else ""
    parts = [f"{f.id}" + (f" (scene {f.key})" if f.key else "") + f": {f.error}"
             for f in failed]
    noun = "task" if (total or len(failed)) == 1 else "tasks"
    text = f"{len(failed)}{of} {noun} failed: " + "; ".join(parts)
    return textwrap.shorten(" ".join(text.split()), width=width, placeholder=" ...")
