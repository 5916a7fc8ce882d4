"""Common checks run over every public intrinsic-reward module (issue 10).

In the spirit of scikit-learn's estimator checks: every concrete
:class:`~sgeval.rewards.IntrinsicReward` subclass exported by ``sgeval.rewards`` is
discovered from the package's public API and put through the same generic checks,
one test id per ``(module, check)``. A new module is picked up automatically and
has to pass them all, or say why not below.

How a module is built: :data:`SMALL_KWARGS` fills the constructor parameters that the
signature names (tiny networks, the cheap ``"last"`` predictor); a required
parameter missing from it fails ``discovery`` with a message saying to add it.

What a module may relax, each with the docstring sentence that allows it, goes in
:data:`TRAITS`; a check a module cannot run at all goes in :data:`MARKS` (an explicit
skip or xfail with its reason). Everything not listed is held to the strict default.
"""

from __future__ import annotations

import copy
import inspect
import pickle
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np
import pytest
from gymnasium import spaces

import sgeval.rewards
from sgeval.errors import SGEvalError
from sgeval.rewards import IntrinsicReward, RunningMoments, TransitionBatch

# ------------------------------------------------------------------ the tables

#: Modules that must be discovered (the discovery is from ``__all__``; this guards it).
KNOWN = {"CountReward", "ICMReward", "RNDReward", "SGEReward"}

OBS_SPACE = spaces.Box(-3.0, 3.0, shape=(3,), dtype=np.float32)
ACT_SPACE = spaces.Discrete(3)
N_INPUTS = 8  # sensor inputs per action (read by SGE)

#: Constructor arguments by parameter name, passed where the signature has them.
SMALL_KWARGS: dict[str, Any] = {
    "observation_space": OBS_SPACE,
    "action_space": ACT_SPACE,
    "feature_dim": 4,
    "hidden_dim": 8,
    "predictor": "last",
}


@dataclass(frozen=True)
class Traits:
    """Documented relaxations of the strict default (each field's reason in TRAITS)."""

    #: The seed drives a random draw, so another seed changes the rewards.
    seeded: bool = True
    #: ``compute`` with ``normalize=False`` leaves the module unchanged.
    compute_is_pure: bool = True
    #: Each env has its own state: n envs in one module equal n one-env modules.
    envs_independent: bool = True
    #: Keeps state per env (so a batch of another n_envs must be refused by compute).
    per_env_state: bool = True
    #: ... and by update too.
    per_env_update: bool = True
    #: Reads observations through an observation space (dtype and shape checked).
    typed_observations: bool = True
    #: Exact (bitwise) equality of the batch and one-by-one paths is promised.
    split_exact: bool = True


#: Per module: the relaxed traits and, for each, the docstring that documents it.
TRAITS: dict[str, tuple[Traits, str]] = {
    "CountReward": (
        Traits(seeded=False, envs_independent=False, per_env_state=False, typed_observations=False),
        "a count table draws nothing (the seed is only recorded) and is one table for "
        "all envs ('1 / sqrt(n(s'))' over a table of visit counts); it has no observation "
        "space: any observation the key maps to a hashable key is a state",
    ),
    "SGEReward": (
        Traits(seeded=False, compute_is_pure=False, per_env_update=False),
        "'SGE draws no random numbers; the seed is kept for the state_dict only'; "
        "'compute consumes the stream' (base: 'except for modules that evaluate a "
        "stream'); 'update learns nothing'",
    ),
    "ICMReward": (
        Traits(envs_independent=False, per_env_state=False, split_exact=False),
        "one set of networks for all envs; float32 networks promise no bitwise equality "
        "across batch sizes",
    ),
    "RNDReward": (
        Traits(envs_independent=False, per_env_update=False, split_exact=False),
        "one set of networks for all envs, but 'each env keeps a running return' that "
        "only compute advances; float32 networks promise no bitwise equality across "
        "batch sizes",
    ),
}

#: ``(module, check) -> (kind, reason)`` with kind ``"skip"`` or ``"xfail"`` (strict).
MARKS: dict[tuple[str, str], tuple[str, str]] = {}


# ------------------------------------------------------------------ discovery


def discover() -> list[type[IntrinsicReward]]:
    """The concrete IntrinsicReward classes of ``sgeval.rewards.__all__``."""
    found = []
    for name in sgeval.rewards.__all__:
        obj = getattr(sgeval.rewards, name)
        if (
            isinstance(obj, type)
            and issubclass(obj, IntrinsicReward)
            and not inspect.isabstract(obj)
        ):
            found.append(obj)
    return sorted(found, key=lambda c: c.__name__)


MODULES = discover()


def traits(cls: type) -> Traits:
    return TRAITS.get(cls.__name__, (Traits(), ""))[0]


def build(cls: type[IntrinsicReward], **kw: Any) -> IntrinsicReward:
    """``cls`` with tiny settings from SMALL_KWARGS plus ``kw``."""
    params = inspect.signature(cls).parameters
    args = {k: v for k, v in SMALL_KWARGS.items() if k in params}
    missing = [
        p.name
        for p in params.values()
        if p.default is inspect.Parameter.empty
        and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
        and p.name not in args
    ]
    assert not missing, f"{cls.__name__} needs {missing}: add them to SMALL_KWARGS"
    return cls(**args, **kw)


def ready(
    cls: type[IntrinsicReward], seed: int | None = 0, n_envs: int | None = None, **kw: Any
) -> IntrinsicReward:
    """A built module, reset (skipped where an optional dependency is missing)."""
    module = build(cls, **kw)
    try:
        module.reset(seed, n_envs=n_envs)
    except ImportError as exc:  # torch is an optional extra
        pytest.skip(f"{cls.__name__} needs an optional dependency: {exc}")
    return module


@pytest.fixture(autouse=True, scope="module")
def _one_torch_thread() -> Iterator[None]:
    try:
        import torch
    except ImportError:
        yield
        return
    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(previous)


# ------------------------------------------------------------------ inputs


def make_batch(rng: np.random.Generator, n_steps: int = 3, n_envs: int = 2) -> TransitionBatch:
    """Observations on a small grid (so counts repeat), Discrete actions, sensors."""
    return TransitionBatch(
        obs=rng.integers(-1, 2, size=(n_steps, n_envs, 3)).astype(np.float32),
        actions=rng.integers(0, 3, size=(n_steps, n_envs)),
        next_obs=rng.integers(-1, 2, size=(n_steps, n_envs, 3)).astype(np.float32),
        sensors=2.5 * rng.uniform(-1.0, 1.0, size=(n_steps, n_envs, N_INPUTS)),
    )


def stream(seed: int, n: int, n_steps: int = 3, n_envs: int = 2) -> list[TransitionBatch]:
    rng = np.random.default_rng(seed)
    return [make_batch(rng, n_steps, n_envs) for _ in range(n)]


def with_fields(batch: TransitionBatch, **fields: Any) -> TransitionBatch:
    kw = {k: getattr(batch, k) for k in ("obs", "actions", "next_obs", "sensors", "valid")}
    kw.update(fields)
    return TransitionBatch(**kw)


def run(module: IntrinsicReward, batches: list[TransitionBatch]) -> list[Any]:
    """compute then update on each batch; per batch (rewards, components)."""
    out = []
    for b in batches:
        rewards = module.compute(b)
        out.append((rewards, dict(module.components)))
        module.update(b)
    return out


# ------------------------------------------------------------------ comparison


def _is_tensor(x: Any) -> bool:
    return type(x).__module__.startswith("torch") and hasattr(x, "detach")


def differences(a: Any, b: Any, path: str = "") -> list[str]:
    """Paths where ``a`` and ``b`` differ (arrays and tensors bitwise, NaN == NaN)."""
    if _is_tensor(a) or _is_tensor(b):
        if not (_is_tensor(a) and _is_tensor(b)):
            return [f"{path}: tensor vs {type(b).__name__}"]
        if a.dtype != b.dtype or a.shape != b.shape:
            return [f"{path}: {a.dtype}{tuple(a.shape)} vs {b.dtype}{tuple(b.shape)}"]
        a, b = a.detach().cpu().numpy(), b.detach().cpu().numpy()
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.dtype != b.dtype or a.shape != b.shape:
            return [f"{path}: {a.dtype}{a.shape} vs {b.dtype}{b.shape}"]
        same = np.array_equal(a, b, equal_nan=a.dtype.kind in "fc")
        return [] if same else [f"{path}: values differ"]
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        if set(a) != set(b):
            return [f"{path}: keys {sorted(map(str, a))} vs {sorted(map(str, b))}"]
        return [d for k in a for d in differences(a[k], b[k], f"{path}[{k!r}]")]
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        if type(a) is not type(b) or len(a) != len(b):
            return [f"{path}: {type(a).__name__}[{len(a)}] vs {type(b).__name__}[{len(b)}]"]
        return [
            d
            for i, (x, y) in enumerate(zip(a, b, strict=True))
            for d in differences(x, y, f"{path}[{i}]")
        ]
    if isinstance(a, float) and isinstance(b, float) and np.isnan(a) and np.isnan(b):
        return []
    if type(a) is not type(b) or a != b:
        return [f"{path}: {a!r:.60} vs {b!r:.60}"]
    return []


def assert_same(a: Any, b: Any, what: str) -> None:
    diff = differences(a, b)
    assert not diff, f"{what} differ at: " + "; ".join(diff[:8])


def assert_close(a: Any, b: Any, exact: bool, what: str) -> None:
    if exact:
        assert_same(a, b, what)
    else:
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-7, err_msg=what)


def snapshot(module: IntrinsicReward) -> dict[str, Any]:
    """Everything observable of a reset module: its state and its last components."""
    return {"state": module.state_dict(), "components": copy.deepcopy(module.components)}


# ------------------------------------------------------------------ the checks


def check_determinism(cls: type[IntrinsicReward]) -> None:
    """Same seed, same inputs: identical rewards, components and final state."""
    batches = stream(1, 4)
    a, b = ready(cls, 7, decay=0.1, normalize=True), ready(cls, 7, decay=0.1, normalize=True)
    assert_same(run(a, batches), run(b, batches), "rewards and components")
    assert_same(a.state_dict(), b.state_dict(), "final states")


def check_seed_dependence(cls: type[IntrinsicReward]) -> None:
    """Another seed changes the rewards, or (documented seed-free) changes nothing."""
    batches = stream(2, 3)
    a, b = ready(cls, 1), ready(cls, 2)
    out_a, out_b = run(a, batches), run(b, batches)
    if traits(cls).seeded:
        assert differences(out_a[0][0], out_b[0][0]), "seeds 1 and 2 gave the same rewards"
    else:
        assert_same(out_a, out_b, "rewards of a seed-free module under seeds 1 and 2")
        state_a, state_b = a.state_dict(), b.state_dict()
        assert (state_a.pop("seed"), state_b.pop("seed")) == (1, 2)
        assert_same(state_a, state_b, "states (seed aside) of a seed-free module")


def check_reset_none_is_reproducible(cls: type[IntrinsicReward]) -> None:
    """``reset(None)`` draws a seed; ``reset(module.seed)`` reproduces the run."""
    batches = stream(3, 3)
    a = ready(cls, None)
    assert isinstance(a.seed, int) and a.seed >= 0
    b = ready(cls, a.seed)
    assert_same(run(a, batches), run(b, batches), "rewards")


def check_state_round_trip(cls: type[IntrinsicReward]) -> None:
    """A (pickled) state loaded into a fresh or a used module continues identically."""
    batches = stream(4, 6)
    kw: dict[str, Any] = {"decay": 0.1, "normalize": True}
    for n_before in (0, 3):
        a = ready(cls, 5, **kw)
        run(a, batches[:n_before])
        state = pickle.loads(pickle.dumps(a.state_dict()))
        fresh = build(cls, **kw)
        used = ready(cls, 9, **kw)
        run(used, batches[3:5])
        for b in (fresh, used):
            b.load_state_dict(state)
            assert_same(b.state_dict(), a.state_dict(), "loaded state")
            assert (b.seed, b.n_updates, b.current_weight) == (
                a.seed,
                a.n_updates,
                a.current_weight,
            )
        out = run(a, batches[n_before:])
        for b in (fresh, used):
            assert_same(run(b, batches[n_before:]), out, f"rewards after {n_before} batches")
            assert_same(b.state_dict(), a.state_dict(), "final states")


def check_state_is_not_aliased(cls: type[IntrinsicReward]) -> None:
    """Training after ``state_dict()`` / ``load_state_dict(state)`` leaves ``state`` alone."""
    batches = stream(5, 5)
    a = ready(cls, 0)
    run(a, batches[:2])
    state = a.state_dict()
    saved = copy.deepcopy(state)
    run(a, batches[2:])
    assert_same(state, saved, "a taken state after the source trained on")
    b = build(cls)
    b.load_state_dict(state)
    run(b, batches[2:])
    assert_same(state, saved, "a loaded state after the loader trained on")


# A bad-state mutation: (description, the key it must name, the corrupted state).
Mutation = tuple[str, str, dict[str, Any]]


def _wrong_shape(value: Any) -> Any:
    if _is_tensor(value):  # one element more than it had, flat
        flat = value.reshape(-1)
        return flat.repeat(2)[: flat.numel() + 1]
    arr = np.asarray(value)
    return np.concatenate([arr.reshape(-1), arr.reshape(-1)[:1]]) if arr.size else np.zeros(1)


_DELETE = object()


def mutations(state: Mapping[str, Any], max_depth: int = 3) -> Iterator[Mutation]:
    """Missing, extra, wrong-type and wrong-shape keys of ``state``, through nested
    dicts up to ``max_depth`` keys deep (deeper parts belong to torch or evaluators)."""

    def at(path: tuple[Any, ...], key: Any, value: Any) -> dict[str, Any]:
        """A deep copy of ``state`` with ``key`` of the dict at ``path`` set (or
        removed, for ``_DELETE``)."""
        out = copy.deepcopy(dict(state))
        node: Any = out
        for k in path:
            node[k] = dict(node[k])
            node = node[k]
        if value is _DELETE:
            del node[key]
        else:
            node[key] = value
        return out

    def walk(node: Mapping[str, Any], path: tuple[Any, ...]) -> Iterator[Mutation]:
        where = "state" + "".join(f"[{k!r}]" for k in path)
        yield f"extra key in {where}", "__extra__", at(path, "__extra__", 0)
        for key, value in node.items():
            name = f"{where}[{key!r}]"
            yield f"missing {name}", str(key), at(path, key, _DELETE)
            bad = 123 if isinstance(value, str) else "bad"
            yield f"wrong type {name}", str(key), at(path, key, bad)
            if _is_tensor(value) or isinstance(value, np.ndarray):
                yield f"wrong shape {name}", str(key), at(path, key, _wrong_shape(value))
            if isinstance(value, Mapping) and len(path) + 1 < max_depth:
                yield from walk(value, (*path, key))

    yield from walk(state, ())


def check_bad_state_is_rejected(cls: type[IntrinsicReward]) -> None:
    """Each bad state raises an sgeval error naming the key and changes nothing."""
    batches = stream(6, 3)
    a = ready(cls, 3, normalize=True)
    run(a, batches[:2])
    a.compute(batches[2])
    good = a.state_dict()
    before = snapshot(a)
    failures = []
    for what, key, bad in mutations(good):
        for target in (a, build(cls, normalize=True)):
            accepted = False
            try:
                target.load_state_dict(bad)
            except SGEvalError as exc:
                if key not in str(exc):
                    failures.append(f"{what}: the error does not name {key!r}: {exc}")
            except Exception as exc:  # any other type is the failure
                failures.append(f"{what}: raised {type(exc).__name__}: {exc}")
            else:
                failures.append(f"{what}: accepted")
                accepted = True
            if target is a:
                diff = differences(snapshot(a), before)
                if diff and not accepted:
                    failures.append(f"{what}: raised but changed the module at {diff[:3]}")
                if diff:  # start the next mutation from the same module
                    a = ready(cls, 3, normalize=True)
                    a.load_state_dict(good)
                    a.components = copy.deepcopy(before["components"])
            elif target.ready and not accepted:
                failures.append(f"{what}: raised but left a fresh module ready")
    assert not failures, f"{len(failures)} bad states:\n" + "\n".join(failures[:25])


#: How an error may name each batch field (SGE reads "sensor inputs", from any source).
FIELD_NAMES = {
    "obs": ("obs",),
    "next_obs": ("next_obs",),
    "actions": ("actions",),
    "sensors": ("sensors", "sensor inputs"),
    "obs and next_obs": ("obs", "next_obs"),
}
#: Corruptions a module with ``typed_observations=False`` may accept in obs/next_obs.
UNTYPED_OK = ("extra axis", "no features", "str dtype", "complex dtype")


def _corrupted(value: np.ndarray) -> dict[str, np.ndarray]:
    nan = value.astype(np.float64)
    nan.flat[-1] = np.nan  # the last transition: earlier ones must not be learned
    inf = value.astype(np.float64)
    inf.flat[0] = np.inf
    out = {
        "NaN": nan,
        "inf": inf,
        "extra axis": value[..., None],
        "str dtype": value.astype(str),
        "complex dtype": value.astype(np.complex128) + 1j,
        "object dtype": value.astype(object),
    }
    if value.ndim > 2:
        out["no features"] = value[..., :0]
    return out


def _corruptions(batch: TransitionBatch) -> Iterator[tuple[str, str, Callable[[], Any]]]:
    """(description, field, a factory of the bad batch) for each corruption."""
    for field in ("obs", "next_obs", "actions", "sensors"):
        for desc, bad in _corrupted(np.asarray(getattr(batch, field))).items():
            if field in ("obs", "next_obs") and bad.shape != batch.obs.shape:
                # obs and next_obs must share a shape: both get it
                both = {f: _corrupted(getattr(batch, f))[desc] for f in ("obs", "next_obs")}
                if field == "next_obs":
                    continue  # the same batch as for "obs"
                yield (
                    f"{desc} obs and next_obs",
                    "obs and next_obs",
                    partial(with_fields, batch, **both),
                )
                continue
            yield f"{desc} {field}", field, partial(with_fields, batch, **{field: bad})


def check_bad_inputs_are_rejected(cls: type[IntrinsicReward]) -> None:
    """A corrupted field raises an sgeval error naming it and changes nothing, or it
    is a field the module does not read (the result equals the clean batch's)."""
    batches = stream(7, 3)
    a = ready(cls, 2, normalize=True)
    run(a, batches[:2])
    clean = batches[2]
    failures = []
    for what, field, factory in _corruptions(clean):
        names = FIELD_NAMES[field]
        try:
            bad = factory()
        except SGEvalError as exc:  # TransitionBatch itself refused it
            if not any(n in str(exc) for n in names):
                failures.append(f"{what}: TransitionBatch's error does not name {field}: {exc}")
            continue
        except Exception as exc:  # any other type is the failure
            failures.append(f"{what}: TransitionBatch raised {type(exc).__name__}: {exc}")
            continue
        may_accept = not traits(cls).typed_observations and what.startswith(UNTYPED_OK)
        for op in ("compute", "update"):
            before = snapshot(a)
            twin = build(cls, normalize=True)
            twin.load_state_dict(before["state"])
            try:
                result = getattr(a, op)(bad)
            except SGEvalError as exc:
                if not any(n in str(exc) for n in names):
                    failures.append(f"{op}({what}): the error does not name {field}: {exc}")
                diff = differences(snapshot(a), before)
                if diff:
                    failures.append(f"{op}({what}): raised but changed {diff[:3]}")
            except Exception as exc:  # any other type is the failure
                failures.append(f"{op}({what}): raised {type(exc).__name__}: {exc}")
            else:  # accepted: right only if the module does not read the field
                expected = getattr(twin, op)(clean)
                diff = differences((result, snapshot(a)), (expected, snapshot(twin)))
                if diff and not may_accept:
                    failures.append(f"{op}({what}): accepted and it changed {diff[:3]}")
            a = build(cls, normalize=True)
            a.load_state_dict(before["state"])
    for op in ("compute", "update"):
        before = snapshot(a)
        try:
            getattr(a, op)({"obs": clean.obs})
        except SGEvalError as exc:
            if "batch" not in str(exc):
                failures.append(f"{op}(dict): the error does not name batch: {exc}")
        except Exception as exc:  # any other type is the failure
            failures.append(f"{op}(dict): raised {type(exc).__name__}: {exc}")
        else:
            failures.append(f"{op}(dict): accepted")
        if differences(snapshot(a), before):
            failures.append(f"{op}(dict): changed the module")
    assert not failures, f"{len(failures)} bad inputs:\n" + "\n".join(failures[:25])


_FIELDS = ("obs", "actions", "next_obs", "sensors")


def _column(batch: TransitionBatch, e: int) -> TransitionBatch:
    """Env ``e`` of ``batch`` as a one-env batch."""
    return with_fields(batch, **{k: getattr(batch, k)[:, e : e + 1] for k in _FIELDS})


def _rows(batch: TransitionBatch, t: int) -> TransitionBatch:
    """Step ``t`` of ``batch`` as a one-step batch."""
    return with_fields(batch, **{k: getattr(batch, k)[t : t + 1] for k in _FIELDS})


def check_n_envs_change(cls: type[IntrinsicReward]) -> None:
    """A batch of another ``n_envs`` than the module keeps per-env state for raises an
    sgeval error naming ``n_envs`` and changes nothing; a module without per-env state
    computes it as it computes each env's column alone."""
    batches = stream(8, 2, n_envs=2)
    wide = make_batch(np.random.default_rng(9), n_envs=3)
    if traits(cls).per_env_state:
        a = ready(cls, 0, n_envs=2, normalize=True)
        run(a, batches)
        before = snapshot(a)
        for op in ("compute", "update"):
            if op == "update" and not traits(cls).per_env_update:
                continue
            with pytest.raises(SGEvalError, match="n_envs"):
                getattr(a, op)(wide)
            assert_same(snapshot(a), before, f"module after a rejected n_envs in {op}")
        return
    a = ready(cls, 0, n_envs=2, normalize=False)
    run(a, batches)
    out = a.compute(wide)
    cols = [a.compute(_column(wide, e)) for e in range(3)]
    assert_close(out, np.concatenate(cols, axis=1), traits(cls).split_exact, "3 envs vs 1 by 1")


def check_output_contract(cls: type[IntrinsicReward]) -> None:
    """Rewards: finite float64 ``(n_steps, n_envs)``; components: the declared names,
    float64 of that shape, finite; a ``valid=False`` transition gets reward 0 and NaN
    components; the module's ``name`` is unique (the wrappers report under it)."""
    a = ready(cls, 0, normalize=True)
    valid = np.array([[True, True, False], [True, False, True], [True, True, True], [False] * 3])
    for i, batch in enumerate(stream(10, 3, n_steps=4, n_envs=3)):
        mask = valid if i == 1 else np.ones((4, 3), dtype=bool)
        out = a.compute(with_fields(batch, valid=mask))
        assert isinstance(out, np.ndarray) and out.dtype == np.float64 and out.shape == (4, 3)
        assert np.all(np.isfinite(out)) and np.all(out[~mask] == 0.0)
        assert set(a.components) == set(cls.component_names)
        for key, value in a.components.items():
            assert value.dtype == np.float64 and value.shape == (4, 3), key
            assert np.all(np.isfinite(value[mask])) and np.all(np.isnan(value[~mask])), key
        a.update(batch)
    assert isinstance(cls.name, str) and cls.name
    names = [c.name for c in MODULES]
    assert names.count(cls.name) == 1, f"name {cls.name!r} is not unique among {names}"


def _config(module: IntrinsicReward) -> dict[str, Any]:
    return {k: v for k, v in vars(module).items() if not k.startswith("_") and k != "components"}


def check_reset_semantics(cls: type[IntrinsicReward]) -> None:
    """``reset`` keeps the configuration and clears everything else: afterwards the
    module equals a fresh one reset with the same seed (also with a new ``n_envs``)."""
    batches = stream(11, 3)
    a = ready(cls, 4, decay=0.2, normalize=True)
    config = _config(a)
    run(a, batches)
    for seed, n_envs, later in ((4, None, batches), (6, 3, stream(12, 3, n_envs=3))):
        a.reset(seed, n_envs=n_envs)
        assert _config(a).keys() == config.keys()
        for key, value in config.items():
            assert _config(a)[key] is value, f"reset replaced the configuration {key!r}"
        assert (a.ready, a.seed, a.n_updates, a.components) == (True, seed, 0, {})
        assert a.moments == RunningMoments.initial()
        assert a.current_weight == a.weight
        fresh = ready(cls, seed, n_envs=n_envs, decay=0.2, normalize=True)
        assert_same(a.state_dict(), fresh.state_dict(), "state after reset vs fresh")
        assert_same(run(a, later), run(fresh, later), "rewards after reset vs fresh")


def check_compute_is_pure(cls: type[IntrinsicReward]) -> None:
    """With ``normalize=False``, ``compute`` leaves the state unchanged and repeats."""
    batches = stream(13, 3)
    a = ready(cls, 0, normalize=False)
    run(a, batches[:2])
    state = a.state_dict()
    first = a.compute(batches[2])
    if not traits(cls).compute_is_pure:
        assert differences(a.state_dict(), state), "a documented stream consumer did not advance"
        return
    assert_same(a.state_dict(), state, "state after compute")
    assert_same(a.compute(batches[2]), first, "a repeated compute")


def check_batch_equals_step_by_step(cls: type[IntrinsicReward]) -> None:
    """compute of an ``(n_steps, n_envs)`` batch equals compute of its steps in order."""
    batches = stream(14, 3, n_steps=4)
    a, b = ready(cls, 0, normalize=False), ready(cls, 0, normalize=False)
    for batch in batches:
        whole = a.compute(batch)
        steps = [b.compute(_rows(batch, t)) for t in range(batch.n_steps)]
        assert_close(whole, np.concatenate(steps), traits(cls).split_exact, "batch vs steps")
        a.update(batch)
        b.update(batch)


def check_batch_equals_env_by_env(cls: type[IntrinsicReward]) -> None:
    """n envs in one module equal n one-env modules (env-independent modules), or each
    env's column computed alone by the same module (modules that share state)."""
    batches = stream(15, 3, n_envs=3)
    exact = traits(cls).split_exact
    if traits(cls).envs_independent:
        joint = ready(cls, 0, n_envs=3)
        alone = [ready(cls, 0, n_envs=1) for _ in range(3)]
        for batch in batches:
            out = joint.compute(batch)
            cols = [m.compute(_column(batch, e)) for e, m in enumerate(alone)]
            assert_close(out, np.concatenate(cols, axis=1), exact, "joint vs separate modules")
            joint.update(batch)
            for e, m in enumerate(alone):
                m.update(_column(batch, e))
        return
    a = ready(cls, 0, normalize=False)
    for batch in batches:
        out = a.compute(batch)
        cols = [a.compute(_column(batch, e)) for e in range(3)]
        assert_close(out, np.concatenate(cols, axis=1), exact, "joint vs env by env")
        a.update(batch)


CHECKS: list[Callable[[type[IntrinsicReward]], None]] = [
    check_determinism,
    check_seed_dependence,
    check_reset_none_is_reproducible,
    check_state_round_trip,
    check_state_is_not_aliased,
    check_bad_state_is_rejected,
    check_bad_inputs_are_rejected,
    check_n_envs_change,
    check_output_contract,
    check_reset_semantics,
    check_compute_is_pure,
    check_batch_equals_step_by_step,
    check_batch_equals_env_by_env,
]


def _cases() -> Iterator[Any]:
    for cls in MODULES:
        for check in CHECKS:
            short = check.__name__.removeprefix("check_")
            marks = []
            if (cls.__name__, short) in MARKS:
                kind, reason = MARKS[cls.__name__, short]
                marks.append(
                    pytest.mark.skip(reason=reason)
                    if kind == "skip"
                    else pytest.mark.xfail(reason=reason, strict=True)
                )
            yield pytest.param(cls, check, id=f"{cls.__name__}-{short}", marks=marks)


def test_discovery() -> None:
    """The public API exposes the known modules, and every table names real ones."""
    names = {c.__name__ for c in MODULES}
    assert names >= KNOWN, f"discovered {sorted(names)}, missing {sorted(KNOWN - names)}"
    assert set(TRAITS) <= names
    shorts = {c.__name__.removeprefix("check_") for c in CHECKS}
    for module, check in MARKS:
        assert module in names and check in shorts, (module, check)
    for cls in MODULES:
        build(cls)  # SMALL_KWARGS covers every required constructor argument


@pytest.mark.parametrize(("cls", "check"), list(_cases()))
def test_common_check(
    cls: type[IntrinsicReward], check: Callable[[type[IntrinsicReward]], None]
) -> None:
    check(cls)
