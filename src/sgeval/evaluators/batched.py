"""Several independent sensor evaluators, one action each, evaluated side by side.

The SVR engines' compiled per-action loops and the evaluator's compiled
recursions release the GIL (numba ``nogil``), so the actions of different
evaluators run on different cores from a thread pool.  Each evaluator's state is
its own and no arithmetic is shared, so the results equal calling
:meth:`SensorEvaluator.evaluate_action` on each evaluator in turn, bit for bit.
"""

from __future__ import annotations

import os
import weakref
from collections.abc import Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

from sgeval._validation import MAX_INPUT, as_bounded_array, check_int
from sgeval.errors import ConfigError, InputError, LifecycleError, describe
from sgeval.evaluators.sensor import Evaluation, SensorEvaluator

__all__ = ["BatchedSensorEvaluator"]


class BatchedSensorEvaluator:
    """``n`` independent :class:`SensorEvaluator` objects evaluated one action each per call.

    Args:
        evaluators: the evaluators (distinct objects with distinct predictors: two
            evaluators sharing state could not run concurrently).
        jobs: worker threads, >= 1; ``None`` uses every core (``os.cpu_count()``).
            With 1, or one action to evaluate, everything runs in the calling thread.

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

    @property
    def evaluators(self) -> tuple[SensorEvaluator, ...]:
        """The evaluators, in order."""
        return self._evaluators

    def __len__(self) -> int:
        return len(self._evaluators)

    def evaluate_actions(self, actions: Sequence[Any]) -> list[tuple[float, Evaluation] | None]:
        """Evaluate one action for each evaluator, in parallel threads.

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
                the others have evaluated their actions.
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
            x = as_bounded_array(f"actions[{i}]", psis, bound=MAX_INPUT)
            if x.ndim != 1 or x.shape[0] == 0:
                raise InputError(f"actions[{i}] must be a non-empty 1-D array, got shape {x.shape}")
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
        pool = self._executor()
        futures: list[tuple[int, Future[tuple[float, Evaluation]]]] = [
            (i, pool.submit(ev.evaluate_action, x)) for i, ev, x in work
        ]
        first_error: BaseException | None = None
        for i, fut in futures:  # wait for every action, then raise the first failure
            try:
                out[i] = fut.result()
            except BaseException as exc:  # re-raised below, in env order
                if first_error is None:
                    first_error = exc
        if first_error is not None:
            raise first_error
        return out

    def _executor(self) -> ThreadPoolExecutor:
        if self._pool is None:
            workers = min(self.jobs, len(self._evaluators))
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
