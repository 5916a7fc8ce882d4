"""Per-trial progress of units that run in other processes (a pool or Ray).

A worker cannot draw the parent's progress bar, so each unit reports through a
:class:`ProgressFile`: a tiny file per unit in the run folder's ``units/``, rewritten
atomically (at most a few times a second) with the number of trials done. The parent
polls those files in a :func:`trial_bar` and shows one bar over the trials of every
pending unit. Files, not a queue, because they need nothing from the pool: the same
reporter works in a process pool, in local Ray workers and in this process, and a
killed run leaves only ``.tmp-*`` files that the next resume sweeps away
(:func:`sgeval.runs.store.sweep_temporaries`).

Progress never changes a result: it is written beside the unit files, never read by a
unit, and removed when the unit's file is saved.
"""

from __future__ import annotations

import contextlib
import os
import threading
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from tqdm.auto import tqdm

__all__ = ["PROGRESS_PREFIX", "ProgressFile", "read_progress", "trial_bar"]

#: File-name prefix of the progress files (a ``.tmp-`` name: swept on resume).
PROGRESS_PREFIX = ".tmp-progress-"


@dataclass(frozen=True)
class ProgressFile:
    """A picklable reporter: ``reporter(unit_id, done)`` records ``done`` trials.

    Writes ``folder / (PROGRESS_PREFIX + unit_id)`` through a rename, at most once per
    ``interval`` seconds per process unless ``final`` (so the cost stays far below a
    trial's). Errors writing it are ignored: progress is never worth failing a unit.
    """

    folder: Path
    """The run folder's ``units/``."""
    interval: float = 0.25
    """Seconds between two writes of the same process."""

    def __call__(self, unit_id: str, done: int, *, final: bool = False) -> None:
        """Record that ``unit_id`` has finished ``done`` trials."""
        now = time.monotonic()
        key = (self.folder, unit_id)
        if not final and now - _LAST_WRITE.get(key, -1e9) < self.interval:
            return
        _LAST_WRITE[key] = now
        path = self.folder / f"{PROGRESS_PREFIX}{unit_id}"
        tmp = path.with_name(f"{path.name}.{os.getpid()}")
        with contextlib.suppress(OSError):
            tmp.write_text(str(int(done)))
            os.replace(tmp, path)


# per-process throttle state of ProgressFile (kept outside the frozen, picklable object)
_LAST_WRITE: dict[tuple[Path, str], float] = {}


def read_progress(folder: Path, unit_ids: Sequence[str]) -> dict[str, int]:
    """Trials done per unit, from the progress files in ``folder`` (0 where none is
    readable: not started, or just finished and removed)."""
    out: dict[str, int] = {}
    for uid in unit_ids:
        try:
            out[uid] = int((folder / f"{PROGRESS_PREFIX}{uid}").read_text())
        except (OSError, ValueError):
            out[uid] = 0
    return out


@contextlib.contextmanager
def trial_bar(
    folder: Path,
    work: dict[str, int],
    *,
    enabled: bool,
    poll: float = 0.5,
    name: str = "trial",
) -> Iterator[tuple[ProgressFile, _Finished]]:
    """A progress bar over the trials of the units in ``work`` (unit id -> trials);
    ``name`` is what the bar calls a trial (``"episode"``, ``"frame"``).

    Yields ``(reporter, finished)``: give ``reporter`` to the units, and call
    ``finished(unit_id)`` when a unit's result is saved (its trials then count in full
    and its progress file is removed). A thread polls the files every ``poll`` seconds.
    Disabled, nothing is polled or drawn; the reporter still works (and costs a file
    write per ``interval``).
    """
    reporter = ProgressFile(folder)
    finished = _Finished(folder)
    if not enabled or not work:
        yield reporter, finished
        return
    bar = tqdm(total=sum(work.values()), desc=f"{name}s", unit=name, leave=False)
    stop = threading.Event()

    def refresh() -> None:
        done = frozenset(finished.done)  # one C-level copy: safe against the main thread
        seen = read_progress(folder, [u for u in work if u not in done])
        n = sum(work[u] for u in done) + sum(min(v, work[u]) for u, v in seen.items())
        bar.update(max(0, n - bar.n))

    def loop() -> None:
        while not stop.wait(poll):
            refresh()

    thread = threading.Thread(target=loop, name="sgeval-trial-progress", daemon=True)
    thread.start()
    try:
        yield reporter, finished
    except BaseException:
        # interrupted: leave at once (the poller is a daemon thread); Ctrl-C must stop
        # a run within a second or two
        stop.set()
        bar.close()
        raise
    stop.set()
    thread.join(poll + 1.0)
    refresh()  # the final count, whatever the last poll saw
    bar.close()


class _Finished:
    """Marks units finished and removes their progress files."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.done: set[str] = set()

    def __call__(self, unit_id: str) -> None:
        self.done.add(unit_id)
        with contextlib.suppress(OSError):
            (self.folder / f"{PROGRESS_PREFIX}{unit_id}").unlink(missing_ok=True)
