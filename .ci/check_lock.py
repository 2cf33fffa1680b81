"""Check that ``constraints.txt`` (the lock) agrees with ``pyproject.toml`` and the install.

The lock pins every package the two README commands install (``make bench``, ``make test``):
the runtime dependencies, every extra, their dependencies and pip itself, as ``make lock``
froze them. Three checks, each an error that names the package and the fix:

- every requirement of ``pyproject.toml`` (dependencies and every optional extra) is pinned
  in the lock, at a version its range admits (a range changed without ``make lock`` fails);
- every exact pin of ``pyproject.toml`` (the dev tools: ruff, mypy, pytest and its plugins)
  is the lock's version;
- with ``--installed``: every package installed in this interpreter's environment is the
  locked version, and nothing installed is missing from the lock (``make test`` runs this
  after the install, so a run that drifted from the lock fails before its tests do).

Usage: ``python .ci/check_lock.py [--installed] [--lock constraints.txt]``; exit status 1
with one line per problem, 0 when they agree.
"""

from __future__ import annotations

import argparse
import sys
from importlib import metadata
from pathlib import Path

# packaging comes with pytest, so with every venv that `make check-lock` runs in.
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: pip's own copy of tomli, the library tomllib was made from
    from pip._vendor import tomli as tomllib

ROOT = Path(__file__).resolve().parent.parent
PROJECT = "hvff-gym"
"""The project itself: installed editable, never in the lock."""


def read_lock(path: Path) -> dict[str, Version]:
    """The lock's pins, ``{canonical name: version}``.

    Raises:
        ValueError: A line that is not ``name==version`` (the lock holds exact pins only).
    """
    pins: dict[str, Version] = {}
    for number, raw in enumerate(path.read_text().splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        name, sep, version = line.partition("==")
        if not sep or not name.strip() or not version.strip():
            raise ValueError(
                f"{path.name}:{number}: {raw!r} is not an exact pin 'name==version'; "
                "regenerate the lock with `make lock`"
            )
        pins[canonicalize_name(name.strip())] = Version(version.strip())
    return pins


def project_requirements(pyproject: Path) -> list[tuple[str, Requirement]]:
    """``(where, requirement)`` for every dependency and extra of ``pyproject``.

    ``where`` is ``"dependencies"`` or ``"extra 'NAME'"``; requirements on the project itself
    (an extra that names another, ``hvff-gym[rl]``) are left out.
    """
    project = tomllib.loads(pyproject.read_text())["project"]
    found = [("dependencies", Requirement(r)) for r in project.get("dependencies", [])]
    for extra, reqs in project.get("optional-dependencies", {}).items():
        found += [(f"extra '{extra}'", Requirement(r)) for r in reqs]
    return [(w, r) for w, r in found if canonicalize_name(r.name) != PROJECT]


def check_pyproject(pyproject: Path, lock: dict[str, Version], lock_name: str) -> list[str]:
    """Problems between ``pyproject``'s requirements and the lock's pins (empty: agree)."""
    problems = []
    for where, req in project_requirements(pyproject):
        name = canonicalize_name(req.name)
        if name not in lock:
            problems.append(
                f"pyproject.toml {where}: '{req}' is not pinned in {lock_name}; run `make lock`"
            )
        elif not req.specifier.contains(lock[name], prereleases=True):
            problems.append(
                f"pyproject.toml {where}: '{req}' does not admit the locked "
                f"{req.name}=={lock[name]} in {lock_name}; run `make lock` (or fix the range)"
            )
    return problems


def installed_versions() -> dict[str, Version]:
    """``{canonical name: version}`` of every distribution in this environment."""
    found: dict[str, Version] = {}
    for dist in metadata.distributions():
        name = dist.metadata["Name"]
        if name:
            found[canonicalize_name(name)] = Version(dist.version)
    return found


def check_installed(
    installed: dict[str, Version], lock: dict[str, Version], lock_name: str
) -> list[str]:
    """Problems between the installed distributions and the lock (local labels such as
    torch's ``+cpu`` are ignored: the lock pins the public version)."""
    problems = []
    for name, version in sorted(installed.items()):
        if name == PROJECT:
            continue
        if name not in lock:
            problems.append(f"installed {name}=={version} is not in {lock_name}; run `make lock`")
        elif Version(version.public) != lock[name]:
            problems.append(
                f"installed {name}=={version}, but {lock_name} pins {lock[name]}; "
                "reinstall (`make clean` then `make test`) or run `make lock`"
            )
    return problems


def main(argv: list[str] | None = None) -> int:
    """Run the checks; print each problem; 1 if any, else 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lock", type=Path, default=ROOT / "constraints.txt")
    parser.add_argument("--pyproject", type=Path, default=ROOT / "pyproject.toml")
    parser.add_argument(
        "--installed", action="store_true", help="also check this environment's packages"
    )
    args = parser.parse_args(argv)
    try:
        lock = read_lock(args.lock)
    except (OSError, ValueError) as exc:
        print(f"check_lock: {exc}", file=sys.stderr)
        return 1
    problems = check_pyproject(args.pyproject, lock, args.lock.name)
    if args.installed:
        problems += check_installed(installed_versions(), lock, args.lock.name)
    for problem in problems:
        print(f"check_lock: {problem}", file=sys.stderr)
    if not problems:
        what = "pyproject.toml and the installed packages" if args.installed else "pyproject.toml"
        print(f"check_lock: {args.lock.name} agrees with {what} ({len(lock)} pins)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
