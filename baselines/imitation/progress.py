"""What the runs of :mod:`baselines.imitation` share: their log, and the PPO runs' training
envs.

:func:`baselines.imitation.finetune.run_finetune` (PPO fine-tuning of a student) and
:func:`baselines.imitation.recurrent.run_rl` (PPO or recurrent PPO from scratch) train on
the same kind of vectorised envs (:func:`training_venv`). They and
:func:`baselines.imitation.dagger.run_dagger` validate as they train and log it in the
same way (:class:`ProgressLog`): a row per validation (a PPO run's every so many steps, a
DAgger round) in ``progress.csv`` and ``run.json``, the best checkpoint (validation
success, then fewer collisions, then the later one) copied to ``model.zip``.
"""

from __future__ import annotations

import csv
import json
import math
import platform
import shutil
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import gymnasium as gym

from baselines.imitation.episodes import make_env
from baselines.imitation.partial import RandomUnknownFraction, UnknownFractions
from baselines.imitation.student import StudentObservation
from baselines.imitation.validation import Evaluation

FIELDS = (
    "timesteps",
    "val_success_rate",
    "val_collision_rate",
    "train_success_rate",
    "train_episodes",
    "wall_time_s",
)
"""Columns of a PPO run's ``progress.csv``."""


def training_venv(
    observe: StudentObservation,
    sets: Sequence[tuple[str, float]],
    n_envs: int,
    seed: int,
    unknown: UnknownFractions | None = None,
) -> Any:
    """The training envs of a PPO run: ``n_envs`` envs cycling over ``sets``.

    A ``DummyVecEnv`` of ``observe.wrap(make_env(difficulty, family))``, in a
    ``VecMonitor`` that reports ``is_success``, in a ``VecFrameStack`` if ``observe``
    stacks frames, seeded with ``venv.seed(seed)`` (env k is ``reset(seed=seed + k)`` once,
    then unseeded).

    Args:
        observe: What the policy sees.
        sets: ``(family, difficulty)`` of the envs; env k gets ``sets[k % len(sets)]``.
        n_envs: Number of envs.
        seed: The vector env's seed.
        unknown: If given, env k draws every episode's unknown fraction from it
            (:class:`~baselines.imitation.partial.RandomUnknownFraction`, seeded
            ``seed + k``).
    """
    from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack, VecMonitor

    def factory(k: int) -> Callable[[], gym.Env]:
        family, d = sets[k % len(sets)]
        if unknown is None:
            return lambda: observe.wrap(make_env(d, family))
        return lambda: observe.wrap(RandomUnknownFraction(make_env(d, family), unknown, seed + k))

    venv: Any = VecMonitor(
        DummyVecEnv([factory(k) for k in range(n_envs)]), info_keywords=("is_success",)
    )
    if observe.frame_stack > 1:
        venv = VecFrameStack(venv, observe.frame_stack)
    venv.seed(seed)
    return venv


class ProgressLog:
    """``progress.csv``, ``run.json`` and ``model.zip`` of a run that validates as it trains.

    Creating it writes the header of ``out / "progress.csv"``; ``record`` is what
    ``run.json`` holds: ``format``, ``command``, ``config``, ``seeds``, ``machine`` and
    ``rows`` (one per :meth:`add_row`), then what :meth:`add_row` and the run add.

    Args:
        out: The run folder.
        format_name: ``record["format"]``, e.g. ``"hvff-imitation-rl/1"``.
        command: The command line that started the run.
        config: The run's settings (a dataclass's ``asdict``).
        seeds: How the run's seeds are derived (for ``run.json``).
        t0: ``time.perf_counter()`` at the run's start (wall times count from it).
        columns: The columns of ``progress.csv`` (keys of every row); a PPO run's
            :data:`FIELDS` by default.
        step_column: The column that counts the run's progress (ties of the best row go
            to the later one; ``record["best_<step_column>"]`` names the best row's).

    Attributes:
        record: The content of ``run.json``.
        rows: The validation rows so far (``record["rows"]``).
        episodes: Training episodes' successes since the last row (:meth:`count_episodes`).
        best: ``(success rate, -collision rate, step)`` of the best row, None before one.
    """

    def __init__(
        self,
        out: Path,
        format_name: str,
        command: str,
        config: Mapping[str, Any],
        seeds: Mapping[str, Any],
        t0: float,
        *,
        columns: Sequence[str] = FIELDS,
        step_column: str = "timesteps",
    ) -> None:
        self.out = out
        self.t0 = t0
        self.columns = tuple(columns)
        self.step_column = step_column
        self.rows: list[dict[str, Any]] = []
        self.episodes: list[bool] = []
        self.best: tuple[float, float, int] | None = None
        self.record: dict[str, Any] = {
            "format": format_name,
            "command": command,
            "config": dict(config),
            "seeds": dict(seeds),
            "machine": {"python": sys.version.split()[0], "platform": platform.platform()},
            "rows": self.rows,
        }
        self.csv_path = out / "progress.csv"
        with self.csv_path.open("w", newline="") as f:
            csv.writer(f).writerow(self.columns)

    def wall_time_s(self) -> float:
        """Seconds since the run started, to 0.1 s."""
        return round(time.perf_counter() - self.t0, 1)

    def count_episodes(self, infos: Iterable[Mapping[str, Any]]) -> None:
        """Note the training episodes that ended in a step's ``infos`` (those with a
        ``VecMonitor`` ``"episode"`` entry), each as its ``is_success``."""
        for info in infos:
            if "episode" in info:
                self.episodes.append(bool(info.get("is_success", False)))

    def add(
        self, steps: int, checkpoint: Path, vals: Sequence[Evaluation], **extra: Any
    ) -> dict[str, Any]:
        """Log the validation of ``checkpoint`` after ``steps`` steps of a PPO run.

        Builds the row of :data:`FIELDS` (and ``val_by_set``) and logs it with
        :meth:`add_row` (``record``'s ``best_timesteps``, then ``extra``, then
        ``wall_time_s``), then prints a line.

        Args:
            steps: Training steps so far.
            checkpoint: The saved model that was validated.
            vals: Its outcome on each validation set.
            **extra: More entries for ``record`` (e.g. ``timesteps_run``).

        Returns:
            The row.
        """
        n = sum(v.episodes for v in vals)
        episodes = self.episodes
        row: dict[str, Any] = {
            "timesteps": steps,
            "val_success_rate": sum(v.successes for v in vals) / n,
            "val_collision_rate": sum(v.collisions for v in vals) / n,
            "train_success_rate": (sum(episodes) / len(episodes) if episodes else math.nan),
            "train_episodes": len(episodes),
            "wall_time_s": self.wall_time_s(),
            "val_by_set": {f"{v.family}:{v.difficulty}": asdict(v) for v in vals},
        }
        episodes.clear()
        self.add_row(row, checkpoint, **extra, wall_time_s=row["wall_time_s"])
        print(
            f"{steps} steps: val success {row['val_success_rate']:.3f} (collisions "
            f"{row['val_collision_rate']:.3f}), train success "
            f"{row['train_success_rate']:.2f} of {row['train_episodes']}, "
            f"{row['wall_time_s']:.0f} s",
            flush=True,
        )
        return row

    def _key(self, row: Mapping[str, Any]) -> tuple[float, float, int]:
        """How rows rank: validation success, then fewer collisions, then the later one."""
        success, collisions = float(row["val_success_rate"]), float(row["val_collision_rate"])
        return (success, -collisions, int(row[self.step_column]))

    def add_row(self, row: dict[str, Any], checkpoint: Path, **updates: Any) -> None:
        """Log a validated checkpoint's ``row`` (every one of :attr:`columns`, with
        ``val_success_rate`` and ``val_collision_rate``; more keys go to ``run.json`` only).

        Appends it to ``progress.csv`` and ``record["rows"]``, copies ``checkpoint`` to
        ``model.zip`` if the row is the best so far, sets ``record``'s
        ``best_<step_column>``, then ``updates`` in their order, and writes ``run.json``.
        """
        self.rows.append(row)
        with self.csv_path.open("a", newline="") as f:
            csv.writer(f).writerow([row[k] for k in self.columns])
        key = self._key(row)
        if self.best is None or key > self.best:
            self.best = key
            shutil.copyfile(checkpoint, self.out / "model.zip")
        self.record[f"best_{self.step_column}"] = self.best[2]
        self.record.update(updates)
        self.save()

    def resume(self, prior: Mapping[str, Any]) -> None:
        """Continue the run whose ``run.json`` held ``prior``, as if it had never stopped.

        ``record`` becomes ``prior``'s with this attempt's ``config``, this attempt's command
        added to ``commands`` (the first attempt's listed first) and no ``stopped``; its
        rows are taken over (written to ``progress.csv`` again) and :attr:`best` is that of
        them. ``model.zip`` is left as it is: the caller copies the best row's checkpoint.
        """
        command = self.record["command"]
        self.record = {**prior, "config": self.record["config"], "rows": self.rows}
        self.record.setdefault("commands", [prior["command"]]).append(command)
        self.record.pop("stopped", None)
        self.rows.extend(prior["rows"])
        for row in self.rows:
            key = self._key(row)
            self.best = key if self.best is None or key > self.best else self.best
        with self.csv_path.open("a", newline="") as f:
            csv.writer(f).writerows([row[k] for k in self.columns] for row in self.rows)

    def save(self) -> None:
        """Write ``record`` to ``run.json`` (whole, then renamed, so that a kill mid-write
        leaves the previous one)."""
        tmp = self.out / "run.json.tmp"
        tmp.write_text(json.dumps(self.record, indent=2, default=float) + "\n")
        tmp.replace(self.out / "run.json")
