"""PPO fine-tuning of a DAgger student on its own training distribution.

The student is an SB3 ``PPO`` model, so ``PPO.load(model.zip, env=...)`` (checked:
:func:`hvff_gym.policies.model_files.load_sb3`) continues it with PPO unchanged, on the
geodesic progress reward (``reward={"progress_metric": "geodesic"}``, as the PPO
generalist trains). Its value head was never trained (DAgger fits the actor only), so the
first ``value_warmup_steps`` freeze the actor (features, policy MLP, action head,
``log_std``): PPO's update then only fits the critic, and the clone is not pushed around by
the advantages of a random value function.

Every ``eval_every_steps`` the deterministic student runs on the validation sets of
:mod:`baselines.imitation.episodes` (never the test split or a Table 2 workspace); the
checkpoint with the best validation success (ties: fewer collisions, then the later one)
is the run's ``model.zip``.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from baselines.imitation.episodes import VALIDATION_FIRST_SEED
from baselines.imitation.partial import DEFAULT_ZERO_SHARE, UnknownFractions
from baselines.imitation.progress import FIELDS, ProgressLog, training_venv
from baselines.imitation.student import StudentObservation
from baselines.imitation.validation import validate_student
from hvff_gym.policies.model_files import load_sb3

__all__ = ["FIELDS", "FinetuneConfig", "run_finetune"]


@dataclass
class FinetuneConfig:
    """Settings of :func:`run_finetune`.

    Attributes:
        model: The student's ``model.zip`` (its ``observation.json`` beside it).
        out_dir: The run folder.
        seed: Seeds PPO and the training envs.
        timesteps: PPO steps in all (warm-up included).
        value_warmup_steps: Steps with the actor frozen.
        n_envs: Training envs (a ``DummyVecEnv``).
        sets: ``(family, difficulty)`` of the training envs, cycled over the ``n_envs``.
        learning_rate: Adam step (constant).
        clip_range: PPO's clip range.
        ent_coef: Entropy bonus.
        n_steps: Rollout steps per env.
        eval_every_steps: Validation every this many steps (all envs together).
        validation_sets: ``(family, difficulty)`` of the validation sets, in
            ``dagger.DaggerConfig.validation_sets`` seed order.
        validation_episodes: Episodes per validation set.
        unknown_fraction_range: ``(low, high)``: every training and validation episode's map
            gets a random share of its obstacles unknown, as in
            :class:`~baselines.imitation.dagger.DaggerConfig` (training envs draw from their
            own seeded generators); None: fully known maps.
        unknown_zero_share: With ``unknown_fraction_range``, the share of fully known maps.
    """

    model: str
    out_dir: str
    seed: int = 0
    timesteps: int = 200_000
    value_warmup_steps: int = 20_000
    n_envs: int = 4
    sets: tuple[tuple[str, float], ...] = (
        ("procedural", 0.5),
        ("procedural", 0.9),
        ("staggered", 0.5),
    )
    learning_rate: float = 5e-5
    clip_range: float = 0.1
    ent_coef: float = 0.0
    n_steps: int = 1024
    eval_every_steps: int = 40_000
    validation_sets: tuple[tuple[str, float], ...] = (
        ("procedural", 0.5),
        ("procedural", 0.9),
        ("staggered", 0.5),
    )
    validation_episodes: int = 15
    unknown_fraction_range: tuple[float, float] | None = None
    unknown_zero_share: float = DEFAULT_ZERO_SHARE

    def __post_init__(self) -> None:
        self.unknown()  # validates the range and share

    def unknown(self) -> UnknownFractions | None:
        """How the maps' unknown fractions are drawn (None: fully known maps)."""
        return UnknownFractions.from_config(self.unknown_fraction_range, self.unknown_zero_share)


def _actor_parameters(model: Any) -> list[Any]:
    policy = model.policy
    return (
        list(policy.pi_features_extractor.parameters())
        + list(policy.mlp_extractor.policy_net.parameters())
        + list(policy.action_net.parameters())
        + [policy.log_std]
    )


def run_finetune(config: FinetuneConfig, command: str = "") -> dict[str, Any]:
    """Fine-tune ``config.model`` with PPO; writes ``progress.csv``, ``run.json``,
    ``checkpoints/step_<n>.zip`` and ``model.zip`` (+ ``observation.json``)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback

    t0 = time.perf_counter()
    out = Path(config.out_dir)
    (out / "checkpoints").mkdir(parents=True, exist_ok=True)
    observe = StudentObservation.beside(config.model)
    observe.save(out)
    observe.save(out / "checkpoints")
    unknown = config.unknown()
    venv = training_venv(observe, config.sets, config.n_envs, config.seed, unknown)
    # Floats here: PPO._setup_model turns them into the constant schedules.
    # Checked (hvff_gym.policies.model_files): a shipped student loads without running its
    # pickles; any other needs HVFF_GYM_TRUST_MODELS=1.
    model = load_sb3(
        config.model,
        PPO,
        env=venv,
        seed=config.seed,
        custom_objects={
            "learning_rate": config.learning_rate,
            "clip_range": config.clip_range,
            "n_steps": config.n_steps,
            "ent_coef": config.ent_coef,
        },
    )
    log = ProgressLog(
        out,
        "hvff-imitation-finetune/1",
        command,
        asdict(config),
        {
            "validation_first": VALIDATION_FIRST_SEED,
            "validation": "VALIDATION_FIRST_SEED + 1000 * set + episode",
            **(
                {
                    "unknown_fractions": unknown.to_dict(),
                    "training_unknown": "RandomUnknownFraction(seed + env index)",
                    "validation_unknown": "UnknownFractions.for_episode(reset seed)",
                }
                if unknown is not None
                else {}
            ),
        },
        t0,
    )

    def validate(steps: int) -> None:
        ckpt = out / "checkpoints" / f"step_{steps}.zip"
        model.save(ckpt)
        vals = validate_student(
            model, observe, config.validation_sets, config.validation_episodes, unknown=unknown
        )
        log.add(steps, ckpt, vals)

    class _Every(BaseCallback):
        def __init__(self, offset: int) -> None:
            super().__init__()
            self.offset = offset
            self.next = (offset // config.eval_every_steps + 1) * config.eval_every_steps

        def _on_step(self) -> bool:
            log.count_episodes(self.locals.get("infos", []))
            steps = self.offset + self.num_timesteps
            if steps >= self.next:
                self.next += config.eval_every_steps
                validate(steps)
            return True

    validate(0)
    warm = min(config.value_warmup_steps, config.timesteps)
    actor = _actor_parameters(model)
    if warm > 0:
        for p in actor:
            p.requires_grad_(False)
        model.learn(warm, callback=_Every(0), reset_num_timesteps=True)
        for p in actor:
            p.requires_grad_(True)
    if config.timesteps > warm:
        model.learn(config.timesteps - warm, callback=_Every(warm), reset_num_timesteps=True)
    if not log.rows or log.rows[-1]["timesteps"] < config.timesteps:
        validate(config.timesteps)
    venv.close()
    log.record["wall_time_s"] = log.wall_time_s()
    log.save()
    return log.record
