"""Numba's on-disk cache, made to notice edits of the modules a compiled function calls.

numba keys each ``cache=True`` function on its own source file only.  Its caching notes
list this as a known limitation: changes in symbols defined in another file are not
recognised.  A cached function still holds the machine code of every function it calls,
inlined or not.  The SVR engines' per-action loop (``predictors._numba.engine.run``) calls
into five other modules, so an edit of ``warm.py`` alone left the previous solver in
the cache, and the tests and benchmarks ran the old code without a word
(docs/performance.md, "A stale numba cache").  The same happens to an editable
install after a ``git pull`` that changes one module.

:func:`install` puts a locator in front of numba's own.  For a function of the given
package it picks the cache directory that numba's locators would pick, and stamps the
cache with the hash of the function's own file *and* of every module of the package
whose text mentions numba.  An edit of any of them then makes numba compile again.  The
functions of other packages are left to numba's locators.  Importing this module
installs it for ``sgeval`` (``sgeval/__init__.py`` imports it first), since numba
chooses a function's locator when it decorates the function.

The hook is numba's list of locator classes (``CacheImpl._locator_classes``).  It is not
public API, so :func:`install` checks what it needs and does nothing when it is missing.
It is also bypassed when ``NUMBA_CACHE_LOCATOR_CLASSES`` is set.
:func:`installed` tells whether the hook is in place (the test suite checks that it is).
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path
from typing import Any

__all__ = ["PACKAGE_ROOT", "install", "installed", "sources_digest"]

PACKAGE_ROOT = Path(__file__).resolve().parent
"""The ``sgeval`` package directory."""


@functools.cache
def sources_digest(root: Path) -> str:
    """SHA-256 over the relative path and bytes of every ``*.py`` file under ``root``
    whose text mentions numba, in sorted order.  Computed once per process and root."""
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        data = path.read_bytes()
        if b"numba" in data:
            digest.update(path.relative_to(root).as_posix().encode())
            digest.update(b"\0")
            digest.update(data)
            digest.update(b"\0")
    return digest.hexdigest()


def _hook() -> tuple[Any, type] | None:
    """numba's class that holds the list of locator classes, and the locators' base
    class; None if this numba has neither."""
    try:
        from numba.core import caching
    except ImportError:  # pragma: no cover - numba is a dependency
        return None
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    base = getattr(caching, "_CacheLocator", None)
    if (
        impl is None
        or base is None
        or not isinstance(getattr(impl, "_locator_classes", None), list)
    ):
        return None
    return impl, base


def _locator_class(root: Path, numba_locators: list[Any], base: type) -> type:
    """A locator for the functions under ``root``, delegating to the first of numba's
    ``numba_locators`` (the live list, this class included) that takes the function."""

    class PackageLocator(base):
        package_root = root

        def __init__(self, inner: Any) -> None:
            self._inner = inner
            self._py_file = getattr(inner, "_py_file", "")  # numba's warnings read it

        def ensure_cache_path(self) -> None:
            self._inner.ensure_cache_path()

        def get_cache_path(self) -> str:
            return str(self._inner.get_cache_path())

        def get_source_stamp(self) -> Any:
            return (self._inner.get_source_stamp(), sources_digest(root))

        def get_disambiguator(self) -> str:
            return str(self._inner.get_disambiguator())

        @classmethod
        def from_function(cls, py_func: Any, py_file: str) -> Any:
            try:
                if not Path(py_file).resolve().is_relative_to(root):
                    return None
            except OSError:  # pragma: no cover - a placeholder file name
                return None
            for other in numba_locators:
                if getattr(other, "package_root", None) is None:  # numba's own
                    inner = other.from_function(py_func, py_file)
                    if inner is not None:
                        return cls(inner)
            return None

    PackageLocator.__qualname__ = f"PackageLocator[{root.name}]"
    return PackageLocator


def installed(root: Path = PACKAGE_ROOT) -> bool:
    """Whether the functions under ``root`` are stamped by :func:`install`'s locator."""
    hook = _hook()
    if hook is None:
        return False
    return any(getattr(c, "package_root", None) == root for c in hook[0]._locator_classes)


def install(root: Path = PACKAGE_ROOT) -> bool:
    """Stamp the numba caches of the functions under ``root`` with
    :func:`sources_digest` (module docstring).  Idempotent; True if the locator is in
    place afterwards, False if this numba has no such hook."""
    root = root.resolve()
    hook = _hook()
    if hook is None:
        return False
    impl, base = hook
    if not installed(root):
        locators = impl._locator_classes
        locators.insert(0, _locator_class(root, locators, base))
    return True


install()  # for sgeval itself, on import (module docstring)
