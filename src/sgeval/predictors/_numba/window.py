"""The training window of the SVR engines: state layout, inputs in, query and gamma out.

One predictor's state is a few preallocated arrays, bundled in :class:`State`, so the
per-input loop never touches Python objects; :class:`Scratch` holds the rows that a
forecast overwrites and :class:`Params` the settings.  Protocol (what the pairs are):
:mod:`sgeval.predictors.svr`.

* ``hist`` (cap,): the last inputs since reset, oldest first (``ints[I_HLEN]`` valid);
* ``ints`` (8,) int64 and ``fl`` (4,) float64: see the ``I_*`` and ``F_*`` constants;
* the training pairs, oldest first: ``PX`` (ms, d) inputs, ``Py`` (ms,) targets, ``xsq``
  (ms,) squared norms, ``D`` (ms, ms) squared distances, ``K`` (ms, ms) kernel values,
  ``qdiag`` (ms,) the kernel diagonal in double, ``kvalid`` (ms,) int8: 1 where a kernel
  row is valid for ``fl[F_KGAMMA]``; the fast engine's warm start ``ap``, ``an`` (ms,)
  (``alpha`` and ``alpha*``), ``fv`` (ms,) its ``f = K (alpha - alpha*)`` (``ints[I_FV]``
  entries valid) and ``R``/``rvalid`` (reciprocal curvatures).  When ``max_samples``
  pairs are held, a new pair shifts them all by one.

KRR and RLS keep ``hist`` and the first two counters in the same layout and share
:func:`append_history`; KRR forms its pairs with :func:`completes_pair` and
:func:`store_pair` too.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from sgeval.predictors._numba.numerics import dot_form, fma, np_mean, np_var

__all__ = [
    "F_FORECAST",
    "F_KGAMMA",
    "I_CACHED",
    "I_FV",
    "I_HLEN",
    "I_N",
    "I_NP",
    "Params",
    "Scratch",
    "State",
    "allocate",
    "append_history",
    "as_params",
    "as_scratch",
    "as_state",
    "clear",
    "completes_pair",
    "fallback_mean",
    "fill_toeplitz",
    "is_toeplitz",
    "push",
    "push_history",
    "query_point",
    "scale_gamma",
    "store_pair",
]

I_N = 0  # inputs seen since reset
I_HLEN = 1  # valid entries of hist
I_NP = 2  # training pairs held
I_CACHED = 3  # 1 when fl[F_FORECAST] holds the forecast for the current state
I_FV = 4  # fast engine: leading pairs whose f = K (alpha - alpha*) in fv is up to date

F_KGAMMA = 0  # gamma for which the valid kernel rows were computed (NaN: none)
F_FORECAST = 1  # cached forecast


class State(NamedTuple):
    """The arrays of one SVR predictor (both numba engines; the layout above)."""

    hist: Any
    """(cap,) the last inputs since reset."""
    ints: Any
    """(8,) int64 counters (``I_*``)."""
    fl: Any
    """(4,) float64 (``F_*``)."""
    PX: Any
    """(ms, d) pair inputs."""
    Py: Any
    """(ms,) pair targets."""
    xsq: Any
    """(ms,) squared norms of the pair inputs."""
    D: Any
    """(ms, ms) squared distances."""
    Dtri: Any
    """(ms (ms + 1) / 2,) their lower triangle, row after row (the fast engine's kernel
    pass reads it in one flat loop)."""
    K: Any
    """(ms, ms) kernel values (exact engine: float32-rounded, libsvm's ``Qfloat``)."""
    qdiag: Any
    """(ms,) kernel diagonal in double."""
    kvalid: Any
    """(ms,) int8, 1 where a kernel row is valid for ``fl[F_KGAMMA]``."""
    ap: Any
    """(ms,) fast engine: warm-start ``alpha``."""
    an: Any
    """(ms,) fast engine: warm-start ``alpha*``."""
    fv: Any
    """(ms,) fast engine: ``f = K (alpha - alpha*)`` (``ints[I_FV]`` leading entries valid)."""
    R: Any
    """(ms, ms) fast engine: ``1 / quad_ij`` (the curvature of the pair ``i, j``), row
    ``i`` valid where ``rvalid[i] == 1``: the partner search multiplies instead of dividing."""
    rvalid: Any
    """(ms,) int8, 1 where a row of ``R`` is valid for the kernel held."""


class Scratch(NamedTuple):
    """Rows a forecast overwrites (nothing here outlives one forecast)."""

    alpha: Any
    """(2 ms,) libsvm: the ``2l`` multipliers, ``alpha`` first, then ``alpha*``."""
    G: Any
    """(2 ms,) libsvm: their gradients."""
    Gbar: Any
    """(2 ms,) libsvm: ``G_bar``, the gradient part of the variables at the upper bound."""
    p: Any
    """(2 ms,) libsvm: the linear term of the dual."""
    QD: Any
    """(2 ms,) libsvm: the diagonal of ``Q``."""
    coef: Any
    """(ms,) libsvm's result: ``alpha - alpha*`` in training order."""
    y: Any
    """(2 ms,) int8 libsvm: the signs ``+1`` / ``-1`` of the variables."""
    status: Any
    """(2 ms,) int8 libsvm: LOWER, UPPER or FREE."""
    active: Any
    """(2 ms,) int64 libsvm: original position of each variable (shrinking permutes)."""
    idx: Any
    """(2 ms,) int64 libsvm: the pair of each variable."""
    events: Any
    """(2 ms,) int64 libsvm: the deferred ``G_bar`` updates."""
    beta: Any
    """(ms,) fast engine: ``alpha - alpha*``."""
    gp: Any
    """(ms,) fast engine: the gradients ``epsilon - y + f`` of the alphas during a solve
    (and the Toeplitz kernel row before it)."""
    v0: Any
    """(ms d,) the query point; the gamma rule's copy of ``X``."""
    v1: Any
    """(ms d,) the difference vector of the prediction; the gamma rule's scratch; the fast
    engine's new column of ``R``."""
    tri: Any
    """(ms (ms + 1) / 2,) fast engine: the kernel's lower triangle, row after row (its
    values, before they go to ``K``)."""
    toe: Any
    """(2 ms - 1,) fast engine: the row of a Toeplitz kernel as a palindrome,
    ``toe[ms - 1 + k] = e[|k|]``, so that row ``s`` of ``K`` is ``toe[ms - 1 - s:]``."""


class Params(NamedTuple):
    """Settings of the numba engines."""

    exact: bool
    """The bit-exact libsvm solver (else the warm-started fast one)."""
    time_features: bool
    """Time-index features (else AR)."""
    window: int
    """AR window."""
    min_samples: int
    """Fewest pairs for which an SVR is fitted."""
    C: float
    """Box constraint."""
    epsilon: float
    """Half-width of the tube."""
    gamma: float
    """RBF width; <= 0 selects the "scale" rule."""
    tol: float
    """Stopping tolerance (maximal violating pair)."""
    shrinking: bool
    """libsvm's shrinking (exact engine only)."""
    max_iter: int
    """Iteration limit, -1 for none."""
    dot_fused: bool
    """Dot products (pair distances, the exact engine's prediction) as sequential fused
    multiply-adds, else as plain products added in order: the exact engine takes the
    form of the installed BLAS (:func:`sgeval.predictors.blas.ddot_form`), the fast one
    always fuses (the same results on every CPU)."""


def allocate(max_samples: int, dim: int, cap: int) -> tuple[State, Scratch]:
    """Zeroed state (no input seen, no kernel held) and scratch for ``max_samples`` pairs
    of dimension ``dim`` and a history of ``cap`` inputs."""
    ms, d = max_samples, dim

    def f64(*shape: int) -> Any:
        return np.zeros(shape, dtype=np.float64)

    state = State(
        hist=f64(cap),
        ints=np.zeros(8, dtype=np.int64),
        fl=np.full(4, np.nan, dtype=np.float64),
        PX=f64(ms, d),
        Py=f64(ms),
        xsq=f64(ms),
        D=f64(ms, ms),
        Dtri=f64(ms * (ms + 1) // 2),
        K=f64(ms, ms),
        qdiag=f64(ms),
        kvalid=np.zeros(ms, dtype=np.int8),
        ap=f64(ms),
        an=f64(ms),
        fv=f64(ms),
        R=f64(ms, ms),
        rvalid=np.zeros(ms, dtype=np.int8),
    )
    scratch = Scratch(
        alpha=f64(2 * ms),
        G=f64(2 * ms),
        Gbar=f64(2 * ms),
        p=f64(2 * ms),
        QD=f64(2 * ms),
        coef=f64(ms),
        y=np.zeros(2 * ms, dtype=np.int8),
        status=np.zeros(2 * ms, dtype=np.int8),
        active=np.zeros(2 * ms, dtype=np.int64),
        idx=np.zeros(2 * ms, dtype=np.int64),
        events=np.zeros(2 * ms, dtype=np.int64),
        beta=f64(ms),
        gp=f64(ms),
        v0=f64(ms * d),
        v1=f64(ms * d),
        tri=f64(ms * (ms + 1) // 2),
        toe=f64(2 * ms - 1),
    )
    return state, scratch


# Python hands the state to the compiled entry points as plain tuples (``tuple(st)``):
# numba's dispatcher types a plain tuple in C and a NamedTuple in Python, which is
# slower (docs/performance.md, "Plain tuples for the state").  These rebuild the
# NamedTuples inside, from either form, at no cost.


@njit(cache=True, inline="always")
def as_state(st: Any) -> State:
    """``st`` (a :class:`State` or a plain tuple of its arrays, in order) as a State."""
    return State(*st)


@njit(cache=True, inline="always")
def as_scratch(sc: Any) -> Scratch:
    """``sc`` (a :class:`Scratch` or a plain tuple of its arrays, in order) as a Scratch."""
    return Scratch(*sc)


@njit(cache=True, inline="always")
def as_params(pr: Any) -> Params:
    """``pr`` (a :class:`Params` or a plain tuple of its values, in order) as Params."""
    return Params(*pr)


@njit(cache=True, error_model="numpy", nogil=True)
def clear(state: Any) -> None:
    """Forget every input in place: no input, no pair, no kernel row and no forecast held.

    Equivalent to a fresh :func:`allocate` for every reader: the arrays of pairs,
    distances, kernel and reciprocal rows keep stale entries, but each is written before
    it is read (pairs and distance rows by :func:`push`, kernel and reciprocal rows where
    ``kvalid``/``rvalid`` are 0).  The warm start ``ap``, ``an`` and ``fv`` are zeroed, as
    a state dict exports them.  No allocation, and no GIL (``reset`` at every action).
    ``state`` is a :class:`State` or the plain tuple of its arrays (:func:`as_state`).
    """
    st = as_state(state)
    st.ints[:] = 0
    st.fl[:] = np.nan
    st.kvalid[:] = 0
    st.rvalid[:] = 0
    st.ap[:] = 0.0
    st.an[:] = 0.0
    st.fv[:] = 0.0


# --------------------------------------------------------------------------- inputs in


@njit(cache=True, error_model="numpy", inline="always")
def append_history(hist: Any, ints: Any, psi: float) -> None:
    """Append ``psi`` to the history (dropping the oldest when full); count the input."""
    hlen = ints[I_HLEN]
    cap = hist.shape[0]
    if hlen < cap:
        hist[hlen] = psi
        ints[I_HLEN] = hlen + 1
    else:
        for i in range(cap - 1):
            hist[i] = hist[i + 1]
        hist[cap - 1] = psi
    ints[I_N] += 1


@njit(cache=True, error_model="numpy", inline="always")
def completes_pair(ints: Any, time_features: bool, window: int) -> bool:
    """Whether the input about to be appended completes a training pair: every input
    with time features, else each once ``window`` inputs are held."""
    return time_features or (ints[I_N] >= window and ints[I_HLEN] >= window)


@njit(cache=True, error_model="numpy", inline="always")
def store_pair(
    PX: Any, Py: Any, s: int, hist: Any, ints: Any, psi: float, time_features: bool, window: int
) -> None:
    """Row ``s`` of the pairs for the input ``psi`` about to be appended: ``X = [n]``
    (time features) or the last ``window`` inputs, ``y = psi``."""
    if time_features:
        PX[s, 0] = float(ints[I_N])
    else:
        hlen = ints[I_HLEN]
        for d in range(window):
            PX[s, d] = hist[hlen - window + d]
    Py[s] = psi


@njit(cache=True, error_model="numpy", inline="always")
def push(st: State, pr: Params, psi: float) -> None:
    """Append one input; store the training pair it completes and its distance row.

    When ``max_samples`` pairs are already held the oldest leaves and the
    newcomer takes over its ``ap``/``an``: its coefficient ``alpha - alpha*``
    passes to the new pair, which keeps ``sum(alpha - alpha*) = 0`` and the box
    constraints for the fast engine's warm start.  Otherwise the new pair starts
    from ``alpha = alpha* = 0``.
    """
    hist = st.hist
    ints = st.ints
    PX = st.PX
    Py = st.Py
    xsq = st.xsq
    D = st.D
    Dtri = st.Dtri
    K = st.K
    ap = st.ap
    an = st.an
    ms = Py.shape[0]
    # (hlen >= window holds once n >= window, except while load_state_dict replays)
    if completes_pair(ints, pr.time_features, pr.window):
        npairs = ints[I_NP]
        if npairs == ms:
            ints[I_FV] = 0  # the newcomer inherits a coefficient: f changes everywhere
            keep_p = ap[0]
            keep_n = an[0]
            for r in range(ms - 1):
                for c in range(PX.shape[1]):
                    PX[r, c] = PX[r + 1, c]
                Py[r] = Py[r + 1]
                xsq[r] = xsq[r + 1]
                st.qdiag[r] = st.qdiag[r + 1]
                st.kvalid[r] = st.kvalid[r + 1]
                ap[r] = ap[r + 1]
                an[r] = an[r + 1]
                for c in range(ms - 1):
                    D[r, c] = D[r + 1, c + 1]
                    K[r, c] = K[r + 1, c + 1]
                # row r + 1 of the triangle less its first entry becomes row r (forward:
                # every entry moves to a lower index)
                src = (r + 1) * (r + 2) // 2 + 1
                dst = r * (r + 1) // 2
                for c in range(r + 1):
                    Dtri[dst + c] = Dtri[src + c]
            s = ms - 1
            ap[s] = keep_p
            an[s] = keep_n
        else:
            s = npairs
            ints[I_NP] = npairs + 1
            ap[s] = 0.0
            an[s] = 0.0
        store_pair(PX, Py, s, hist, ints, psi, pr.time_features, pr.window)
        xs = PX[s]
        xsq[s] = dot_form(xs, xs, pr.dot_fused)
        # libsvm's training distance: (|x_i|^2 + |x_j|^2) - 2 x_i.x_j (symmetric); the
        # dot products are dot_fma's (or dot_plain's), accumulated feature by feature
        # over the whole row (the same operations in the same order) so that the row
        # loops vectorise
        drow = D[s]
        for t in range(s + 1):
            drow[t] = 0.0
        for j in range(PX.shape[1]):
            xj = xs[j]
            if pr.dot_fused:
                for t in range(s + 1):
                    drow[t] = fma(xj, PX[t, j], drow[t])
            else:
                for t in range(s + 1):
                    drow[t] = drow[t] + xj * PX[t, j]
        for t in range(s + 1):
            drow[t] = (xsq[s] + xsq[t]) - 2.0 * drow[t]
        for t in range(s):
            D[t, s] = drow[t]
        base = s * (s + 1) // 2
        for t in range(s + 1):
            Dtri[base + t] = drow[t]
        st.kvalid[s] = 0
    append_history(hist, ints, psi)
    ints[I_CACHED] = 0


@njit(cache=True, error_model="numpy")
def push_history(state: Any, psi: float) -> None:
    """Append one input to the history only (the ``"sklearn"`` engine forms its pairs
    in Python).  ``state`` as for :func:`clear`."""
    st = as_state(state)
    append_history(st.hist, st.ints, psi)
    st.ints[I_CACHED] = 0


# --------------------------------------------------------------------------- query, gamma


@njit(cache=True, error_model="numpy")
def query_point(hist: Any, ints: Any, q: Any, time_features: bool) -> None:
    """The point at which the next input is forecast."""
    if time_features:
        q[0] = float(ints[I_N])
    else:
        k = q.shape[0]
        hlen = ints[I_HLEN]
        for d in range(k):
            q[d] = hist[hlen - k + d]


@njit(cache=True, error_model="numpy")
def fallback_mean(hist: Any, ints: Any) -> float:
    """Ambiguity A9: the mean of the inputs so far (NumPy's summation), 0 before any."""
    if ints[I_N] == 0:
        return 0.0
    return np_mean(hist, ints[I_HLEN])


@njit(cache=True, error_model="numpy")
def scale_gamma(PX: Any, npairs: int, tmp: Any, tmp2: Any) -> float:
    """scikit-learn's ``gamma="scale"``: ``1 / (d * X.var())``, or 1 if the variance is 0
    (or so small that the quotient overflows)."""
    d = PX.shape[1]
    m = 0
    for c in range(npairs):
        for j in range(d):
            tmp[m] = PX[c, j]
            m += 1
    var = np_var(tmp, m, tmp2)
    if var != 0.0:
        g = 1.0 / (d * var)
        # a variance so small that 1 / (d var) overflows counts as zero (scikit-learn
        # would fit with gamma = inf and fail on the non-finite coefficients)
        if math.isfinite(g):
            return g
    return 1.0


@njit(cache=True, error_model="numpy")
def is_toeplitz(PX: Any, n: int, time_features: bool) -> bool:
    """With time features the squared distances are exactly ``(s - t)^2`` (integers far
    below 2^53), so the kernel matrix is Toeplitz: ``n`` exp evaluations suffice."""
    return time_features and n > 0 and PX[n - 1, 0] < 2.0**25


@njit(cache=True, error_model="numpy")
def fill_toeplitz(K: Any, e: Any, n: int) -> None:
    """``K[s, t] = e[|s - t|]`` for ``s, t < n``: row 0 is ``e``, and each further row is
    the one above shifted right by one (``K[s, t] = K[s - 1, t - 1]``) with ``e[s]`` in
    front: contiguous copies, which vectorise (the reversed reads of ``e[s - t]`` did
    not, and took about 3x as long)."""
    if n == 0:
        return
    row = K[0]
    for t in range(n):
        row[t] = e[t]
    for s in range(1, n):
        prev = K[s - 1]
        row = K[s]
        row[0] = e[s]
        for t in range(1, n):
            row[t] = prev[t - 1]
