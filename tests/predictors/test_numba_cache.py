"""The numba cache notices edits of the modules a compiled function calls into.

numba keys a cached function on its own file only, so a function that calls into an
edited module ran its stale machine code (``sgeval._numba_cache``).  These tests build a
two-module package in a temporary folder, compile and cache ``a.f`` (which calls
``b.g``), edit ``b`` alone, and run ``a.f`` again in a new process.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from sgeval import _numba_cache
from sgeval.predictors._numba import engine, warm

_A = """
from numba import njit

from {pkg}.b import g


@njit(cache=True)
def f(x):
    return 2 * g(x)
"""

_B = """
from numba import njit


@njit(cache=True)
def g(x):
    return x + {k}
"""


def _package(tmp_path: Path, name: str, hooked: bool) -> Path:
    pkg = tmp_path / name
    pkg.mkdir()
    init = "from pathlib import Path\n"
    if hooked:
        init += "from sgeval import _numba_cache\n_numba_cache.install(Path(__file__).parent)\n"
    (pkg / "__init__.py").write_text(init)
    (pkg / "a.py").write_text(textwrap.dedent(_A.format(pkg=name)))
    (pkg / "b.py").write_text(textwrap.dedent(_B.format(k=1)))
    return pkg


def _run_f(tmp_path: Path, name: str) -> int:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_CACHE")}
    env["PYTHONPATH"] = str(tmp_path)
    out = subprocess.run(
        [sys.executable, "-c", f"from {name}.a import f; print(f(1))"],
        env=env,
        capture_output=True,
        text=True,
        check=True,
        timeout=300,
    )
    return int(out.stdout.strip())


def _cache_then_edit_callee(tmp_path: Path, name: str, hooked: bool) -> int:
    """``a.f(1)`` in a new process after ``f`` was cached and ``b.py`` alone edited
    (``g(x) = x + 1`` became ``x + 2``): 6 if the edit reached ``f``, 4 if not."""
    pkg = _package(tmp_path, name, hooked)
    assert _run_f(tmp_path, name) == 4
    assert list((pkg / "__pycache__").glob("a.f-*.nbi")), "f was not cached"
    (pkg / "b.py").write_text(textwrap.dedent(_B.format(k=2)))
    return _run_f(tmp_path, name)


@pytest.mark.slow
def test_edit_of_a_callee_module_recompiles_the_caller(tmp_path: Path) -> None:
    assert _cache_then_edit_callee(tmp_path, "hooked_pkg", hooked=True) == 6


@pytest.mark.slow
def test_without_the_locator_numba_keeps_the_stale_callee(tmp_path: Path) -> None:
    """The limitation the locator works around, shown on the installed numba."""
    result = _cache_then_edit_callee(tmp_path, "plain_pkg", hooked=False)
    if result == 6:
        pytest.skip(
            "the installed numba recompiles a cached function when a module it calls "
            "into changes, so the limitation the locator works around is gone here "
            "(the locator itself is checked by the test above)"
        )
    assert result == 4


def test_the_package_locator_is_installed_for_the_engines() -> None:
    assert _numba_cache.installed()
    for dispatcher in (engine.run, engine.forecast, warm.kernel):
        locator = dispatcher._cache._impl.locator
        assert getattr(locator, "package_root", None) == _numba_cache.PACKAGE_ROOT
        stamp = locator.get_source_stamp()
        assert stamp[1] == _numba_cache.sources_digest(_numba_cache.PACKAGE_ROOT)


def test_sources_digest_covers_every_numba_module_and_only_those(tmp_path: Path) -> None:
    root = tmp_path / "pkg"
    (root / "sub").mkdir(parents=True)
    (root / "x.py").write_text("from numba import njit\n")
    (root / "sub" / "y.py").write_text("import numba\n")
    (root / "z.py").write_text("import math\n")
    first = _numba_cache.sources_digest(root)
    _numba_cache.sources_digest.cache_clear()
    (root / "z.py").write_text("import math  # edited\n")
    assert _numba_cache.sources_digest(root) == first  # no numba in z.py
    _numba_cache.sources_digest.cache_clear()
    (root / "sub" / "y.py").write_text("import numba  # edited\n")
    assert _numba_cache.sources_digest(root) != first
    _numba_cache.sources_digest.cache_clear()


def test_install_is_idempotent() -> None:
    from numba.core import caching

    impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl
    before = list(impl._locator_classes)
    assert _numba_cache.install() is True
    assert impl._locator_classes == before
