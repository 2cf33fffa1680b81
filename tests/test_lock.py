"""The lock (constraints.txt) against pyproject.toml: .ci/check_lock.py."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _check_lock() -> ModuleType:
    spec = importlib.util.spec_from_file_location("check_lock", ROOT / ".ci" / "check_lock.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["check_lock"] = module
    spec.loader.exec_module(module)
    return module


check_lock = _check_lock()

PYPROJECT = """
[project]
name = "hvff-gym"
dependencies = ["numpy>=1.24,<3", "shapely>=2"]
[project.optional-dependencies]
dev = ["ruff==0.17.8"]
all = ["hvff-gym[dev]"]
"""


def _write(tmp_path: Path, lock: str) -> tuple[Path, Path]:
    pyproject = tmp_path / "pyproject.toml"
    pyproject.write_text(PYPROJECT)
    lock_file = tmp_path / "constraints.txt"
    lock_file.write_text(lock)
    return pyproject, lock_file


def _problems(tmp_path: Path, lock: str) -> list[str]:
    pyproject, lock_file = _write(tmp_path, lock)
    return check_lock.check_pyproject(pyproject, check_lock.read_lock(lock_file), lock_file.name)


def test_the_shipped_lock_agrees_with_pyproject() -> None:
    assert check_lock.main([]) == 0


def test_every_requirement_of_pyproject_is_pinned_in_the_lock() -> None:
    lock = check_lock.read_lock(ROOT / "constraints.txt")
    names = {
        check_lock.canonicalize_name(r.name)
        for _, r in check_lock.project_requirements(ROOT / "pyproject.toml")
    }
    assert names <= set(lock)
    assert {"torch", "pip", "ruff", "mypy", "pytest"} <= set(lock)


def test_the_makefile_installs_the_locked_torch() -> None:
    lock = check_lock.read_lock(ROOT / "constraints.txt")
    assert f"TORCH  := torch=={lock['torch']}" in (ROOT / "Makefile").read_text()


def test_an_agreeing_lock_passes(tmp_path: Path) -> None:
    assert (
        _problems(tmp_path, "# made by make lock\nnumpy==2.4.6\nshapely==2.2.0\nruff==0.17.8\n")
        == []
    )


@pytest.mark.parametrize(
    ("lock", "expected"),
    [
        # numpy 3 is outside the range: the range changed (or the lock) without `make lock`.
        ("numpy==3.0.0\nshapely==2.2.0\nruff==0.17.8\n", "does not admit the locked numpy==3.0.0"),
        # shapely is missing from the lock.
        ("numpy==2.4.6\nruff==0.17.8\n", "'shapely>=2' is not pinned"),
        # The dev tool's exact pin differs from the lock's.
        ("numpy==2.4.6\nshapely==2.2.0\nruff==0.18.0\n", "'ruff==0.17.8' does not admit"),
    ],
)
def test_a_disagreeing_lock_names_the_package_and_the_fix(
    tmp_path: Path, lock: str, expected: str
) -> None:
    problems = _problems(tmp_path, lock)
    assert len(problems) == 1
    assert expected in problems[0]
    assert "make lock" in problems[0]


def test_a_lock_line_that_is_not_an_exact_pin_is_refused(tmp_path: Path) -> None:
    _, lock_file = _write(tmp_path, "numpy>=2\n")
    with pytest.raises(ValueError, match=r"constraints.txt:1: 'numpy>=2' is not an exact pin"):
        check_lock.read_lock(lock_file)


def test_installed_versions_are_checked_against_the_lock() -> None:
    version = check_lock.Version
    lock = {"numpy": version("2.4.6"), "torch": version("2.13.0")}
    # torch's local label (+cpu) is not a difference; numpy's version and an unlocked
    # package are.
    installed = {
        "numpy": version("2.4.5"),
        "torch": version("2.13.0+cpu"),
        "requests": version("2.34.2"),
        "hvff-gym": version("0.1.0"),
    }
    problems = check_lock.check_installed(installed, lock, "constraints.txt")
    assert problems == [
        "installed numpy==2.4.5, but constraints.txt pins 2.4.6; reinstall (`make clean` then "
        "`make test`) or run `make lock`",
        "installed requests==2.34.2 is not in constraints.txt; run `make lock`",
    ]
