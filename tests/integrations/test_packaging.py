"""Issue 12 packaging: runtime extras take a torch range, dev pins it; SPDX license."""

from __future__ import annotations

import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.version import Version

PYPROJECT = Path(__file__).resolve().parents[2] / "pyproject.toml"


def load() -> dict:
    return tomllib.loads(PYPROJECT.read_text())


def torch_req(extra: str) -> Requirement:
    reqs = [Requirement(r) for r in load()["project"]["optional-dependencies"][extra]]
    (torch,) = [r for r in reqs if r.name == "torch"]
    return torch


def test_runtime_extras_take_a_compatible_torch_range_that_covers_the_tested_version() -> None:
    tested = Version("2.13.0")
    for extra in ("torch", "sb3"):
        spec = torch_req(extra).specifier
        assert not any(s.operator == "==" for s in spec), extra
        assert spec.contains(tested) and not spec.contains(Version("3.0"))
    assert str(torch_req("dev").specifier) == "==2.13.0"  # CI installs the tested version


def test_license_is_an_spdx_string_and_the_build_backend_reads_it() -> None:
    data = load()
    assert data["project"]["license"] == "MIT"
    (setuptools,) = [
        Requirement(r) for r in data["build-system"]["requires"] if r.startswith("setuptools")
    ]
    assert setuptools.specifier.contains(Version("77.0")) and not setuptools.specifier.contains(
        Version("76.9")
    )


def test_minigrid_extra_and_dev_install_it() -> None:
    extras = load()["project"]["optional-dependencies"]
    assert any(Requirement(r).name == "minigrid" for r in extras["minigrid"])
    assert any(Requirement(r).name == "minigrid" for r in extras["dev"])
