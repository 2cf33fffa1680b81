"""Behaviour cloning and DAgger of an expert (the oracle by default), over an SB3 PPO model.

DAgger (Ross, Gordon and Bagnell 2011): round 0 lets the expert drive and clones it
(behaviour cloning); round i >= 1 lets the mixture ``beta_i * expert + (1 - beta_i) *
student`` drive (per step), labels every visited state with the expert's action
(:class:`~baselines.imitation.expert.OracleLabeller`), adds them to the dataset and fits the
student to the whole aggregate. ``beta`` decays geometrically and is 0 once below 0.05.

This module is the loop and its run folder; its parts are modules of their own:
:mod:`~baselines.imitation.episodes` (the envs and the seed splits),
:mod:`~baselines.imitation.collection` (the labelled episodes),
:mod:`~baselines.imitation.fit` (the student model and the behaviour-cloning fit),
:mod:`~baselines.imitation.validation` (validation, model selection's numbers) and
:class:`~baselines.imitation.progress.ProgressLog` (``progress.csv``, ``run.json`` and the
best round's ``model.zip``).
"""

from __future__ import annotations

import json
import math
import platform
import shutil
import time
from collections.abc import Sequence
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from baselines.imitation.collection import Batch, collect
from baselines.imitation.episodes import (
    TEST_FIRST_SEED,
    TRAIN_SEED_BASE,
    VALIDATION_FIRST_SEED,
    make_env,
    train_seed,
)
from baselines.imitation.expert import EXPERTS
from baselines.imitation.fit import bc_fit, imitation_loss, new_student
from baselines.imitation.partial import UnknownFractions
from baselines.imitation.progress import ProgressLog
from baselines.imitation.student import StudentObservation
from baselines.imitation.validation import Evaluation, validate_student


@dataclass
class DaggerConfig:
    """Settings of :func:`run_dagger`.

    Attributes:
        out_dir: The run folder.
        seed: Seeds the network, the beta draws and the training episodes.
        observation: What the student sees.
        rounds: DAgger rounds after round 0 (behaviour cloning).
        bc_episodes: Oracle episodes of round 0 per difficulty.
        episodes_per_round: Episodes per difficulty in each later round.
        difficulties: ``ProceduralParams.difficulty`` of the training episodes (each round
            runs its episodes at each).
        beta0: ``beta`` of round 1; round i has ``beta0 * beta_decay ** (i - 1)``, 0 below
            0.05.
        beta_decay: Factor per round.
        epochs: Passes over the aggregate per round (round 0: ``bc_epochs``).
        bc_epochs: Passes in round 0.
        batch_size: Minibatch of the fit.
        learning_rate: Adam step of the fit.
        max_steps: Step limit of a training episode.
        validation_episodes: Validation episodes per difficulty after each round.
        validation_difficulties: Difficulties of the validation episodes.
        net_arch: Hidden layers (None: ``ppo.yml``'s).
        max_wall_time_s: No new round starts after this [s].
        turned_start_share: Share of training episodes started with a uniform heading.
        staggered_difficulties: Also train on the staggered family at these base
            difficulties (each a training set like those of ``difficulties``).
        validation_staggered_difficulties: Also validate on the staggered family at these;
            their episodes are ``VALIDATION_FIRST_SEED + 1000 * (len(
            validation_difficulties) + j) + k``.
        train_maps: Distinct training workspaces in all (0: a new one every episode): the
            training sets share them equally, and episode ``i`` of a set replays its map
            ``i mod (train_maps // sets)`` (turned starts drawn anew).
        unknown_fraction_range: ``(low, high)``: each training and validation map gets a
            random share of its obstacles unknown
            (:class:`~baselines.imitation.partial.UnknownFractions`; training maps draw from
            the run's generator, validation maps from their seed); None: every map fully
            known.
        unknown_zero_share: With ``unknown_fraction_range``, the share of maps drawn fully
            known (fraction exactly 0).
        expert: Who labels: a name of :data:`baselines.imitation.expert.EXPERTS`
            (``oracle``: every obstacle; ``sensed-oracle``: the known map and the obstacles
            met so far).
    """

    out_dir: str
    seed: int = 0
    observation: dict[str, Any] = field(default_factory=lambda: StudentObservation().to_dict())
    rounds: int = 8
    bc_episodes: int = 100
    episodes_per_round: int = 30
    difficulties: tuple[float, ...] = (0.5, 0.9)
    beta0: float = 0.5
    beta_decay: float = 0.5
    epochs: int = 4
    bc_epochs: int = 10
    batch_size: int = 256
    learning_rate: float = 1e-3
    max_steps: int = 1500
    validation_episodes: int = 20
    validation_difficulties: tuple[float, ...] = (0.5, 0.9)
    net_arch: tuple[int, ...] | None = None
    max_wall_time_s: float = 3000.0
    turned_start_share: float = 0.0
    staggered_difficulties: tuple[float, ...] = ()
    validation_staggered_difficulties: tuple[float, ...] = ()
    train_maps: int = 0
    unknown_fraction_range: tuple[float, float] | None = None
    unknown_zero_share: float = 0.25
    expert: str = "oracle"

    def __post_init__(self) -> None:
        if self.expert not in EXPERTS:
            raise ValueError(
                f"DaggerConfig.expert: unknown expert {self.expert!r}; valid: {sorted(EXPERTS)}"
            )
        self.unknown()  # validates the range and share

    def unknown(self) -> UnknownFractions | None:
        """How the maps' unknown fractions are drawn (None: fully known maps)."""
        return UnknownFractions.from_config(self.unknown_fraction_range, self.unknown_zero_share)

    def training_sets(self) -> list[tuple[str, float]]:
        """``(family, difficulty)`` of each training set."""
        return [("procedural", d) for d in self.difficulties] + [
            ("staggered", d) for d in self.staggered_difficulties
        ]

    def validation_sets(self) -> list[tuple[str, float]]:
        """``(family, difficulty)`` of each validation set, in seed order."""
        return [("procedural", d) for d in self.validation_difficulties] + [
            ("staggered", d) for d in self.validation_staggered_difficulties
        ]

    def beta(self, round_index: int) -> float:
        """The oracle's share of the driving in a round."""
        if round_index == 0:
            return 1.0
        b = self.beta0 * self.beta_decay ** (round_index - 1)
        return b if b >= 0.05 else 0.0


PROGRESS_FIELDS = (
    "round",
    "beta",
    "episodes",
    "labelled_steps",
    "student_steps",
    "dataset_size",
    "env_steps_total",
    "replans",
    "on_policy_loss",
    "train_loss",
    "val_success_rate",
    "val_collision_rate",
    "val_timeout_rate",
    "val_path_efficiency",
    "val_steps",
    "log_std",
    "wall_time_s",
)
"""Columns of ``progress.csv``, one row per round."""


RESUMABLE = ("rounds", "max_wall_time_s", "out_dir")
""":class:`DaggerConfig` settings a resumed run may change (more rounds, a longer wall-time
limit, a moved run folder); every other one must be the run's."""


def _data_path(out: Path, round_index: int) -> Path:
    """Round ``round_index``'s labelled states (what a resumed run aggregates)."""
    return out / "checkpoints" / f"data_round_{round_index}.npz"


def _config_default(name: str) -> Any:
    """A :class:`DaggerConfig` field's default, as ``run.json`` writes it."""
    f = next(f for f in fields(DaggerConfig) if f.name == name)
    value = f.default_factory() if f.default_factory is not MISSING else f.default
    return json.loads(json.dumps(value, default=float))


def resumable_run(config: DaggerConfig) -> dict[str, Any] | None:
    """The record of the run in ``config.out_dir`` that ``config`` continues, or None.

    None when the folder has no ``run.json`` or its run finished no round. A setting the
    record lacks (the run predates it) counts as that setting's default.

    Raises:
        ValueError: if the run's config differs in a setting outside :data:`RESUMABLE`
            (naming each, with both values), or the run was written before runs could
            resume (no saved state).
    """
    path = Path(config.out_dir) / "run.json"
    if not path.is_file():
        return None
    record = json.loads(path.read_text())
    if not record.get("rows"):
        return None
    given = json.loads(json.dumps(asdict(config), default=float))
    old = record.get("config", {})
    differ = [
        f"{k}: run {old.get(k, _config_default(k))!r}, given {given[k]!r}"
        for k in given
        if k not in RESUMABLE and old.get(k, _config_default(k)) != given[k]
    ]
    if differ:
        raise ValueError(
            f"{path}: the run in {config.out_dir} has other settings ({'; '.join(differ)}); "
            f"resume it with its own settings (only {', '.join(RESUMABLE)} may change) or "
            f"train into a new --out"
        )
    last = len(record["rows"]) - 1
    missing = [
        str(p)
        for p in [_data_path(path.parent, r) for r in range(last + 1)]
        + [path.parent / "checkpoints" / f"round_{last}.zip"]
        if not p.is_file()
    ]
    if "resume_state" not in record or missing:
        raise ValueError(
            f"{path}: the run cannot resume (written before runs saved their state, or "
            f"missing {', '.join(missing) or 'resume_state'}); train into a new --out"
        )
    return record


def run_dagger(config: DaggerConfig, command: str = "") -> dict[str, Any]:
    """Round 0 (behaviour cloning), then DAgger rounds; writes the run folder.

    ``out_dir`` receives ``progress.csv`` (one row per round: dataset, losses, validation),
    ``run.json`` (command, config, seeds, machine, rows, best round, wall time),
    ``checkpoints/round_<i>.zip``, and ``model.zip`` (the round with the best validation
    success, ties to fewer collisions, then the later round) with ``observation.json``
    beside it, and ``checkpoints/data_round_<i>.npz`` (each round's labelled states); the
    log is a :class:`~baselines.imitation.progress.ProgressLog` by round. Returns the
    ``run.json`` content.

    A run found in ``out_dir`` (:func:`resumable_run`) resumes after its last finished
    round: its rounds' data, the last round's student, the generators' states and the rows
    are loaded, so that the rounds that follow are those an uninterrupted run would have
    run (every column but the wall times); ``rounds`` and ``max_wall_time_s`` may be raised
    to extend it (the wall time counts every attempt's finished rounds). ``run.json``
    lists each attempt's command under ``commands``.
    """
    t_start = time.perf_counter()
    out = Path(config.out_dir)
    prior = resumable_run(config)
    (out / "checkpoints").mkdir(parents=True, exist_ok=True)
    observe = StudentObservation.from_dict(config.observation)
    observe.save(out)
    observe.save(out / "checkpoints")
    model = new_student(observe, config.seed, config.net_arch)
    rng = np.random.default_rng(config.seed)
    unknown = config.unknown()
    # A generator of its own, so that a run without unknown obstacles draws what it always drew.
    unknown_rng = np.random.default_rng([config.seed, 0x756E6B])
    expert = EXPERTS[config.expert]
    sets = config.training_sets()
    envs = [make_env(d, family) for family, d in sets]
    per_set = config.train_maps // len(sets) if config.train_maps else 0
    if config.train_maps and not 1 <= per_set <= 10_000 // len(sets):
        raise ValueError(
            f"run_dagger: train_maps must give each of the {len(sets)} training "
            f"sets 1-{10_000 // len(sets)} maps, got {config.train_maps}"
        )
    episodes_run = [0] * len(sets)
    data_obs: list[np.ndarray] = []
    data_act: list[np.ndarray] = []
    env_steps = 0
    unknown_drawn: list[float] = []
    log = ProgressLog(
        out,
        "hvff-imitation-run/1",
        command,
        asdict(config),
        _seeds(config, per_set, unknown),
        t_start,
        columns=PROGRESS_FIELDS,
        step_column="round",
    )
    log.record["machine"]["processor"] = platform.processor() or platform.machine()
    start_round = 0
    if prior is not None:  # resume after the last finished round, as if never stopped
        start_round = len(prior["rows"])
        log.resume(prior)
        state = prior["resume_state"]
        rng.bit_generator.state = state["rng"]
        unknown_rng.bit_generator.state = state["unknown_rng"]
        episodes_run = list(state["episodes_run"])
        env_steps = int(prior["env_steps"])
        for r in range(start_round):
            with np.load(_data_path(out, r)) as z:
                data_obs.append(z["observations"])
                data_act.append(z["actions"])
                unknown_drawn.extend(z["unknown"].tolist())
        model.set_parameters(str(out / "checkpoints" / f"round_{start_round - 1}.zip"))
        assert log.best is not None
        shutil.copyfile(out / "checkpoints" / f"round_{log.best[2]}.zip", out / "model.zip")
        log.t0 = t_start = t_start - float(prior.get("wall_time_s", 0.0))
        print(f"resuming {out} after round {start_round - 1}", flush=True)
    for r in range(start_round, config.rounds + 1):
        if r > 0 and time.perf_counter() - t_start > config.max_wall_time_s:
            log.record["stopped"] = f"wall time limit before round {r}"
            log.save()  # the last round's record does not say it stopped
            break
        beta = config.beta(r)
        n_eps = config.bc_episodes if r == 0 else config.episodes_per_round
        batches = []
        for j, env in enumerate(envs):
            if per_set:  # a fixed pool of maps: round index 99 is reserved for it
                seeds = [
                    train_seed(config.seed, 99, j * per_set + (episodes_run[j] + i) % per_set)
                    for i in range(n_eps)
                ]
            else:
                seeds = [train_seed(config.seed, r, j * n_eps + i) for i in range(n_eps)]
            episodes_run[j] += n_eps
            fractions = None if unknown is None else [unknown.draw(unknown_rng) for _ in seeds]
            if fractions is not None:
                unknown_drawn.extend(fractions)
            batches.append(
                collect(
                    env,
                    observe,
                    seeds,
                    model=None if r == 0 else model,
                    beta=beta,
                    max_steps=config.max_steps,
                    rng=rng,
                    turned_start_share=config.turned_start_share,
                    unknown_fractions=fractions,
                    expert=expert,
                )
            )
        new_obs = np.concatenate([b.observations for b in batches])
        new_act = np.concatenate([b.actions for b in batches])
        drawn_here = unknown_drawn[len(unknown_drawn) - len(sets) * n_eps :] if unknown else []
        np.savez(
            _data_path(out, r),
            observations=new_obs,
            actions=new_act,
            unknown=np.asarray(drawn_here, dtype=np.float64),
        )
        on_policy = imitation_loss(model, new_obs, new_act) if r > 0 else math.nan
        data_obs.append(new_obs)
        data_act.append(new_act)
        env_steps += len(new_act)
        all_obs = np.concatenate(data_obs)
        all_act = np.concatenate(data_act)
        losses = bc_fit(
            model,
            all_obs,
            all_act,
            epochs=config.bc_epochs if r == 0 else config.epochs,
            batch_size=config.batch_size,
            learning_rate=config.learning_rate,
            seed=config.seed + r,
        )
        ckpt = out / "checkpoints" / f"round_{r}.zip"
        model.save(ckpt)
        vals = validate_student(
            model, observe, config.validation_sets(), config.validation_episodes, unknown=unknown
        )
        row = _round_row(r, beta, batches, len(all_act), env_steps, on_policy, losses[-1], vals)
        row["log_std"] = [round(float(x), 3) for x in model.policy.log_std.detach()]
        row["wall_time_s"] = log.wall_time_s()
        row["val_by_difficulty"] = {
            (
                str(v.difficulty) if v.family == "procedural" else f"{v.family}:{v.difficulty}"
            ): asdict(v)
            for v in vals
        }
        updates: dict[str, Any] = {"wall_time_s": log.wall_time_s(), "env_steps": env_steps}
        if unknown is not None:
            drawn = np.asarray(unknown_drawn)
            updates["unknown_drawn"] = {
                "episodes": len(drawn),
                "fully_known": int((drawn == 0).sum()),
                "mean": round(float(drawn.mean()), 4),
            }
        updates["resume_state"] = {
            "rng": rng.bit_generator.state,
            "unknown_rng": unknown_rng.bit_generator.state,
            "episodes_run": list(episodes_run),
        }
        log.add_row(row, ckpt, **updates)
        print(
            f"round {r}: beta {beta:.3f}, dataset {len(all_act)}, on-policy loss "
            f"{on_policy:.4f}, train loss {losses[-1]:.4f}, val success "
            f"{row['val_success_rate']:.2f} (collisions {row['val_collision_rate']:.2f}), "
            f"{row['wall_time_s']:.0f} s",
            flush=True,
        )
    for env in envs:
        env.close()
    return log.record


def _seeds(config: DaggerConfig, per_set: int, unknown: UnknownFractions | None) -> dict[str, Any]:
    """``run.json``'s ``seeds``: how the run's training, validation and test seeds (and its
    unknown fractions) are derived."""
    sets = config.training_sets()
    return {
        "train": (
            f"{TRAIN_SEED_BASE} * (1 + seed) + 10000 * 99 + set * {per_set} + episode % {per_set}"
            if per_set
            else f"{TRAIN_SEED_BASE} * (1 + seed) + 10000 * round + episode"
        ),
        "training_sets": [f"{f}:{d}" for f, d in sets],
        "validation_sets": [f"{f}:{d}" for f, d in config.validation_sets()],
        "validation_first": VALIDATION_FIRST_SEED,
        "test_first": TEST_FIRST_SEED,
        **(
            {
                "unknown_fractions": unknown.to_dict(),
                "training_unknown": "UnknownFractions.draw(default_rng([seed, 0x756E6B]))"
                ", one per episode in order; the choice seeded by the map's seed",
                "validation_unknown": "UnknownFractions.for_episode(reset seed)",
            }
            if unknown is not None
            else {}
        ),
    }


def _round_row(
    round_index: int,
    beta: float,
    batches: Sequence[Batch],
    dataset_size: int,
    env_steps: int,
    on_policy_loss: float,
    train_loss: float,
    vals: Sequence[Evaluation],
) -> dict[str, Any]:
    """A round's row up to its validation columns (``log_std`` and ``wall_time_s`` follow)."""
    n_val = sum(v.episodes for v in vals)
    successes = sum(v.successes for v in vals)
    effs = [v.path_efficiency * v.successes for v in vals if v.successes]
    return {
        "round": round_index,
        "beta": beta,
        "episodes": sum(b.episodes for b in batches),
        "labelled_steps": sum(b.steps for b in batches),
        "student_steps": sum(b.student_steps for b in batches),
        "dataset_size": dataset_size,
        "env_steps_total": env_steps,
        "replans": sum(b.replans for b in batches),
        "on_policy_loss": on_policy_loss,
        "train_loss": train_loss,
        "val_success_rate": successes / n_val,
        "val_collision_rate": sum(v.collisions for v in vals) / n_val,
        "val_timeout_rate": sum(v.timeouts for v in vals) / n_val,
        "val_path_efficiency": sum(effs) / successes if effs else math.nan,
        "val_steps": sum(v.steps for v in vals),
    }
