"""What a run writes into ``--out``, in which order, and what happens to an earlier run's.

A run's outputs are a *set*: ``episodes.csv``, ``metrics.md``, ``summary.json``, ``table.md``
and ``figures/``. ``--out`` holds the current set, ``--out/previous/`` the one before it.
Only a complete set ever replaces the current one or retires ``previous/``: a run is staged
in ``--out/incomplete/`` (:class:`StagedRun`) and moved into ``--out`` once
:func:`write_outputs` has written all of it, so an interrupted run (Ctrl-C, SIGTERM, a
crash, a full disk) leaves its partial set there and the complete sets where they were. A
set found in ``--out`` is taken as complete if its ``table.md`` is there
(:data:`COMPLETE_MARKER`, the last data file written), as every set an older hvff-bench
finished has it.

1. :meth:`StagedRun.begin` empties ``incomplete/`` (an earlier interrupted run's set) and
   starts its ``episodes.csv``: the header, then a row per episode as it finishes (in the
   order they finish), so that a long run can be watched and an interrupted one keeps its
   episodes.
2. :func:`write_outputs` writes the set into ``incomplete/``: the data first,
   ``episodes.csv`` (now sorted), ``metrics.md``, ``summary.json`` and ``table.md``, then the
   figures, ``figures/<workspace>.png``, ``figures/success.png`` and, for a run over several
   unknown fractions, ``figures/unknown_fraction.png``. A figure that fails is a warning: the
   results are never lost to a plotting problem.
3. :meth:`StagedRun.install`, with Ctrl-C and SIGTERM held back until it is done
   (:func:`hvff_gym.bench.interrupt.deferred`): :func:`retire_previous_run` moves the
   current set into ``previous/`` (deleting the older one there) if it is complete; an
   incomplete one in ``--out`` (left by an older hvff-bench) is deleted and ``previous/`` is
   kept. Then the new set is moved into ``--out``, ``table.md`` last. These are renames
   inside one folder: a moment, not a copy (a SIGKILL or power cut in that moment can leave a
   set split between two folders).

Moving and deleting touch only what hvff-bench writes: the four data files, and of
``figures/`` the PNGs that carry hvff-bench's mark (:data:`figures.SOFTWARE_TAG`), that the
set's ``summary.json`` lists, or that are named ``success.png`` or ``unknown_fraction.png``;
anything else in ``--out`` stays where it is.
"""

from __future__ import annotations

import contextlib
import json
import os
import struct
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Any, TextIO

from hvff_gym.bench import figures, interrupt, partial, report, robustness, suites
from hvff_gym.bench.metrics import EpisodeRun
from hvff_gym.bench.registry import WorkspaceSpec

DATA_FILES: tuple[str, ...] = ("episodes.csv", "metrics.md", "summary.json", "table.md")
"""The data files of a run, in the order they are written."""

FIGURES_DIR = "figures"
SUCCESS_FIGURE = "success.png"
BARN_FIGURE = "barn_success.png"
"""``--suite barn``'s figure: success against the world index (BARN's difficulty order)."""
UNKNOWN_FRACTION_FIGURE = "unknown_fraction.png"
PREVIOUS_DIR = "previous"
"""Where :func:`retire_previous_run` moves an earlier run's outputs, inside ``--out``."""
INCOMPLETE_DIR = "incomplete"
"""Where a run writes its outputs until they are complete, inside ``--out`` (:class:`StagedRun`);
an interrupted run's stay there."""
COMPLETE_MARKER = "table.md"
"""The file whose presence makes a set complete: the last data file written. The figures are
drawn after it, but a figure that cannot be drawn is a warning, not missing data."""

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def write_outputs(
    out: Path,
    workspaces: list[WorkspaceSpec],
    policies: list[str],
    runs: list[EpisodeRun],
    config: dict[str, Any],
) -> list[str]:
    """Write every output of a run into ``out`` (which must exist): data, then figures.

    Args:
        out: The output folder.
        workspaces: The run's workspaces, in report order.
        policies: The run's policy specs, in report order.
        runs: Every episode, from :func:`hvff_gym.bench.runner.run_tasks`.
        config: ``summary.json``'s ``config`` (see :func:`hvff_gym.bench.report.summary_json`);
            a true ``config["procedural"]`` adds the robustness summary
            (:mod:`hvff_gym.bench.robustness`) and skips the figures (hundreds of maps)
            but the unknown fraction's. Workspaces with an ``unknown_fraction``
            (``--unknown-fraction``) add the results by fraction
            (:mod:`hvff_gym.bench.partial`) to every data file and, for more than one
            fraction, its figure.

    Returns:
        One warning per figure that could not be written (its file and the error); the data
        files are written regardless. Errors writing a data file propagate.
    """
    names = [w.key for w in workspaces]
    summary = report.summarise(runs, names, policies)
    procedural = bool(config.get("procedural"))
    extra = {"procedural": robustness.summarise(summary, policies)} if procedural else {}
    metrics = report.metrics_md(summary)
    if procedural:
        metrics += robustness.markdown(extra["procedural"])
    table = report.table_md(summary, policies, config)
    fractions = partial.fractions_of(workspaces) or None
    if fractions is not None:
        extra["unknown_fraction"] = partial.summarise(runs, workspaces, policies)
        metrics += partial.markdown(extra["unknown_fraction"], config)
        table += partial.table_section(extra["unknown_fraction"], policies, config)
    barn = config.get("suite", {}).get("barn_metric")
    if barn is not None:
        table += suites.barn_markdown(barn)
    episodes = [r.episode for r in runs]
    report.write_text(out / "episodes.csv", report.episodes_csv(episodes, fractions))
    report.write_text(out / "metrics.md", metrics)
    report.write_text(out / "summary.json", report.summary_json(summary, config, extra))
    report.write_text(out / "table.md", table)

    warnings = []
    (out / FIGURES_DIR).mkdir(exist_ok=True)
    if fractions is not None and len(set(fractions.values())) > 1:
        try:
            figures.unknown_fraction_figure(
                out / FIGURES_DIR / UNKNOWN_FRACTION_FIGURE, extra["unknown_fraction"], policies
            )
        except Exception as exc:
            warnings.append(_figure_warning(UNKNOWN_FRACTION_FIGURE, exc))
    if barn is not None:
        try:
            figures.barn_figure(out / FIGURES_DIR / BARN_FIGURE, runs, policies)
        except Exception as exc:
            warnings.append(_figure_warning(BARN_FIGURE, exc))
        return warnings  # hundreds of worlds: no figure per world
    # A --procedural run has hundreds of maps: no figure per map, the success figure only.
    for spec in [] if procedural else workspaces:
        trial0 = [r for r in runs if r.episode.workspace == spec.key and r.episode.trial == 0]
        name = figures.figure_name(spec.key)
        try:
            figures.workspace_figure(out / FIGURES_DIR / name, spec.workspace, trial0)
        except Exception as exc:
            warnings.append(_figure_warning(name, exc))
    if procedural:
        return warnings
    try:
        figures.success_figure(out / FIGURES_DIR / SUCCESS_FIGURE, summary, policies)
    except Exception as exc:
        warnings.append(_figure_warning(SUCCESS_FIGURE, exc))
    return warnings


def _figure_warning(name: str, exc: Exception) -> str:
    hint = " (pip install 'hvff_gym[plot]' for the figures)" if isinstance(exc, ImportError) else ""
    return f"{FIGURES_DIR}/{name} not written: {type(exc).__name__}: {exc}{hint}"


# ------------------------------------------------------------------------------ previous runs


def _listed_workspaces(summary_path: Path) -> list[str]:
    """The workspaces of the run whose ``summary.json`` this is ([] if unreadable)."""
    try:
        listed = json.loads(summary_path.read_text(encoding="utf-8"))["config"]["workspaces"]
    except (OSError, ValueError, KeyError, TypeError):
        return []
    return [w for w in listed if isinstance(w, str)] if isinstance(listed, list) else []


def _png_software(path: Path) -> str | None:
    """The ``Software`` text of a PNG's header chunks, None if it has none or is no PNG."""
    try:
        with path.open("rb") as f:
            if f.read(8) != _PNG_SIGNATURE:
                return None
            while True:
                head = f.read(8)
                if len(head) < 8:
                    return None
                length, kind = struct.unpack(">I4s", head)
                if kind in (b"IDAT", b"IEND") or length > 1 << 20:
                    return None  # text chunks that matter come before the image data
                data = f.read(length)
                f.seek(4, os.SEEK_CUR)  # CRC
                if kind == b"tEXt":
                    key, _, value = data.partition(b"\0")
                    if key == b"Software":
                        return value.decode("latin-1")
    except OSError:
        return None


def run_files(folder: Path) -> list[Path]:
    """The files of an hvff-bench run found in ``folder`` (see the module docstring)."""
    found = [folder / n for n in DATA_FILES if (folder / n).is_file()]
    figs = folder / FIGURES_DIR
    if figs.is_dir():
        listed = {SUCCESS_FIGURE, UNKNOWN_FRACTION_FIGURE} | {
            figures.figure_name(w) for w in _listed_workspaces(folder / "summary.json")
        }
        for path in sorted(figs.glob("*.png")):
            software = _png_software(path) or ""
            if path.is_file() and (
                path.name in listed or software.startswith(figures.SOFTWARE_TAG)
            ):
                found.append(path)
    return found


def _remove_empty(folder: Path) -> None:
    with contextlib.suppress(OSError):  # not empty (a user's file) or not there
        folder.rmdir()


def retire_previous_run(out: Path) -> tuple[list[Path], Path | None]:
    """Move the outputs of an earlier run in ``out`` into ``out/previous/``.

    :meth:`StagedRun.install` calls it only when that run's set is complete. An older run
    already in ``previous/`` is deleted first (its files as found by
    :func:`run_files`, nothing else). If ``previous`` exists but is not a folder, or a
    user's file stands where an output would go, the earlier output is deleted instead.

    Returns:
        The files that were moved or deleted (their old paths), and the folder they were
        moved to (None if there was nothing to move).
    """
    current = run_files(out)
    if not current:
        return [], None
    previous = out / PREVIOUS_DIR
    if previous.is_dir():
        for path in run_files(previous):
            path.unlink()
        _remove_empty(previous / FIGURES_DIR)
    elif not previous.exists():
        previous.mkdir()
    for path in current:
        target = previous / path.relative_to(out)
        if previous.is_dir() and not target.exists():
            target.parent.mkdir(exist_ok=True)
            os.replace(path, target)
        else:
            path.unlink()
    return current, previous if previous.is_dir() else None


def is_complete(folder: Path) -> bool:
    """Whether ``folder`` holds a complete set (its :data:`COMPLETE_MARKER`)."""
    return (folder / COMPLETE_MARKER).is_file()


# ------------------------------------------------------------------------------ staging


@dataclass
class Installed:
    """What :meth:`StagedRun.install` did to the sets already in ``--out``.

    Attributes:
        retired: The complete earlier set's files, moved to ``moved_to`` (or deleted when
            ``moved_to`` is None; see :func:`retire_previous_run`).
        moved_to: ``--out/previous/``, or None.
        dropped: An incomplete earlier set's files, deleted (``previous/`` was kept).
    """

    retired: list[Path] = field(default_factory=list)
    moved_to: Path | None = None
    dropped: list[Path] = field(default_factory=list)


class StagedRun:
    """One run's outputs, written into ``out/incomplete/`` and moved into ``out`` once
    complete (see the module docstring); a context manager that closes ``episodes.csv``.

    Args:
        out: The output folder (``--out``), which must exist.
        episodes: How many episodes the run has (for :meth:`interrupted`).
    """

    def __init__(self, out: Path, episodes: int) -> None:
        self.out = out
        self.staging = out / INCOMPLETE_DIR
        self.episodes = episodes
        self.finished = 0
        self.installed = False
        self._log: TextIO | None = None
        self._header = ""

    def begin(self) -> list[Path]:
        """Empty ``incomplete/`` and start its ``episodes.csv`` (the header).

        Returns:
            The files of an earlier interrupted run that were deleted from ``incomplete/``.

        Raises:
            OSError: if ``incomplete/`` cannot be made (e.g. a user's file has its name).
        """
        if self.staging.exists() and not self.staging.is_dir():
            raise NotADirectoryError(
                f"{self.staging} is not a folder; hvff-bench writes a run there until it is "
                "complete: move it away"
            )
        dropped = run_files(self.staging)
        for path in dropped:
            path.unlink()
        _remove_empty(self.staging / FIGURES_DIR)
        self.staging.mkdir(exist_ok=True)
        self._header = report.episodes_csv([])
        self._log = (self.staging / "episodes.csv").open("w", encoding="utf-8")
        self._log.write(self._header)
        self._log.flush()
        return dropped

    def add(self, run: EpisodeRun) -> None:
        """Append a finished episode's row to ``incomplete/episodes.csv`` and flush it."""
        self.finished += 1
        if self._log is not None:
            # episodes_csv's row, after its header: one formatter for both files.
            self._log.write(report.episodes_csv([run.episode])[len(self._header) :])
            self._log.flush()

    def close(self) -> None:
        """Close ``incomplete/episodes.csv`` (:func:`write_outputs` replaces it)."""
        if self._log is not None:
            self._log.close()
            self._log = None

    def __enter__(self) -> StagedRun:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def install(self) -> Installed:
        """Move the staged set into ``out``; a complete current set goes to ``previous/``.

        Ctrl-C and SIGTERM wait until it is done (:func:`hvff_gym.bench.interrupt.deferred`).
        Call it once :func:`write_outputs` has written into :attr:`staging`.

        Raises:
            RuntimeError: if the staged set is not complete.
        """
        if not is_complete(self.staging):
            raise RuntimeError(f"StagedRun.install: {self.staging} has no {COMPLETE_MARKER}")
        self.close()
        done = Installed()
        with interrupt.deferred():
            if is_complete(self.out):
                done.retired, done.moved_to = retire_previous_run(self.out)
            else:
                done.dropped = run_files(self.out)
                for path in done.dropped:
                    path.unlink()
            staged = run_files(self.staging)
            marker = self.staging / COMPLETE_MARKER
            for path in [p for p in staged if p != marker] + [marker]:
                target = self.out / path.relative_to(self.staging)
                target.parent.mkdir(exist_ok=True)
                os.replace(path, target)
            _remove_empty(self.staging / FIGURES_DIR)
            _remove_empty(self.staging)
            self.installed = True
        return done

    def interrupted(self) -> str:
        """What an interruption leaves, for the one line hvff-bench prints then."""
        if self.installed:
            return f"this run's outputs were complete and are in {self.out}/"
        kept = (
            f"the complete set in {self.out}/ is unchanged"
            if is_complete(self.out)
            else f"{self.out}/ holds no complete set"
        )
        return (
            f"partial results kept in {self.staging}/ ({self.finished} of {self.episodes} "
            f"episodes in its episodes.csv); {kept}"
        )
