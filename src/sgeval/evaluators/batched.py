"""Several independent sensor evaluators, one action each, evaluated side by side.

The SVR engines' compiled per-action loops and the evaluator's compiled
recursions release the GIL (numba ``nogil``), so the actions of different
evaluators run on different cores from a thread pool.  Each evaluator's state is
its own and no arithmetic is shared, so the results equal calling
:meth:`SensorEvaluator.evaluate_action` on each evaluator in turn, bit for bit.
"""

from __future__ import annotations

import os
import threading
import time
import weakref
from collections.abc import Sequence
from concurrent.futures import CancelledError, ThreadPoolExecutor
from typing import Any

from sgeval._validation import check_int
from sgeval.errors import ConfigError, InputError, LifecycleError, describe
from sgeval.evaluators._checks import action_inputs
from sgeval.evaluators.sensor import Evaluation, SensorEvaluator

__all__ = ["BatchedSensorEvaluator"]


class BatchedSensorEvaluator:
    """``n`` independent :class:`SensorEvaluator` objects evaluated one action each per call.

    Args:
        evaluators: the evaluators (distinct objects with distinct predictors: two
            evaluators sharing state could not run concurrently).
        jobs: threads evaluating, >= 1, the calling thread included (it takes actions
            too; ``jobs - 1`` pool threads help); ``None`` uses every core
            (``os.cpu_count()``). With 1, or one action to evaluate, everything runs in
            the calling thread.

    Raises:
        ConfigError: no evaluators, an element that is not a ``SensorEvaluator``, an
            evaluator or predictor object given twice, or a bad ``jobs``.

    Example:
        >>> import numpy as np
        >>> batch = BatchedSensorEvaluator([SensorEvaluator(predictor="last") for _ in range(2)])
        >>> out = batch.evaluate_actions([np.zeros(5), None])
        >>> out[1] is None, out[0][1].E.shape
        (True, (5,))
        >>> batch.close()
    """

    def __init__(self, evaluators: Sequence[SensorEvaluator], *, jobs: int | None = None) -> None:
        evs = tuple(evaluators) if isinstance(evaluators, Sequence) else None
        if not evs:
            raise ConfigError(
                f"evaluators must be a non-empty sequence of SensorEvaluator, "
                f"got {describe(evaluators)}"
            )
        for i, ev in enumerate(evs):
            if not isinstance(ev, SensorEvaluator):
                raise ConfigError(f"evaluators[{i}] must be a SensorEvaluator, got {describe(ev)}")
        if len({id(ev) for ev in evs}) != len(evs):
            raise ConfigError("evaluators must be distinct objects, got one object twice")
        if len({id(ev.predictor) for ev in evs}) != len(evs):
            raise ConfigError("evaluators must have distinct predictor objects, got one shared")
        self.jobs = (os.cpu_count() or 1) if jobs is None else check_int("jobs", jobs, minimum=1)
        self._evaluators = evs
        self._pool: ThreadPoolExecutor | None = None
        self._cost = [0.0] * len(evs)  # each evaluator's last action, seconds

    @property
    def evaluators(self) -> tuple[SensorEvaluator, ...]:
        """The evaluators, in order."""
        return self._evaluators

    def __len__(self) -> int:
        return len(self._evaluators)

    def evaluate_actions(self, actions: Sequence[Any]) -> list[tuple[float, Evaluation] | None]:
        """Evaluate one action for each evaluator, in parallel threads.

        Each thread takes the next action as it becomes free, the evaluators whose last
        action took longest first; results do not depend on the order.

        Args:
            actions: one entry per evaluator: the action's inputs, shape ``(n_i,)`` with
                ``n_i >= 1`` (lengths may differ), or ``None`` to leave that evaluator
                untouched.

        Returns:
            per evaluator, ``(R, records)`` as :meth:`SensorEvaluator.evaluate_action`
            returns it, or ``None`` where the action was ``None``.

        Raises:
            InputError: wrong number of actions, or an action that is not a non-empty
                1-D array of finite numbers within ``+-MAX_INPUT``; checked for every
                action before any is evaluated, so nothing changes.
            LifecycleError: an evaluator has an open action (nothing changes).
            PredictorError: a forecast was not finite; that evaluator is unchanged and
                the others have evaluated their actions (the first failure in evaluator
                order is raised).

        An interrupt (``KeyboardInterrupt``, any non-``Exception``) starts no further
        action: it is raised once the running ones have finished, the evaluators not
        reached unchanged.
        """
        if not isinstance(actions, Sequence) or len(actions) != len(self._evaluators):
            raise InputError(
                f"actions must be a sequence of {len(self._evaluators)} arrays or None "
                f"(one per evaluator), got {describe(actions)}"
            )
        work: list[tuple[int, SensorEvaluator, Any]] = []
        for i, (ev, psis) in enumerate(zip(self._evaluators, actions, strict=True)):
            if psis is None:
                continue
            x = action_inputs(f"actions[{i}]", psis)
            if ev.in_action:
                raise LifecycleError(
                    f"evaluators[{i}] has an open action; end it before evaluate_actions()"
                )
            work.append((i, ev, x))
        out: list[tuple[float, Evaluation] | None] = [None] * len(self._evaluators)
        if self.jobs == 1 or len(work) <= 1:
            for i, ev, x in work:
                out[i] = ev.evaluate_action(x)
            return out
        self._run_parallel(work, out)
        return out

    def _run_parallel(self, work: list[tuple[int, SensorEvaluator, Any]], out: list[Any]) -> None:
        """Evaluate ``work`` in the pool's threads and this one, each taking the next
        action as it becomes free; raise the first failure (in evaluator order) once all
        have finished."""
        # Longest first (by each evaluator's last time): less of the last action runs alone.
        cost = self._cost
        work.sort(key=lambda item: -cost[item[0]])
        errors: dict[int, BaseException] = {}
        pending = iter(work)
        take = threading.Lock()
        stop = threading.Event()  # an interrupt: start nothing new

        def drain() -> None:
            while not stop.is_set():
                with take:
                    item = next(pending, None)
                if item is None:
                    return
                i, ev, x = item
                t0 = time.perf_counter()
                try:
                    out[i] = ev.evaluate_action(x)
                except BaseException as exc:  # re-raised below, in evaluator order
                    errors[i] = exc
                    if not isinstance(exc, Exception):
                        stop.set()
                cost[i] = time.perf_counter() - t0

        pool = self._executor()
        helpers = [pool.submit(drain) for _ in range(_pool_size(self.jobs, len(work)))]
        interrupt: BaseException | None = None
        try:
            drain()
        except BaseException as exc:  # raised between two actions: finish the others first
            interrupt = exc
            stop.set()
        for fut in helpers:
            while True:
                try:
                    failed = fut.exception()  # waits; drain() itself catches every failure
                except CancelledError:
                    break
                except BaseException as exc:  # an interrupt while waiting: keep waiting
                    interrupt = interrupt or exc
                    stop.set()
                    continue
                interrupt = interrupt or failed
                break
        if interrupt is not None:
            raise interrupt
        first = [errors[i] for i in sorted(errors)]
        fatal = [exc for exc in first if not isinstance(exc, Exception)]
        if fatal or first:
            raise (fatal or first)[0]

    def _executor(self) -> ThreadPoolExecutor:
        if self._pool is None:
            workers = _pool_size(self.jobs, len(self._evaluators))
            self._pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="sgeval")
            weakref.finalize(self, self._pool.shutdown, wait=False)
        return self._pool

    def close(self) -> None:
        """Stop the worker threads (a later call starts new ones)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None

    def __enter__(self) -> BatchedSensorEvaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"BatchedSensorEvaluator(n={len(self._evaluators)}, jobs={self.jobs})"


def _pool_size(jobs: int, n: int) -> int:
    """Worker threads for ``jobs`` threads in all and ``n`` actions: the calling thread
    is one of them."""
    return max(1, min(jobs, n) - 1)
