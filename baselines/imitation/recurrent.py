"""PPO from scratch on the student's observation, with or without memory (issue 13's ablations).

Two learners on exactly the observation of the shipped imitation student
(:class:`baselines.imitation.student.StudentObservation`: the env's observation, optionally
followed by the known map's cost-to-go window), on the families the shipped student trained
on (``procedural:0.5``, ``procedural:0.9``, ``staggered:0.5``) with the geodesic progress
reward (``reward={"progress_metric": "geodesic"}``, as :mod:`baselines.imitation.finetune`
fine-tunes):

- ``algo="recurrent-ppo"``: sb3-contrib's ``RecurrentPPO`` with ``MlpLstmPolicy`` (PPO,
  Schulman, Wolski, Dhariwal, Radford and Klimov 2017, "Proximal Policy Optimization
  Algorithms", the clipped objective of their eq. 7 with GAE, Schulman et al. 2016; the
  actor and the critic each read the observation through an LSTM, Hochreiter and
  Schmidhuber 1997, "Long Short-Term Memory", whose state is zeroed at every episode
  start);
- ``algo="ppo"``: SB3's ``PPO`` with the memoryless 128 x 128 ``MlpPolicy``: the same
  budget, envs and reward, so that "imitation vs PPO from scratch" is measured with the map.

PPO settings are ``baselines/hyperparams/ppo.yml``'s ``HVFF-Random-v0`` entry (the PPO
generalist's: gamma 0.999, GAE lambda 0.98, 512-step rollouts, 10 epochs, learning rate
3e-4, clip 0.2, entropy 0.001, ``log_std_init`` -0.5) as the defaults of
:class:`RLConfig`. The observation is already in ``[-1, 1]`` (ranges, goal, velocities and
window are scaled by the env and ``KnownMapFeatures``), so no ``VecNormalize`` is used:
the model loads and runs from its ``model.zip`` and ``observation.json`` alone, as a student
does.

Every ``eval_every_steps`` the deterministic policy runs on the validation sets of
:mod:`baselines.imitation.episodes` (the seeds the shipped student was selected on; never the
test split nor a Table 2 workspace); the best checkpoint (validation success, then fewer
collisions, then the later one) is the run's ``model.zip``. A run writes ``progress.csv``,
``run.json`` (command, seed, wall time, steps, the validation curve), ``checkpoints/``,
``observation.json`` and ``rl.json`` (the algorithm, so that :func:`load_rl_model` knows which
class loads the zip).

``hvff-bench`` runs a saved model as the plugin ``baselines.imitation.recurrent:RLStudent``
(``$HVFF_RL_MODEL`` names the ``model.zip``).
"""

from __future__ import annotations

import functools
import json
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import torch
from sb3_contrib import RecurrentPPO
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
from stable_baselines3 import PPO

from baselines.imitation.episodes import FAMILIES, VALIDATION_FIRST_SEED
from baselines.imitation.progress import ProgressLog, training_venv
from baselines.imitation.student import StudentObservation
from baselines.imitation.validation import Evaluation, student_factory, validate_student
from hvff_gym.policies.base import Info, Information, Planner, Policy
from hvff_gym.policies.model_files import load_sb3

ALGORITHMS = ("recurrent-ppo", "ppo")
"""Learners :func:`run_rl` trains: sb3-contrib ``RecurrentPPO`` (LSTM) or SB3 ``PPO`` (MLP)."""

RL_FILE = "rl.json"
"""Written beside a run's ``model.zip``: ``{"algo": ...}``, read by :func:`load_rl_model`."""

MODEL_ENV = "HVFF_RL_MODEL"
"""Environment variable naming the model that :class:`RLStudent` loads."""

DEFAULT_SETS: tuple[tuple[str, float], ...] = (
    ("procedural", 0.5),
    ("procedural", 0.9),
    ("staggered", 0.5),
)
"""Training and validation sets: those the shipped student was fine-tuned and selected on."""


def cost_window() -> dict[str, Any]:
    """The shipped student's observation layout: the 9 x 9 cost-to-go window, 0.5 m apart."""
    from hvff_gym.envs.observations import KnownMapObservationConfig

    known = KnownMapObservationConfig(window_cells=9, window_cell_m=0.5, channels=("cost",))
    return StudentObservation(known).to_dict()


@dataclass
class RLConfig:
    """Settings of :func:`run_rl`.

    Attributes:
        out_dir: The run folder.
        algo: One of :data:`ALGORITHMS`.
        observation: :meth:`StudentObservation.to_dict` of what the policy sees (default:
            the shipped student's cost-to-go window; ``{"known_map": None}``: sensors
            only). Frame stacking is not supported here (the LSTM is the memory).
        seed: Seeds the network, PPO's sampling and the training envs.
        timesteps: PPO steps in all (all envs together).
        n_envs: Training envs (a ``DummyVecEnv``), cycling over ``sets``.
        sets: ``(family, difficulty)`` of the training envs.
        n_steps: Rollout steps per env.
        batch_size: Minibatch size in steps (``RecurrentPPO`` cuts it into sequences).
        n_epochs: Passes over each rollout.
        gamma: Discount per step.
        gae_lambda: GAE's lambda.
        learning_rate: Adam step (constant).
        clip_range: PPO's clip range.
        ent_coef: Entropy bonus.
        vf_coef: Value loss weight.
        max_grad_norm: Gradient clipping norm.
        net_arch: Hidden layers of the actor and of the critic (after the LSTM).
        lstm_hidden_size: LSTM units (actor's and critic's each; ``recurrent-ppo`` only).
        log_std_init: Initial log standard deviation of the Gaussian policy.
        eval_every_steps: Validation every this many steps.
        validation_sets: ``(family, difficulty)`` of the validation sets, in
            ``validation.validate_student`` seed order.
        validation_episodes: Episodes per validation set.
        max_wall_time_s: Stop training after this wall time (then validate once more).
        final_validation_episodes: Then run the selected ``model.zip`` on each validation
            set with this many episodes (0: do not), recorded as ``final_validation``.
    """

    out_dir: str
    algo: str = "recurrent-ppo"
    observation: dict[str, Any] = field(default_factory=cost_window)
    seed: int = 0
    timesteps: int = 1_000_000
    n_envs: int = 6
    sets: tuple[tuple[str, float], ...] = DEFAULT_SETS
    n_steps: int = 512
    batch_size: int = 256
    n_epochs: int = 10
    gamma: float = 0.999
    gae_lambda: float = 0.98
    learning_rate: float = 3e-4
    clip_range: float = 0.2
    ent_coef: float = 0.001
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    net_arch: tuple[int, ...] = (128, 128)
    lstm_hidden_size: int = 128
    log_std_init: float = -0.5
    eval_every_steps: int = 100_000
    validation_sets: tuple[tuple[str, float], ...] = DEFAULT_SETS
    validation_episodes: int = 15
    max_wall_time_s: float = 2400.0
    final_validation_episodes: int = 0

    def __post_init__(self) -> None:
        if self.algo not in ALGORITHMS:
            raise ValueError(f"RLConfig: algo must be one of {ALGORITHMS}, got {self.algo!r}")
        for name in (
            "timesteps",
            "n_envs",
            "n_steps",
            "batch_size",
            "n_epochs",
            "lstm_hidden_size",
            "eval_every_steps",
            "validation_episodes",
        ):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"RLConfig: {name} must be an int >= 1, got {value!r}")
        if not (0.0 < self.gamma <= 1.0 and 0.0 <= self.gae_lambda <= 1.0):
            raise ValueError(
                f"RLConfig: need gamma in (0, 1] and gae_lambda in [0, 1], got "
                f"{self.gamma!r}, {self.gae_lambda!r}"
            )
        if not (self.learning_rate > 0 and self.clip_range > 0 and self.max_wall_time_s > 0):
            raise ValueError(
                "RLConfig: learning_rate, clip_range and max_wall_time_s must be > 0, got "
                f"{self.learning_rate!r}, {self.clip_range!r}, {self.max_wall_time_s!r}"
            )
        for family, _ in (*self.sets, *self.validation_sets):
            if family not in FAMILIES:
                raise ValueError(f"RLConfig: unknown family {family!r}; valid: {FAMILIES}")
        if not self.sets or not self.validation_sets:
            raise ValueError("RLConfig: sets and validation_sets must not be empty")
        if StudentObservation.from_dict(self.observation).frame_stack != 1:
            raise ValueError("RLConfig: frame stacking is not supported (observation)")


# ------------------------------------------------------------------------------ the model


class FastLstmPolicy(RecurrentActorCriticPolicy):
    """sb3-contrib's ``MlpLstmPolicy`` with one LSTM call per sequence in training.

    sb3-contrib steps its LSTM one time step at a time whenever a sequence holds an episode
    start (in training, nearly always: 1,536 steps and one update took 127 s that way on the
    loaded 2-core machine, 24 s with this). Its rollout buffer cuts sequences at episode
    starts, so a start is only ever a sequence's first step; zeroing those sequences'
    initial state and running each sequence in one call is the same recurrence (the
    per-step loop applies ``(1 - episode_start) * state`` at step 0 only). Any other
    pattern takes sb3-contrib's per-step loop.
    """

    @staticmethod
    def _process_sequence(
        features: torch.Tensor,
        lstm_states: tuple[torch.Tensor, torch.Tensor],
        episode_starts: torch.Tensor,
        lstm: torch.nn.LSTM,
    ) -> Any:  # (output, (h, c)); sb3-contrib annotates it as a pair of tensors
        n_seq = lstm_states[0].shape[1]
        starts = episode_starts.reshape((n_seq, -1)).swapaxes(0, 1)
        if starts.shape[0] > 1 and bool(torch.all(starts[1:] == 0.0)):
            keep = (1.0 - starts[0]).view(1, n_seq, 1)
            sequence = features.reshape((n_seq, -1, lstm.input_size)).swapaxes(0, 1)
            output, states = lstm(sequence, (keep * lstm_states[0], keep * lstm_states[1]))
            return torch.flatten(output.transpose(0, 1), start_dim=0, end_dim=1), states
        return RecurrentActorCriticPolicy._process_sequence(
            features, lstm_states, episode_starts, lstm
        )


def _algorithm(algo: str) -> Any:
    if algo == "recurrent-ppo":
        return RecurrentPPO
    if algo == "ppo":
        return PPO
    raise ValueError(f"unknown algo {algo!r}; valid: {ALGORITHMS}")


def new_model(config: RLConfig, venv: Any) -> Any:
    """A fresh ``RecurrentPPO`` (``MlpLstmPolicy``) or ``PPO`` (``MlpPolicy``) on ``venv``."""
    arch = list(config.net_arch)
    policy_kwargs: dict[str, Any] = {
        "net_arch": {"pi": arch, "vf": arch},
        "log_std_init": config.log_std_init,
    }
    if config.algo == "recurrent-ppo":
        policy_kwargs["lstm_hidden_size"] = config.lstm_hidden_size
        policy: Any = FastLstmPolicy
    else:
        policy = "MlpPolicy"
    return _algorithm(config.algo)(
        policy,
        venv,
        n_steps=config.n_steps,
        batch_size=config.batch_size,
        n_epochs=config.n_epochs,
        gamma=config.gamma,
        gae_lambda=config.gae_lambda,
        learning_rate=config.learning_rate,
        clip_range=config.clip_range,
        ent_coef=config.ent_coef,
        vf_coef=config.vf_coef,
        max_grad_norm=config.max_grad_norm,
        policy_kwargs=policy_kwargs,
        seed=config.seed,
        device="cpu",
        verbose=0,
    )


def save_model(model: Any, path: str | Path, algo: str, observe: StudentObservation) -> Path:
    """Save ``model`` to ``path`` (a ``.zip``) with ``observation.json`` and ``rl.json``
    beside it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    model.save(path)
    observe.save(path.parent)
    (path.parent / RL_FILE).write_text(json.dumps({"algo": algo}) + "\n")
    return path


def algo_beside(model_path: str | Path) -> str:
    """The algorithm named in the ``rl.json`` beside ``model_path`` (``"ppo"`` if none)."""
    path = Path(model_path).with_name(RL_FILE)
    if not path.is_file():
        return "ppo"
    algo = str(json.loads(path.read_text()).get("algo", "ppo"))
    if algo not in ALGORITHMS:
        raise ValueError(f"{path}: unknown algo {algo!r}; valid: {ALGORITHMS}")
    return algo


@functools.lru_cache(maxsize=4)
def load_rl_model(path: str, trusted: bool = False) -> Any:
    """The model at ``path`` on the CPU, loaded by the class its ``rl.json`` names (cached),
    through :func:`hvff_gym.policies.model_files.load_sb3`: a model that is not shipped
    needs ``HVFF_GYM_TRUST_MODELS=1``, unless ``trusted`` (the caller's own run wrote it)."""
    return load_sb3(path, _algorithm(algo_beside(path)), trusted=trusted)


# ------------------------------------------------------------------------------ the policy


class RLStudent:
    """A PPO or recurrent PPO model as a :class:`~hvff_gym.policies.base.Policy`.

    Deterministic actions through the model's ``predict``; a recurrent model's LSTM state
    is dropped at every :meth:`reset` and ``episode_start`` is set for the first step, so an
    episode never sees the previous one's memory.

    Args:
        model: The SB3 ``PPO`` or sb3-contrib ``RecurrentPPO`` model.
        observe: What it observes (copied: the copy holds the episode's state).
        env: The env it acts in (its known map is read at every :meth:`reset`).

    Raises:
        ValueError: if the model's observation shape is not ``observe``'s for ``env``.
    """

    name = "rl"
    information: ClassVar[Information] = "known-map"
    """As :class:`~hvff_gym.policies.learned.StudentPolicy`: the most its layout may read."""
    planner: ClassVar[Planner] = "global"

    def __init__(self, model: Any, observe: StudentObservation, env: gym.Env) -> None:
        self.model = model
        self.observe = StudentObservation.from_dict(observe.to_dict())
        self.env = env
        self.observe.check_model(model, env.observation_space, "RLStudent")
        self.state: tuple[np.ndarray, ...] | None = None
        self._episode_start = np.ones((1,), dtype=bool)
        self._obs: np.ndarray | None = None

    @classmethod
    def load(cls, model_path: str | Path, env: gym.Env) -> RLStudent:
        """The ``model.zip`` at ``model_path`` with its ``observation.json`` and
        ``rl.json``."""
        return cls(load_rl_model(str(model_path)), StudentObservation.beside(model_path), env)

    @classmethod
    def from_env(cls, env: gym.Env) -> RLStudent:
        """``hvff-bench`` plugin constructor: the model named by ``$HVFF_RL_MODEL``."""
        path = os.environ.get(MODEL_ENV, "")
        if not path or not Path(path).is_file():
            raise FileNotFoundError(
                f"RLStudent: no model at {path!r}; set {MODEL_ENV} to a run's model.zip"
            )
        return cls.load(path, env)

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        """Start an episode: the env's current known map, a zero LSTM state."""
        self._obs = self.observe.reset(self.env, observation, info)
        self.state = None
        self._episode_start = np.ones((1,), dtype=bool)

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        """The deterministic action (the LSTM state carried to the next step)."""
        if self._obs is not None:
            obs, self._obs = self._obs, None
        else:
            obs = self.observe(observation, info)
        action, self.state = self.model.predict(
            obs.reshape(1, -1),
            state=self.state,
            episode_start=self._episode_start,
            deterministic=True,
        )
        self._episode_start = np.zeros((1,), dtype=bool)
        return np.asarray(action, dtype=np.float32).reshape(-1)


def rl_factory(model: Any, observe: StudentObservation) -> Callable[[gym.Env], Policy]:
    """A factory of :class:`RLStudent` for :func:`baselines.imitation.validation.evaluate`."""
    return student_factory(model, observe, RLStudent)


def validate_rl(
    model: Any,
    observe: StudentObservation,
    sets: Sequence[tuple[str, float]],
    episodes: int,
) -> list[Evaluation]:
    """``model`` on each validation set: set i is ``reset(seed=VALIDATION_FIRST_SEED + 1000 *
    i + k)``, k < ``episodes`` (:func:`~baselines.imitation.validation.validate_student` with
    :class:`RLStudent`)."""
    return validate_student(model, observe, sets, episodes, RLStudent)


# ------------------------------------------------------------------------------ training


def run_rl(config: RLConfig, command: str = "") -> dict[str, Any]:
    """Train ``config.algo`` from scratch; writes ``progress.csv``, ``run.json``,
    ``checkpoints/step_<n>.zip`` and ``model.zip`` (+ ``observation.json``, ``rl.json``)."""
    from stable_baselines3.common.callbacks import BaseCallback

    t0 = time.perf_counter()
    out = Path(config.out_dir)
    (out / "checkpoints").mkdir(parents=True, exist_ok=True)
    observe = StudentObservation.from_dict(config.observation)
    observe.save(out)
    (out / RL_FILE).write_text(json.dumps({"algo": config.algo}) + "\n")
    venv = training_venv(observe, config.sets, config.n_envs, config.seed)
    model = new_model(config, venv)
    log = ProgressLog(
        out,
        "hvff-imitation-rl/1",
        command,
        asdict(config),
        {
            "validation_first": VALIDATION_FIRST_SEED,
            "validation": "VALIDATION_FIRST_SEED + 1000 * set + episode",
            "training": "venv.seed(seed): env k is reset(seed=seed + k) once, then unseeded",
        },
        t0,
    )

    def validate(steps: int) -> None:
        ckpt = save_model(model, out / "checkpoints" / f"step_{steps}.zip", config.algo, observe)
        vals = validate_rl(model, observe, config.validation_sets, config.validation_episodes)
        log.add(steps, ckpt, vals, timesteps_run=steps)

    class _Every(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.next = config.eval_every_steps
            self.stopped = False

        def _on_step(self) -> bool:
            log.count_episodes(self.locals.get("infos", []))
            if self.num_timesteps >= self.next:
                self.next += config.eval_every_steps
                validate(self.num_timesteps)
            if time.perf_counter() - t0 > config.max_wall_time_s:
                self.stopped = True
                return False
            return True

    callback = _Every()  # no validation at step 0: an untrained policy's timeouts cost minutes
    model.learn(config.timesteps, callback=callback, reset_num_timesteps=True)
    steps = int(model.num_timesteps)
    if log.rows[-1]["timesteps"] < steps:
        validate(steps)
    venv.close()
    record = log.record
    record["stopped_by_wall_time"] = callback.stopped
    record["training_wall_time_s"] = log.wall_time_s()
    if config.final_validation_episodes > 0:
        # This run's own model.zip (the selected checkpoint), written above: trusted.
        selected = load_rl_model.__wrapped__(str(out / "model.zip"), trusted=True)
        vals = validate_rl(
            selected, observe, config.validation_sets, config.final_validation_episodes
        )
        n = sum(v.episodes for v in vals)
        record["final_validation"] = {
            "timesteps": log.best[2] if log.best is not None else 0,
            "episodes": n,
            "successes": sum(v.successes for v in vals),
            "collisions": sum(v.collisions for v in vals),
            "timeouts": sum(v.timeouts for v in vals),
            "by_set": {f"{v.family}:{v.difficulty}": asdict(v) for v in vals},
        }
    record["wall_time_s"] = log.wall_time_s()
    log.save()
    return record
