"""Behaviour cloning and DAgger of the oracle, over an SB3 PPO model.

DAgger (Ross, Gordon and Bagnell 2011): round 0 lets the oracle drive and clones it
(behaviour cloning); round i >= 1 lets the mixture ``beta_i * oracle + (1 - beta_i) *
student`` drive (per step), labels every visited state with the oracle's action
(:class:`~baselines.imitation.expert.OracleLabeller`), adds them to the dataset and fits the
student to the whole aggregate. ``beta`` decays geometrically and is 0 once below 0.05.

The fit minimises the squared error between the Gaussian policy's mean and the oracle's
action (in ``[-1, 1]^2``, as the oracle's wheel commands always are); afterwards the
state-independent ``log_std`` is set to the log of the residual's RMS, per wheel (clipped
to ``[LOG_STD_MIN, LOG_STD_MAX]``), so that the saved model is a sensible starting point
for PPO.

Seeds (``reset(seed=...)`` of ``HVFF-Random-v0``, each drawing its own workspace):
training episodes ``>= TRAIN_SEED_BASE``, validation (model selection)
``VALIDATION_FIRST_SEED + k``, test ``TEST_FIRST_SEED + k``; the test split is never used
for training or selection.
"""

from __future__ import annotations

import csv
import json
import math
import platform
import shutil
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import hvff_gym  # noqa: F401 - registers the ids
from baselines.imitation.expert import DEFAULT_REPLAN_DISTANCE_M, EXPERTS, OracleLabeller
from baselines.imitation.partial import UnknownFractions, set_unknown_fraction
from baselines.imitation.student import StudentObservation, StudentPolicy, deterministic_action
from hvff_gym.planning import shortest_feasible_length_m
from hvff_gym.policies.base import Info, Policy
from hvff_gym.policies.rollout import rollout

TRAIN_SEED_BASE = 1_000_000
"""Training episode seeds are ``TRAIN_SEED_BASE * (1 + seed) + 10_000 * round + episode``."""

VALIDATION_FIRST_SEED = 500_000
"""Validation episode k (model selection) is ``reset(seed=VALIDATION_FIRST_SEED + k)``."""

TEST_FIRST_SEED = 900_000
"""Test episode k is ``reset(seed=TEST_FIRST_SEED + k)``; never trained on nor selected by."""

LOG_STD_MIN = -2.5
"""Least ``log_std`` set after a fit (std 0.08)."""

LOG_STD_MAX = -0.5
"""Largest ``log_std`` set after a fit (std 0.61, the PPO generalist's initial value)."""

PPO_ENTRY = "HVFF-Random-v0"
"""The ``baselines/hyperparams/ppo.yml`` entry whose network and PPO settings the student
uses, so that it fine-tunes exactly as the PPO generalist trains."""


FAMILIES = ("procedural", "staggered")
"""Map families: ``HVFF-Random-v0``'s workspaces, and those crossed by staggered walls with
gaps (:class:`baselines.imitation.maps.StaggeredNavigationEnv`)."""

STAGGERED_OBSTACLES = (2, 6)
"""``ProceduralParams.obstacle_count`` of the base workspaces of the staggered family (the
walls take much of the field)."""


def make_env(difficulty: float = 0.5, family: str = "procedural") -> gym.Env:
    """``HVFF-Random-v0`` at ``difficulty`` with the geodesic progress reward (as PPO trains),
    or (``family="staggered"``) the same crossed by staggered walls."""
    reward = {"progress_metric": "geodesic"}
    if family == "procedural":
        return gym.make("HVFF-Random-v0", procedural={"difficulty": difficulty}, reward=reward)
    if family == "staggered":
        from baselines.imitation.maps import StaggeredNavigationEnv

        return StaggeredNavigationEnv(
            procedural={"difficulty": difficulty, "obstacle_count": STAGGERED_OBSTACLES},
            reward=reward,
        )
    raise ValueError(f"make_env: unknown family {family!r}; valid: {FAMILIES}")


def train_seed(seed: int, round_index: int, episode: int) -> int:
    """The ``reset`` seed of a training episode (disjoint from validation and test)."""
    if not (0 <= round_index < 100 and 0 <= episode < 10_000 and seed >= 0):
        raise ValueError(
            f"train_seed: need seed >= 0, round in [0, 100), episode in "
            f"[0, 10000), got {seed}, {round_index}, {episode}"
        )
    return TRAIN_SEED_BASE * (1 + seed) + 10_000 * round_index + episode


# ------------------------------------------------------------------------------ model


def new_student(
    observe: StudentObservation, seed: int = 0, net_arch: Sequence[int] | None = None
) -> Any:
    """A fresh SB3 ``PPO`` model whose observation space is ``observe``'s.

    Network and PPO settings come from ``ppo.yml``'s :data:`PPO_ENTRY` entry; ``net_arch``
    replaces the hidden layers (e.g. ``[16]`` for tests). The model's env is a one-env
    ``DummyVecEnv`` (with ``VecFrameStack`` when stacking) of the student's observation.
    """
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack

    from baselines.hyperparams import parse_kwargs_string, schedule
    from baselines.train import load_hyperparams

    params = load_hyperparams(PPO_ENTRY)
    policy_kwargs = parse_kwargs_string(params.get("policy_kwargs"), "policy_kwargs")
    if net_arch is not None:
        policy_kwargs["net_arch"] = {"pi": list(net_arch), "vf": list(net_arch)}
    venv: Any = DummyVecEnv([lambda: observe.wrap(make_env())])
    if observe.frame_stack > 1:
        venv = VecFrameStack(venv, observe.frame_stack)
    ppo_keys = (
        "n_steps",
        "batch_size",
        "n_epochs",
        "gamma",
        "gae_lambda",
        "ent_coef",
        "vf_coef",
        "max_grad_norm",
    )
    kwargs = {k: params[k] for k in ppo_keys if k in params}
    for k in ("learning_rate", "clip_range"):
        if k in params:
            kwargs[k] = schedule(params[k], k)
    return PPO(
        params.get("policy", "MlpPolicy"),
        venv,
        policy_kwargs=policy_kwargs,
        seed=seed,
        device="cpu",
        verbose=0,
        **kwargs,
    )


def policy_mean(model: Any, observations: Any) -> Any:
    """The Gaussian policy's mean action for a batch (a torch tensor, with gradients)."""
    policy = model.policy
    features = policy.extract_features(observations, policy.pi_features_extractor)
    return policy.action_net(policy.mlp_extractor.forward_actor(features))


def imitation_loss(
    model: Any, observations: np.ndarray, actions: np.ndarray, batch_size: int = 4096
) -> float:
    """Mean squared error of the policy's mean against ``actions`` (no gradients)."""
    import torch

    if len(observations) == 0:
        return math.nan
    total = 0.0
    with torch.no_grad():
        for i in range(0, len(observations), batch_size):
            obs = torch.as_tensor(observations[i : i + batch_size])
            act = torch.as_tensor(actions[i : i + batch_size])
            total += float(((policy_mean(model, obs) - act) ** 2).sum())
    return total / (len(observations) * actions.shape[1])


def bc_fit(
    model: Any,
    observations: np.ndarray,
    actions: np.ndarray,
    *,
    epochs: int,
    batch_size: int = 256,
    learning_rate: float = 1e-3,
    seed: int = 0,
) -> list[float]:
    """Fit the policy's mean to ``actions`` (MSE, Adam), then set ``log_std``.

    Only the actor (features, policy MLP, action head) is trained; the value head is left
    as it is. Returns the mean training loss of each epoch.
    """
    import torch

    if len(observations) != len(actions) or len(observations) == 0:
        raise ValueError(
            f"bc_fit: need as many observations as actions (> 0), got "
            f"{len(observations)} and {len(actions)}"
        )
    policy = model.policy
    params = (
        list(policy.pi_features_extractor.parameters())
        + list(policy.mlp_extractor.policy_net.parameters())
        + list(policy.action_net.parameters())
    )
    optimizer = torch.optim.Adam(params, lr=learning_rate)
    obs_t = torch.as_tensor(observations, dtype=torch.float32)
    act_t = torch.as_tensor(actions, dtype=torch.float32)
    rng = np.random.default_rng(seed)
    losses = []
    policy.set_training_mode(True)
    for _ in range(epochs):
        order = torch.as_tensor(rng.permutation(len(obs_t)))
        total, batches = 0.0, 0
        for i in range(0, len(order), batch_size):
            idx = order[i : i + batch_size]
            loss = ((policy_mean(model, obs_t[idx]) - act_t[idx]) ** 2).mean()
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += loss.item()
            batches += 1
        losses.append(total / batches)
    policy.set_training_mode(False)
    with torch.no_grad():
        residual = policy_mean(model, obs_t[:100_000]) - act_t[:100_000]
        rms = residual.pow(2).mean(0).sqrt().clamp_min(1e-6)
        policy.log_std.copy_(rms.log().clamp(LOG_STD_MIN, LOG_STD_MAX))
    return losses


# ------------------------------------------------------------------------------ data


@dataclass
class Batch:
    """Labelled states from some episodes.

    Attributes:
        observations: The student's observations ``(n, D)``.
        actions: The oracle's action in each ``(n, 2)``.
        student_steps: How many of the ``n`` steps the student drove.
        episodes: Episodes run.
        successes: Episodes that reached the goal without contact.
        collisions: Episodes ended by a contact.
        replans: Oracle re-plans (the driver left the oracle's plan).
    """

    observations: np.ndarray
    actions: np.ndarray
    student_steps: int
    episodes: int
    successes: int
    collisions: int
    replans: int

    @property
    def steps(self) -> int:
        """Labelled steps."""
        return len(self.actions)


def collect(
    env: gym.Env,
    observe: StudentObservation,
    seeds: Sequence[int],
    *,
    model: Any = None,
    beta: float = 1.0,
    max_steps: int = 1500,
    rng: np.random.Generator | None = None,
    replan_distance_m: float = DEFAULT_REPLAN_DISTANCE_M,
    turned_start_share: float = 0.0,
    unknown_fractions: Sequence[float] | None = None,
    expert: type[OracleLabeller] = OracleLabeller,
) -> Batch:
    """Run one episode per seed, the expert (the oracle by default) labelling every state.

    At each step the expert drives with probability ``beta``, else the student (its
    deterministic action); without a ``model`` the expert always drives. An episode ends at
    the env's end or after ``max_steps`` steps. A share ``turned_start_share`` of the
    episodes starts at the seed's start position with a uniformly drawn heading
    (procedural starts face roughly the goal; the Table 2 starts often do not). With
    ``unknown_fractions`` (one per seed), episode ``i``'s map has that share of its
    obstacles unknown (:func:`~baselines.imitation.partial.set_unknown_fraction`); else the
    env's own setting holds.
    """
    if not 0.0 <= beta <= 1.0:
        raise ValueError(f"collect: beta must be in [0, 1], got {beta!r}")
    if model is None and beta < 1.0:
        raise ValueError("collect: beta < 1 needs a student model")
    if unknown_fractions is not None and len(unknown_fractions) != len(seeds):
        raise ValueError(
            f"collect: need one unknown fraction per seed, got {len(unknown_fractions)} "
            f"for {len(seeds)} seeds"
        )
    rng = rng if rng is not None else np.random.default_rng(0)
    labeller = expert(env, replan_distance_m)
    observations: list[np.ndarray] = []
    actions: list[np.ndarray] = []
    student_steps = successes = collisions = 0
    for i, seed in enumerate(seeds):
        if unknown_fractions is not None:
            set_unknown_fraction(env, unknown_fractions[i])
        obs, info = env.reset(seed=int(seed))
        if turned_start_share > 0 and rng.random() < turned_start_share:
            x, y, _ = info["pose"]
            heading_deg = float(rng.uniform(-180.0, 180.0))
            obs, info = env.reset(seed=int(seed), options={"start": (x, y, heading_deg)})
        labeller.reset(obs, info)
        s = observe.reset(env, obs, info)
        for _ in range(max_steps):
            label = labeller.act(obs, info)
            observations.append(s)
            actions.append(label)
            if beta >= 1.0 or rng.random() < beta:
                action = label
            else:
                action = deterministic_action(model, s)
                student_steps += 1
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
            s = observe(obs, info)
        successes += bool(info["is_success"]) and info["collisions"] == 0
        collisions += bool(info["collision"])
    dim = observe.space(env.observation_space).shape[0]
    return Batch(
        np.asarray(observations, dtype=np.float32).reshape(-1, dim),
        np.asarray(actions, dtype=np.float32).reshape(-1, 2),
        student_steps,
        len(seeds),
        successes,
        collisions,
        labeller.replans,
    )


# ------------------------------------------------------------------------------ evaluation


@dataclass(frozen=True)
class Evaluation:
    """Outcomes on a procedural split.

    Attributes:
        episodes: Episodes run.
        successes: Goal reached without contact.
        collisions: Ended by a contact.
        timeouts: Truncated.
        path_efficiency: Mean over successes of (oracle's shortest feasible length at
            0.25 m margin - goal radius) / path length, as ``hvff-bench`` measures it; nan
            without successes.
        steps: Env steps run.
        first_seed: Seed of episode 0.
        difficulty: ``ProceduralParams.difficulty``.
        family: The map family (:data:`FAMILIES`).
    """

    episodes: int
    successes: int
    collisions: int
    timeouts: int
    path_efficiency: float
    steps: int
    first_seed: int
    difficulty: float
    family: str = "procedural"

    @property
    def success_rate(self) -> float:
        """``successes / episodes``."""
        return self.successes / self.episodes

    @property
    def collision_rate(self) -> float:
        """``collisions / episodes``."""
        return self.collisions / self.episodes


class _PerEpisode:
    """A policy rebuilt from the env at every reset (a scripted policy's map changes with
    each procedural workspace)."""

    def __init__(self, env: gym.Env, factory: Callable[[gym.Env], Policy]) -> None:
        self.env = env
        self.factory = factory
        self.policy: Policy | None = None

    def reset(self, observation: np.ndarray, info: Info, *, seed: int | None = None) -> None:
        self.policy = self.factory(self.env)
        self.policy.reset(observation, info, seed=seed)

    def act(self, observation: np.ndarray, info: Info) -> np.ndarray:
        assert self.policy is not None
        return self.policy.act(observation, info)


def evaluate(
    factory: Callable[[gym.Env], Policy],
    episodes: int,
    first_seed: int,
    difficulty: float = 0.5,
    family: str = "procedural",
    unknown: UnknownFractions | None = None,
) -> Evaluation:
    """Run ``factory(env)``'s policy on ``reset(seed=first_seed + k)``, k < ``episodes``.

    With ``unknown``, episode ``k``'s map has ``unknown.for_episode(first_seed + k)`` of its
    obstacles unknown (the same maps for every run of the same settings).
    """
    if episodes < 1:
        raise ValueError(f"evaluate: episodes must be >= 1, got {episodes}")
    env = make_env(difficulty, family)
    policy = _PerEpisode(env, factory)
    ok = hit = late = steps = 0
    effs: list[float] = []
    try:
        for k in range(episodes):
            if unknown is not None:
                set_unknown_fraction(env, unknown.for_episode(first_seed + k))
            run = rollout(env, policy, seed=first_seed + k)
            steps += len(run.actions)
            hit += run.collided
            late += run.truncated and not run.collided
            if run.success:
                ok += 1
                x0, y0 = float(run.poses[0, 0]), float(run.poses[0, 1])
                inner: Any = env.unwrapped
                try:
                    ws = inner.workspace
                    ref = shortest_feasible_length_m(ws.scene(), (x0, y0), (ws.goal.x, ws.goal.y))
                    effs.append((ref - inner.goal_radius_m) / run.info["path_length_m"])
                except ValueError:
                    pass
    finally:
        env.close()
    eff = float(np.mean(effs)) if effs else math.nan
    return Evaluation(episodes, ok, hit, late, eff, steps, first_seed, difficulty, family)


StudentMaker = Callable[[Any, StudentObservation, gym.Env], Policy]
"""How a model becomes a policy in an env: ``StudentPolicy``, ``recurrent.RLStudent``."""


def student_factory(
    model: Any, observe: StudentObservation, policy: StudentMaker = StudentPolicy
) -> Callable[[gym.Env], Policy]:
    """A factory of ``policy(model, observe, env)`` for :func:`evaluate`, built once per env
    (:class:`StudentPolicy` by default)."""
    cache: dict[int, Policy] = {}

    def make(env: gym.Env) -> Policy:
        if id(env) not in cache:
            cache[id(env)] = policy(model, observe, env)
        return cache[id(env)]

    return make


def validate_student(
    model: Any,
    observe: StudentObservation,
    sets: Sequence[tuple[str, float]],
    episodes: int,
    policy: StudentMaker = StudentPolicy,
    unknown: UnknownFractions | None = None,
) -> list[Evaluation]:
    """The student ``model`` (as ``policy``, :class:`StudentPolicy` by default) on each
    validation set ``(family, difficulty)``: set i is ``reset(seed=VALIDATION_FIRST_SEED +
    1000 * i + k)``, k < ``episodes``, with ``unknown``'s fractions if given
    (:func:`evaluate`)."""
    return [
        evaluate(
            student_factory(model, observe, policy),
            episodes,
            VALIDATION_FIRST_SEED + 1000 * i,
            d,
            family,
            unknown,
        )
        for i, (family, d) in enumerate(sets)
    ]


# ------------------------------------------------------------------------------ the loop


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


def _write_run(out: Path, record: dict[str, Any]) -> None:
    """``run.json``: the run's record as it stands (written whole, then renamed, so that a
    kill mid-write leaves the previous one)."""
    tmp = out / "run.json.tmp"
    tmp.write_text(json.dumps(record, indent=2, default=float) + "\n")
    tmp.replace(out / "run.json")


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
    beside it, and ``checkpoints/data_round_<i>.npz`` (each round's labelled states).
    Returns the ``run.json`` content.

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
    rows: list[dict[str, Any]] = []
    env_steps = 0
    unknown_drawn: list[float] = []
    best: tuple[float, float, int] | None = None
    record: dict[str, Any] = {
        "format": "hvff-imitation-run/1",
        "command": command,
        "config": asdict(config),
        "seeds": {
            "train": (
                f"{TRAIN_SEED_BASE} * (1 + seed) + 10000 * 99 + set * {per_set}"
                f" + episode % {per_set}"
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
        },
        "machine": {
            "python": sys.version.split()[0],
            "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(),
        },
        "rows": rows,
    }
    csv_path = out / "progress.csv"
    with csv_path.open("w", newline="") as f:
        csv.writer(f).writerow(PROGRESS_FIELDS)
    start_round = 0
    if prior is not None:  # resume after the last finished round, as if never stopped
        start_round = len(prior["rows"])
        record = {**prior, "config": record["config"], "rows": rows}
        record.setdefault("commands", [prior["command"]]).append(command)
        record.pop("stopped", None)
        rows.extend(prior["rows"])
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
            key = (float(rows[r]["val_success_rate"]), -float(rows[r]["val_collision_rate"]), r)
            best = key if best is None or key > best else best
        model.set_parameters(str(out / "checkpoints" / f"round_{start_round - 1}.zip"))
        assert best is not None
        shutil.copyfile(out / "checkpoints" / f"round_{best[2]}.zip", out / "model.zip")
        with csv_path.open("a", newline="") as f:
            csv.writer(f).writerows([row[k] for k in PROGRESS_FIELDS] for row in rows)
        t_start -= float(prior.get("wall_time_s", 0.0))
        print(f"resuming {out} after round {start_round - 1}", flush=True)
    for r in range(start_round, config.rounds + 1):
        if r > 0 and time.perf_counter() - t_start > config.max_wall_time_s:
            record["stopped"] = f"wall time limit before round {r}"
            _write_run(out, record)  # the last round's record does not say it stopped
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
        n_val = sum(v.episodes for v in vals)
        effs = [v.path_efficiency * v.successes for v in vals if v.successes]
        row: dict[str, Any] = {
            "round": r,
            "beta": beta,
            "episodes": sum(b.episodes for b in batches),
            "labelled_steps": len(new_act),
            "student_steps": sum(b.student_steps for b in batches),
            "dataset_size": len(all_act),
            "env_steps_total": env_steps,
            "replans": sum(b.replans for b in batches),
            "on_policy_loss": on_policy,
            "train_loss": losses[-1],
            "val_success_rate": sum(v.successes for v in vals) / n_val,
            "val_collision_rate": sum(v.collisions for v in vals) / n_val,
            "val_timeout_rate": sum(v.timeouts for v in vals) / n_val,
            "val_path_efficiency": (
                sum(effs) / sum(v.successes for v in vals) if effs else math.nan
            ),
            "val_steps": sum(v.steps for v in vals),
            "log_std": [round(float(x), 3) for x in model.policy.log_std.detach()],
            "wall_time_s": round(time.perf_counter() - t_start, 1),
        }
        row["val_by_difficulty"] = {
            (
                str(v.difficulty) if v.family == "procedural" else f"{v.family}:{v.difficulty}"
            ): asdict(v)
            for v in vals
        }
        rows.append(row)
        with csv_path.open("a", newline="") as f:
            csv.writer(f).writerow([row[k] for k in PROGRESS_FIELDS])
        key = (float(row["val_success_rate"]), -float(row["val_collision_rate"]), r)
        if best is None or key > best:
            best = key
            shutil.copyfile(ckpt, out / "model.zip")
        record["best_round"] = best[2]
        record["wall_time_s"] = round(time.perf_counter() - t_start, 1)
        record["env_steps"] = env_steps
        if unknown is not None:
            drawn = np.asarray(unknown_drawn)
            record["unknown_drawn"] = {
                "episodes": len(drawn),
                "fully_known": int((drawn == 0).sum()),
                "mean": round(float(drawn.mean()), 4),
            }
        record["resume_state"] = {
            "rng": rng.bit_generator.state,
            "unknown_rng": unknown_rng.bit_generator.state,
            "episodes_run": list(episodes_run),
        }
        _write_run(out, record)
        print(
            f"round {r}: beta {beta:.3f}, dataset {len(all_act)}, on-policy loss "
            f"{on_policy:.4f}, train loss {losses[-1]:.4f}, val success "
            f"{row['val_success_rate']:.2f} (collisions {row['val_collision_rate']:.2f}), "
            f"{row['wall_time_s']:.0f} s",
            flush=True,
        )
    for env in envs:
        env.close()
    return record
