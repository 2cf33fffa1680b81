"""Workspace loading and validation: shipped names, files, did-you-mean, the format's checks.

:func:`load_workspace` takes a shipped name (the files in ``hvff_gym/workspace/data/``), a
path or a :class:`~hvff_gym.workspace.model.Workspace`. :func:`parse_workspace`
(:mod:`hvff_gym.workspace.parse`, re-exported here) validates a parsed file: every problem
raises :class:`~hvff_gym.workspace.model.WorkspaceError` naming the file, the field path,
the problem, the value and the fix.
"""

from __future__ import annotations

import difflib
import os
import stat
from importlib import resources
from pathlib import Path

from hvff_gym.workspace.importers import import_source, kind_of
from hvff_gym.workspace.model import MAX_TOTAL_VERTICES, Workspace, WorkspaceError
from hvff_gym.workspace.parse import parse_workspace

__all__ = ["MAX_FILE_BYTES", "load_workspace", "parse_workspace", "shipped_workspace_names"]

MAX_FILE_BYTES = 4 * 1024 * 1024
"""Largest workspace file :func:`load_workspace` reads [bytes] (4 MiB). A workspace at the
format's limits is far smaller (``MAX_TOTAL_VERTICES`` vertices as ``Workspace.to_json()``
writes them, indented, take under 1 MB); the cap stops a wrong path (a disk image, a log)
from filling the memory before the parser can say what is wrong."""

_OPEN_FLAGS = (
    os.O_RDONLY
    # Opening a FIFO for reading blocks until a writer comes; non-blocking, the open returns
    # at once and fstat refuses it. A regular file reads as ever.
    | getattr(os, "O_NONBLOCK", 0)
    | getattr(os, "O_BINARY", 0)
    | getattr(os, "O_CLOEXEC", 0)
)

_KINDS = (
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)

_DATA_PACKAGE = "hvff_gym.workspace"
_DATA_DIR = "data"
"""The shipped workspace files: ``hvff_gym/workspace/data/*.json`` (pyproject's package-data)."""


def shipped_workspace_names() -> list[str]:
    """Names of the workspaces shipped with the package, sorted."""
    folder = resources.files(_DATA_PACKAGE) / _DATA_DIR
    return sorted(
        p.name[: -len(".json")]
        for p in folder.iterdir()
        if p.name.endswith(".json") and p.is_file()
    )


_MOVING_DIR = "data/moving"
"""The shipped workspaces with moving obstacles: ``hvff_gym/workspace/data/moving/*.json``.
Apart from :func:`shipped_workspace_names` (the static ones, which the benchmark, the
policies' and the planning tests sweep); loaded by name all the same."""


def moving_workspace_names() -> list[str]:
    """Names of the shipped workspaces with moving obstacles, sorted (each has an env id,
    ``HVFF-<name>-v0``, but is in no benchmark suite)."""
    folder = resources.files(_DATA_PACKAGE) / _MOVING_DIR
    return sorted(
        p.name[: -len(".json")]
        for p in folder.iterdir()
        if p.name.endswith(".json") and p.is_file()
    )


def load_workspace(name_or_path: str | Path | Workspace) -> Workspace:
    """Load a shipped workspace by name (e.g. ``"SPSet08"``) or a workspace file by path.

    A path with a source format's suffix (``.world``, ``.sdf``, ``.yaml``, ``.yml``,
    ``.scen``, ``.map``) is imported (:mod:`hvff_gym.workspace.importers`, the importer's
    defaults).

    A :class:`Workspace` is returned unchanged, so callers can accept all three.

    Raises:
        WorkspaceError: if the name is unknown, the file cannot be read, or it is invalid.
    """
    if isinstance(name_or_path, Workspace):
        return name_or_path
    if not isinstance(name_or_path, (str, os.PathLike)):
        raise TypeError(
            f"load_workspace() takes a shipped name, a path or a Workspace, "
            f"not {type(name_or_path).__name__}"
        )
    text_name = str(name_or_path)
    shipped = shipped_workspace_names()
    if isinstance(name_or_path, str) and text_name in shipped:
        ref = resources.files(_DATA_PACKAGE) / _DATA_DIR / f"{text_name}.json"
        return Workspace.from_json(ref.read_text(encoding="utf-8"), source=f"{text_name}.json")
    moving = moving_workspace_names()
    if isinstance(name_or_path, str) and text_name in moving:
        ref = resources.files(_DATA_PACKAGE) / _MOVING_DIR / f"{text_name}.json"
        return Workspace.from_json(ref.read_text(encoding="utf-8"), source=f"{text_name}.json")
    shipped = shipped + moving
    kind = kind_of(text_name)
    looks_like_path = isinstance(name_or_path, os.PathLike) or (
        text_name.endswith(".json") or "/" in text_name or "\\" in text_name or kind is not None
    )
    path = Path(name_or_path)
    try:
        # Path("") is "."; an empty name is a name, not the working directory.
        exists = bool(text_name) and path.exists()
    except OSError:  # e.g. a name too long for the file system
        exists = False
    if not exists:
        if looks_like_path:
            raise WorkspaceError(
                text_name,
                "<file>",
                "no such file",
                text_name,
                "check the path, or give a shipped name: " + ", ".join(shipped),
            )
        raise WorkspaceError(
            "<name>",
            "workspace",
            "unknown workspace name",
            text_name,
            _did_you_mean(text_name, shipped)
            + "use a shipped name ("
            + ", ".join(shipped)
            + ") or a path to a .json file",
        )
    if kind is not None and not path.is_dir():
        # A source format (a BARN world, a ROS map, a MovingAI scenario), with its
        # importer's defaults: hvff_gym.workspace.importers.
        return import_source(kind, path)
    raw = _read_file(path, text_name)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise WorkspaceError(
            str(path),
            "<file>",
            f"not UTF-8 text (byte offset {exc.start})",
            raw[max(0, exc.start - 10) : exc.start + 10],
            "save the file as UTF-8",
        ) from None
    return Workspace.from_json(text, source=str(path))


def _read_file(path: Path, text_name: str) -> bytes:
    """The bytes of the regular file ``path``, at most :data:`MAX_FILE_BYTES` of them.

    The file is opened once and judged by ``fstat`` on the open descriptor, so what is read
    is what was checked (no check-then-open race); a FIFO or a device is refused unread.

    Raises:
        WorkspaceError: for a directory, a file that is not regular, one too large, or one
            that cannot be opened or read.
    """
    source = str(path)
    try:
        fd = os.open(path, _OPEN_FLAGS)
    except OSError as exc:
        if path.is_dir():  # Windows cannot open a directory
            raise _directory_error(source, text_name) from None
        raise _unreadable(source, text_name, exc) from None
    try:
        mode = os.fstat(fd)
        if stat.S_ISDIR(mode.st_mode):
            raise _directory_error(source, text_name)
        if not stat.S_ISREG(mode.st_mode):
            kind = next((k for test, k in _KINDS if test(mode.st_mode)), "a special file")
            raise WorkspaceError(
                source,
                "<file>",
                f"is {kind}, not a regular file",
                text_name,
                "write the workspace to a .json file and give that file's path",
            )
        if mode.st_size > MAX_FILE_BYTES:
            raise _too_large(source, text_name, f"file has {mode.st_size:,} bytes")
        try:
            with open(fd, "rb", closefd=False) as f:
                raw = f.read(MAX_FILE_BYTES + 1)
        except OSError as exc:
            raise _unreadable(source, text_name, exc) from None
        if len(raw) > MAX_FILE_BYTES:  # it grew after fstat
            raise _too_large(source, text_name, "file grew while read")
    finally:
        os.close(fd)
    return raw


def _directory_error(source: str, text_name: str) -> WorkspaceError:
    return WorkspaceError(
        source,
        "<file>",
        "is a directory, not a workspace file",
        text_name,
        "give the path of a .json file inside it",
    )


def _unreadable(source: str, text_name: str, exc: OSError) -> WorkspaceError:
    return WorkspaceError(
        source,
        "<file>",
        f"cannot read file: {exc.strerror or exc}",
        text_name,
        "check that the file exists and is readable",
    )


def _too_large(source: str, text_name: str, what: str) -> WorkspaceError:
    return WorkspaceError(
        source,
        "<file>",
        f"{what}, more than the {MAX_FILE_BYTES:,} bytes a workspace file may have",
        text_name,
        f"check the path: a workspace at the format's limits ({MAX_TOTAL_VERTICES:,} "
        "vertices) takes under 1 MB",
    )


def _did_you_mean(name: str, choices: list[str]) -> str:
    """``"did you mean 'X'? "`` for the closest of ``choices`` (difflib), or ``""``."""
    # Case-insensitive, so that "spset08" finds "SPSet08".
    by_lower = {c.lower(): c for c in choices}
    close = difflib.get_close_matches(name.lower(), list(by_lower), n=1, cutoff=0.6)
    return f"did you mean '{by_lower[close[0]]}'? " if close else ""


# --------------------------------------------------------------------------- parsing
