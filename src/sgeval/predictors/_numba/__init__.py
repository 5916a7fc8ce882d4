"""Compiled code of the SVR engines (numba), layered bottom-up:

* :mod:`.numerics`: exact arithmetic (intrinsics, ``exp``, ``ddot``, NumPy's sums);
* :mod:`.borrow`: borrowed views of state tuples (compiled loops without reference
  counting);
* :mod:`.window`: the state layout (:class:`~.window.State`, :class:`~.window.Scratch`,
  :class:`~.window.Params`), pushing inputs, the query point and the gamma rule;
* :mod:`.smo`: what both solvers share (two-variable step, intercept rule);
* :mod:`.libsvm`: the exact engine, libsvm's SMO bit for bit;
* :mod:`.warm`: the fast engine, a warm-started vectorised SMO;
* :mod:`.engine`: forecast and run, for either engine.

The functions that take a whole state tuple are inlined (``inline="always"``) into
:func:`.engine.forecast` and :func:`.engine.run`: passing a 15-array tuple to a function
that is not inlined costs more than many of the loops it runs (docs/performance.md).
Python calls the entry points with plain tuples of the NamedTuples' members, which
numba's dispatcher types faster (:func:`.window.as_state`).
"""
