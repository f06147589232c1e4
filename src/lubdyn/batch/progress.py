"""Progress of a batch on stderr: done / running / failed.

A tqdm bar on a terminal; plain lines otherwise (one per finished task, e.g.
``lubdyn sweep: 3/8 done, 2 running, 1 failed - run 1a2b [phi = 0.4] completed``).

Examples
--------
>>> from lubdyn.batch.progress import Progress
>>> bar = Progress(total=2, skipped=0, failed=0, enabled=False, name="demo")
>>> bar.finished({"run_id": "a", "status": "completed", "error": None}, "the base")
>>> bar.done, bar.failed
(1, 0)
"""

from __future__ import annotations

import sys

__all__ = ["Progress"]


class Progress:
    """Counts of a batch and their display.

    Parameters
    ----------
    total : tasks in the batch
    skipped : tasks already finished before it started (counted as done)
    failed : of those, the ones that did not complete
    enabled : report at all
    name : the bar's title
    prefix : start of each line (``"lubdyn sweep"``)
    unit : what a task is called (``"run"``, ``"rung"``, ``"record"``)
    """

    def __init__(self, total: int, skipped: int, failed: int, enabled: bool, name: str,
                 prefix: str = "lubdyn sweep", unit: str = "run"):
        self.total, self.done, self.failed, self.running = total, skipped, failed, 0
        self.enabled = enabled
        self.bar = None
        self.name = name
        self.prefix = prefix
        self.unit = unit
        if enabled and sys.stderr.isatty():
            from tqdm.auto import tqdm

            self.bar = tqdm(total=total, initial=skipped, unit=unit, desc=name,
                            file=sys.stderr, dynamic_ncols=True)
            self._postfix()

    def _postfix(self):
        self.bar.set_postfix_str(f"running {self.running}, failed {self.failed}")

    def line(self, text: str) -> None:
        """Print one message (above the bar on a terminal)."""
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.write(text, file=sys.stderr)
        else:
            print(text, file=sys.stderr, flush=True)

    def set_running(self, n: int) -> None:
        """Show ``n`` tasks running."""
        if n != self.running:
            self.running = n
            if self.bar is not None:
                self._postfix()

    def finished(self, rec: dict, describe: str) -> None:
        """Count one finished task; ``rec`` holds ``run_id``, ``status``, ``error``."""
        self.done += 1
        ok = rec.get("status") == "completed"
        if not ok:
            self.failed += 1
        if self.bar is not None:
            self.bar.update(1)
            self._postfix()
            if not ok:
                self.line(f"{self.prefix}: {self.unit} {rec['run_id']} [{describe}] "
                          f"{rec['status']}: {rec.get('error')}")
        elif self.enabled:
            extra = f": {rec.get('error')}" if not ok else ""
            print(f"{self.prefix}: {self.done}/{self.total} done, {self.running} running, "
                  f"{self.failed} failed - {self.unit} {rec['run_id']} [{describe}] "
                  f"{rec['status']}{extra}", file=sys.stderr, flush=True)

    def close(self) -> None:
        """Remove the bar."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None
