"""Reading workspace files: only regular files, and only up to ``MAX_FILE_BYTES``."""

from __future__ import annotations

import json
import math
import os
import stat
import threading
from pathlib import Path

import pytest

import hvff_gym.workspace.io as workspace_io
from hvff_gym.workspace import MAX_TOTAL_VERTICES, WorkspaceError, load_workspace


def _valid_text() -> str:
    return load_workspace("SPSet01").to_json()


def _error(path: Path | str) -> WorkspaceError:
    with pytest.raises(WorkspaceError) as info:
        load_workspace(path)
    return info.value


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this platform")
@pytest.mark.timeout(10)
def test_a_fifo_is_refused_without_waiting_for_a_writer(tmp_path: Path) -> None:
    # Before: read_bytes() opened the FIFO and waited for a writer, forever. The load runs
    # in a thread, so that a regression fails here instead of hanging the test run.
    fifo = tmp_path / "x.json"
    os.mkfifo(fifo)
    outcome: list[BaseException | object] = []

    def load() -> None:
        try:
            outcome.append(load_workspace(fifo))
        except BaseException as exc:  # handed to the test thread
            outcome.append(exc)

    worker = threading.Thread(target=load, daemon=True)
    worker.start()
    worker.join(5.0)
    if worker.is_alive():
        # Unblock the reader (a writer that closes at once), so the thread can end.
        os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        pytest.fail("load_workspace blocked on a FIFO")
    (err,) = outcome
    assert isinstance(err, WorkspaceError)
    assert err.source == str(fifo) and err.field_path == "<file>"
    assert err.problem == "is a FIFO (named pipe), not a regular file"
    assert "write the workspace to a .json file" in err.fix


@pytest.mark.skipif(not os.path.exists("/dev/null"), reason="no /dev/null")
@pytest.mark.timeout(10)
def test_a_device_is_refused_unread() -> None:
    # Before: read_bytes() read /dev/zero until a MemoryError. /dev/null is the same kind of
    # file and ends at once: a regression fails here without filling the memory (it read as
    # an empty file, "not valid JSON").
    err = _error("/dev/null")
    assert err.problem == "is a character device, not a regular file"
    assert str(err).startswith("/dev/null: <file>: is a character device")


def test_a_file_over_the_size_cap_is_refused_unparsed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # A valid workspace one byte over a lowered cap: refused for its size alone.
    text = _valid_text()
    monkeypatch.setattr(workspace_io, "MAX_FILE_BYTES", len(text) - 1)
    path = tmp_path / "big.json"
    path.write_text(text, encoding="utf-8")
    err = _error(path)
    assert err.field_path == "<file>"
    assert err.problem == (
        f"file has {len(text):,} bytes, more than the {len(text) - 1:,} bytes a workspace "
        "file may have"
    )
    assert err.fix.startswith("check the path")
    monkeypatch.setattr(workspace_io, "MAX_FILE_BYTES", len(text))
    assert load_workspace(path).name == "SPSet01"  # at the cap: read


def test_the_real_size_cap_refuses_a_file_just_over_it(tmp_path: Path) -> None:
    # Sparse: the file claims MAX_FILE_BYTES + 1 bytes and takes no disk; fstat refuses it
    # before a byte is read.
    path = tmp_path / "huge.json"
    with path.open("wb") as f:
        f.truncate(workspace_io.MAX_FILE_BYTES + 1)
    err = _error(path)
    assert f"file has {workspace_io.MAX_FILE_BYTES + 1:,} bytes" in err.problem


def test_the_size_cap_is_far_above_a_workspace_at_the_vertex_limit() -> None:
    # One round obstacle of every allowed vertex, indented as to_json() writes it.
    n = MAX_TOTAL_VERTICES
    ring = [
        [8.0 + 3.0 * math.cos(2 * math.pi * k / n), 8.0 + 3.0 * math.sin(2 * math.pi * k / n)]
        for k in range(n)
    ]
    data = json.loads(_valid_text()) | {"obstacles": [{"vertices": ring, "known": True}]}
    size = len(json.dumps(data, indent=2).encode())
    assert size < workspace_io.MAX_FILE_BYTES / 4


def test_a_file_that_grows_after_fstat_is_cut_at_the_cap(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # What fstat saw is not trusted for the read: at most the cap plus one byte is read.
    text = _valid_text()
    path = tmp_path / "growing.json"
    path.write_text(text, encoding="utf-8")
    real_fstat = os.fstat

    def fstat_before_growth(fd: int) -> os.stat_result:
        result = real_fstat(fd)
        with path.open("a", encoding="utf-8") as f:
            f.write(" " * 100)
        return result

    monkeypatch.setattr(workspace_io, "MAX_FILE_BYTES", len(text) + 10)
    monkeypatch.setattr(workspace_io.os, "fstat", fstat_before_growth)
    err = _error(path)
    assert err.problem.startswith("file grew while read, more than the")


def test_the_file_is_judged_on_the_descriptor_it_is_read_from(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # One open, one fstat of that descriptor: no path is stat-ed then opened again.
    path = tmp_path / "room.json"
    path.write_text(_valid_text(), encoding="utf-8")
    opened: list[int] = []
    judged: list[int] = []
    real_open, real_fstat = os.open, os.fstat

    def spy_open(file: str | os.PathLike[str], flags: int, *args: int) -> int:
        fd = real_open(file, flags, *args)
        opened.append(fd)
        return fd

    def spy_fstat(fd: int) -> os.stat_result:
        judged.append(fd)
        return real_fstat(fd)

    monkeypatch.setattr(workspace_io.os, "open", spy_open)
    monkeypatch.setattr(workspace_io.os, "fstat", spy_fstat)
    assert load_workspace(path).name == "SPSet01"
    assert len(opened) == 1 and judged == opened


def test_an_unreadable_file_names_the_os_error(tmp_path: Path) -> None:
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        pytest.skip("root reads every file")
    path = tmp_path / "secret.json"
    path.write_text(_valid_text(), encoding="utf-8")
    path.chmod(stat.S_IWUSR)
    err = _error(path)
    assert err.problem.startswith("cannot read file: Permission denied")
