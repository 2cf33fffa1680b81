"""Train a Stable-Baselines3 agent on an hvff_gym env with rl-zoo3 style hyperparameters.

```sh
python -m baselines.train --algo ppo --env HVFF-SPSet08-v0 [--n-timesteps N] [--seed S] \\
    [--vec-env dummy|subproc|batched] [--log-dir runs/] [--conf baselines/hyperparams/ppo.yml] \\
    [--hyperparams n_envs:2 'policy_kwargs:"dict(net_arch=[16])"']
```

Writes to ``<log-dir>/<algo>/<env-id>_<seed>/``: ``model.zip``, ``vecnormalize.pkl`` (when
``normalize``), ``hyperparams.json`` (the settings used), ``train_result.json`` (timesteps,
the wall time of ``learn``, the machine, torch threads and load average, the hyperparameter
file and the evaluation and early-stop settings, for ``baselines.ship``'s model card),
``monitor.csv`` (training episodes, with ``is_success``), ``evaluations.npz`` and
``best_model.zip`` (``EvalCallback``, which also logs ``eval/success_rate`` from
``info["is_success"]``), ``checkpoints/``, ``progress.csv`` and TensorBoard event files when
tensorboard is installed.

``--resume`` continues the run in its folder from its latest checkpoint
(``checkpoints/model_<N>_steps.zip``, with ``model_vecnormalize_<N>_steps.pkl``): the model
and its optimizer, the normalisation statistics, the ``N`` timesteps done (the learning-rate
schedule goes on from there) and the evaluations up to ``N`` (``evaluations.npz``, the best
model's reward, the early-stop streak). ``CheckpointCallback`` saves during a rollout (at
its last step at the latest), before the update on it: that rollout is collected anew.
Episodes under way start again, the training envs seeded ``seed + RESUME_SEED_OFFSET + N``
(so a resumed run is not bitwise the uninterrupted one); the earlier attempts'
``monitor.csv`` and ``progress.csv`` are kept as ``monitor-<k>.csv`` and
``progress-<k>.csv``, and ``train_result.json``'s ``wall_time_s`` is the last attempt's.
Every setting but ``n_timesteps`` must be the run's (``hyperparams.json``); a run without a
checkpoint starts afresh, a finished one
(``train_result.json``) is left as it is.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import re
import sys
import time
import zipfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from baselines.hyperparams import (
    SPECIAL_KEYS,
    HyperparamsError,
    load_file,
    parse_env_wrappers,
    parse_kwargs_string,
    schedule,
)

if TYPE_CHECKING:
    from baselines.callbacks import StopOnSuccessRate

DEFAULT_CONF_DIR = Path(__file__).resolve().parent / "hyperparams"
"""Where ``<algo>.yml`` is looked up when ``conf`` is not given."""

ALGOS = ("ppo",)
"""Algorithms this script trains (the hyperparameter file is ``<algo>.yml``)."""

EVAL_SEED_OFFSET = 10_000
"""The evaluation env is seeded ``seed + EVAL_SEED_OFFSET``: episodes unseen in training."""

RESUME_SEED_OFFSET = 1_000_000
"""A resumed run's training envs are seeded ``seed + RESUME_SEED_OFFSET + N`` (``N`` steps
done), not replaying the first attempt's episodes."""

VecKind = Literal["dummy", "subproc", "batched"]


@dataclass(frozen=True)
class TrainResult:
    """What :func:`train` produced.

    Attributes:
        run_dir: The run's folder.
        model_path: The final model (``model.zip``).
        vecnormalize_path: The ``VecNormalize`` statistics, or None without ``normalize``.
        timesteps: Environment steps trained.
        seconds: Wall time of ``learn`` [s].
    """

    run_dir: Path
    model_path: Path
    vecnormalize_path: Path | None
    timesteps: int
    seconds: float

    @property
    def timesteps_per_s(self) -> float:
        """Training throughput, evaluation and checkpoints included [steps/s]."""
        return self.timesteps / self.seconds if self.seconds > 0 else float("nan")


def machine() -> str:
    """A one-line description of this machine: cores, CPU model, Python, torch, OS."""
    import torch

    model = platform.processor() or platform.machine()
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.exists():
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("model name"):
                model = line.partition(":")[2].strip()
                break
    return (
        f"{os.cpu_count()} cores ({model}), Python {platform.python_version()}, "
        f"torch {torch.__version__}, {platform.system()}"
    )


def load_hyperparams(
    env_id: str,
    conf: str | Path | None = None,
    algo: str = "ppo",
    overrides: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The settings for ``env_id`` from ``conf`` (default ``hyperparams/<algo>.yml``).

    ``overrides`` replace single keys (as ``--hyperparams key:value``).

    Raises:
        HyperparamsError: if the file has no entry for ``env_id`` (listing those it has).
    """
    path = Path(conf) if conf is not None else DEFAULT_CONF_DIR / f"{algo}.yml"
    table = load_file(path)
    if env_id not in table:
        raise HyperparamsError(
            f"{path}: no entry for {env_id!r}; entries: {sorted(table)}. "
            f"Add one, or pass --conf another file"
        )
    params = dict(table[env_id])
    params.update(overrides or {})
    return params


def _make_env_fn(
    env_id: str, env_kwargs: Mapping[str, Any], env_wrapper: Any = None
) -> Callable[[], Any]:
    """A picklable env factory (SubprocVecEnv sends it to its workers)."""
    parse_env_wrappers(env_wrapper)  # fail here, in the parent, on a bad entry
    return _EnvFactory(env_id, dict(env_kwargs), env_wrapper)


class _EnvFactory:
    def __init__(self, env_id: str, env_kwargs: dict[str, Any], env_wrapper: Any) -> None:
        self.env_id = env_id
        self.env_kwargs = env_kwargs
        self.env_wrapper = env_wrapper

    def __call__(self) -> Any:
        import gymnasium as gym

        import hvff_gym  # noqa: F401 - registers the ids in a fresh worker process

        env = gym.make(self.env_id, **self.env_kwargs)
        for cls, kwargs in parse_env_wrappers(self.env_wrapper):
            env = cls(env, **kwargs)
        return env


def make_vec_env(
    env_id: str,
    n_envs: int,
    seed: int,
    env_kwargs: Mapping[str, Any] | None,
    vec: VecKind = "dummy",
    monitor_path: Path | None = None,
    env_wrapper: Any = None,
) -> Any:
    """``n_envs`` copies of ``env_id`` in a ``VecMonitor`` (logging ``is_success``), seeded.

    Env ``i`` is seeded ``seed + i`` at its first reset. ``env_wrapper`` (rl-zoo3's format,
    see :func:`baselines.hyperparams.parse_env_wrappers`) wraps each env.
    """
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    if vec not in ("dummy", "subproc", "batched"):
        raise ValueError(f"vec must be 'dummy', 'subproc' or 'batched', got {vec!r}")
    if not (isinstance(n_envs, int) and n_envs >= 1):
        raise HyperparamsError(f"n_envs must be an int >= 1, got {n_envs!r}")
    venv: Any
    if vec == "batched":
        from baselines.vec_env import BatchedVecEnv

        if env_wrapper:
            raise HyperparamsError(
                f"vec 'batched' steps {env_id} as one batch and cannot apply the per-env "
                f"env_wrapper {env_wrapper!r}; use --vec-env dummy, or drop env_wrapper"
            )
        venv = BatchedVecEnv(env_id, n_envs, env_kwargs)
    else:
        fns = [_make_env_fn(env_id, env_kwargs or {}, env_wrapper) for _ in range(n_envs)]
        venv = DummyVecEnv(fns) if vec == "dummy" else SubprocVecEnv(fns)
    venv.seed(seed)
    return VecMonitor(
        venv, str(monitor_path) if monitor_path else None, info_keywords=("is_success",)
    )


def _algo_kwargs(params: Mapping[str, Any], algo_cls: type) -> dict[str, Any]:
    import inspect

    valid = set(inspect.signature(algo_cls).parameters) - {
        "policy",
        "env",
        "policy_kwargs",
        "seed",
        "verbose",
        "tensorboard_log",
        "_init_setup_model",
    }
    kwargs = {k: v for k, v in params.items() if k not in SPECIAL_KEYS}
    unknown = sorted(set(kwargs) - valid)
    if unknown:
        raise HyperparamsError(
            f"unknown hyperparameter(s) {unknown} for {algo_cls.__name__}; "
            f"valid: {sorted(valid | set(SPECIAL_KEYS))}"
        )
    for key in ("learning_rate", "clip_range"):
        if key in kwargs:
            kwargs[key] = schedule(kwargs[key], key)
    return kwargs


def _normalize_kwargs(value: Any) -> dict[str, Any] | None:
    if value is False or value is None:
        return None
    if value is True:
        return {}
    return parse_kwargs_string(value, "normalize")


def train(
    env_id: str,
    *,
    algo: str = "ppo",
    n_timesteps: int | None = None,
    seed: int = 0,
    vec: VecKind = "dummy",
    log_dir: str | Path = "runs",
    conf: str | Path | None = None,
    overrides: Mapping[str, Any] | None = None,
    eval_freq: int = 50_000,
    n_eval_episodes: int = 10,
    save_freq: int = 250_000,
    progress_bar: bool = True,
    verbose: int = 1,
    device: str = "cpu",
    stop_success_rate: float | None = None,
    stop_after_evals: int = 2,
    torch_threads: int | None = None,
    resume: bool = False,
) -> TrainResult:
    """Train ``algo`` on ``env_id`` with the settings from ``conf``; see the module docstring.

    Args:
        env_id: A registered id, e.g. ``"HVFF-SPSet08-v0"``.
        algo: ``"ppo"``.
        n_timesteps: Steps to train (default: the file's ``n_timesteps``).
        seed: Seeds torch, numpy, the algorithm and the envs (env i: ``seed + i``).
        vec: ``"dummy"`` (one process), ``"subproc"`` (one process per env) or
            ``"batched"`` (one process, the envs stepped as one batch:
            :class:`baselines.vec_env.BatchedVecEnv`; refuses an ``env_wrapper``).
        log_dir: Parent folder; the run goes to ``<log_dir>/<algo>/<env_id>_<seed>``.
        conf: Hyperparameter file (default ``baselines/hyperparams/<algo>.yml``).
        overrides: Replace single hyperparameters.
        eval_freq: Evaluate every this many env steps (all envs together); 0 disables.
        n_eval_episodes: Episodes per evaluation.
        save_freq: Checkpoint every this many env steps; 0 disables.
        progress_bar: Show SB3's tqdm + rich progress bar.
        verbose: 0 silent, 1 SB3's training log on stdout.
        device: Torch device; MLP policies run fastest on the CPU.
        stop_success_rate: Stop early once ``stop_after_evals`` evaluations in a row reach
            this success rate (needs ``eval_freq`` > 0); None trains ``n_timesteps``.
        stop_after_evals: See ``stop_success_rate``.
        torch_threads: ``torch.set_num_threads`` (1 lets two runs share two cores).
        resume: Continue the run in its folder from its latest checkpoint (see the module
            docstring; :func:`latest_checkpoint`).

    Raises:
        HyperparamsError: for a missing entry or an invalid hyperparameter, or (``resume``)
            a setting other than ``n_timesteps`` that differs from the run's.
    """
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import (
        BaseCallback,
        CheckpointCallback,
        EvalCallback,
    )
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    from baselines.callbacks import StopOnSuccessRate

    if stop_success_rate is not None and not (0.0 < stop_success_rate <= 1.0 and eval_freq > 0):
        raise ValueError(
            f"stop_success_rate must be in (0, 1] with eval_freq > 0, got "
            f"{stop_success_rate!r} (eval_freq {eval_freq})"
        )
    if torch_threads is not None:
        import torch

        torch.set_num_threads(int(torch_threads))
    params = load_hyperparams(env_id, conf, algo, overrides)
    total = int(n_timesteps if n_timesteps is not None else params.get("n_timesteps", 0))
    if total < 1:
        raise HyperparamsError(f"n_timesteps must be >= 1, got {total}; give --n-timesteps")
    n_envs = int(params.get("n_envs", 1))
    env_kwargs = params.get("env_kwargs") or {}
    if not isinstance(env_kwargs, Mapping):
        raise HyperparamsError(f"env_kwargs must be a mapping, got {env_kwargs!r}")
    policy_kwargs = parse_kwargs_string(params.get("policy_kwargs"))
    norm_kwargs = _normalize_kwargs(params.get("normalize", False))
    algo_kwargs = _algo_kwargs(params, PPO)

    run_dir = Path(log_dir) / algo / f"{env_id}_{seed}"
    run_dir.mkdir(parents=True, exist_ok=True)
    used = {
        **params,
        "n_timesteps": total,
        "seed": seed,
        "vec": vec,
        "algo": algo,
        "env_id": env_id,
    }
    checkpoint = _resume_point(run_dir, used) if resume else None
    if isinstance(checkpoint, TrainResult):  # finished already
        if verbose:
            print(f"{run_dir}: finished already (train_result.json); nothing to resume")
        return checkpoint
    done = 0 if checkpoint is None else checkpoint[0]
    (run_dir / "hyperparams.json").write_text(json.dumps(used, indent=2, default=repr))
    if checkpoint is not None:
        _keep_earlier_logs(run_dir)

    env_seed = seed if checkpoint is None else seed + RESUME_SEED_OFFSET + done
    set_random_seed(env_seed)
    # The wrappers (e.g. ExploringStarts) shape training only: evaluation starts where the
    # benchmark does.
    train_env = make_vec_env(
        env_id,
        n_envs,
        env_seed,
        env_kwargs,
        vec,
        run_dir / "monitor.csv",
        params.get("env_wrapper"),
    )
    eval_env = make_vec_env(env_id, 1, seed + EVAL_SEED_OFFSET, env_kwargs, "dummy")
    if norm_kwargs is not None and checkpoint is not None:
        stats = checkpoint[2]
        if stats is None:
            raise HyperparamsError(
                f"{checkpoint[1]}: no model_vecnormalize_{done}_steps.pkl beside it, and the "
                f"run normalises observations; resume from a checkpoint that has one, or "
                f"train into a new --log-dir"
            )
        train_env = VecNormalize.load(str(stats), train_env)
        train_env.training = True
    elif norm_kwargs is not None:
        train_env = VecNormalize(train_env, **norm_kwargs)
    if norm_kwargs is not None:
        # Evaluation uses the training statistics (EvalCallback copies them) and raw rewards.
        eval_env = VecNormalize(
            eval_env,
            training=False,
            norm_reward=False,
            **{k: v for k, v in norm_kwargs.items() if k not in ("training", "norm_reward")},
        )

    formats = ["stdout"] if verbose else []
    formats.append("csv")
    if importlib.util.find_spec("tensorboard") is not None:
        formats.append("tensorboard")
    elif verbose:
        print(
            "tensorboard is not installed: skipping TensorBoard logs "
            "(pip install tensorboard); progress.csv has the same scalars"
        )

    if checkpoint is None:
        model = PPO(
            params.get("policy", "MlpPolicy"),
            train_env,
            policy_kwargs=policy_kwargs,
            seed=seed,
            verbose=verbose,
            device=device,
            **algo_kwargs,
        )
    else:
        model = PPO.load(checkpoint[1], env=train_env, device=device)
        model.verbose = verbose
        if verbose:
            print(f"resuming {run_dir} from {checkpoint[1].name} ({done} steps done)")
    model.set_logger(configure(str(run_dir), formats))

    callbacks: list[BaseCallback] = []
    if save_freq > 0:
        callbacks.append(
            CheckpointCallback(
                max(save_freq // n_envs, 1),
                str(run_dir / "checkpoints"),
                name_prefix="model",
                save_vecnormalize=norm_kwargs is not None,
            )
        )
    if eval_freq > 0:
        stopper = (
            None
            if stop_success_rate is None
            else StopOnSuccessRate(stop_success_rate, stop_after_evals, verbose)
        )
        evaluator = EvalCallback(
            eval_env,
            n_eval_episodes=n_eval_episodes,
            eval_freq=max(eval_freq // n_envs, 1),
            log_path=str(run_dir),
            best_model_save_path=str(run_dir),
            deterministic=True,
            verbose=verbose,
            callback_after_eval=stopper,
        )
        if checkpoint is not None:
            restore_evaluations(evaluator, run_dir / "evaluations.npz", done, stopper)
        callbacks.append(evaluator)
    start = time.perf_counter()
    try:
        if total > done:  # (a run killed after its last checkpoint only needs saving)
            model.learn(
                total - done,
                callback=callbacks,
                progress_bar=progress_bar,
                reset_num_timesteps=checkpoint is None,
            )
        seconds = time.perf_counter() - start
        model_path = run_dir / "model.zip"
        model.save(model_path)
        norm_path: Path | None = None
        if norm_kwargs is not None:
            norm_path = run_dir / "vecnormalize.pkl"
            train_env.save(str(norm_path))
        (run_dir / "train_result.json").write_text(
            json.dumps(
                _run_record(
                    model,
                    seconds,
                    conf,
                    algo,
                    seed,
                    eval_freq,
                    n_eval_episodes,
                    stop_success_rate,
                    stop_after_evals,
                )
                | {"resumed_from_timesteps": None if checkpoint is None else done},
                indent=2,
            )
        )
    finally:
        train_env.close()
        eval_env.close()
    return TrainResult(run_dir, model_path, norm_path, int(model.num_timesteps), seconds)


_CHECKPOINT = re.compile(r"model_(\d+)_steps\.zip")


def latest_checkpoint(run_dir: str | Path) -> tuple[int, Path, Path | None] | None:
    """The latest checkpoint of a run: ``(timesteps, model.zip, vecnormalize.pkl or None)``,
    or None without one (``CheckpointCallback``'s ``checkpoints/model_<N>_steps.zip``).

    A checkpoint cut short (the trainer killed while SB3 wrote it: the zip has no central
    directory yet) is not one: the one before it is the latest."""
    folder = Path(run_dir) / "checkpoints"
    found = sorted(
        (int(m.group(1)), p)
        for p in (folder.iterdir() if folder.is_dir() else [])
        if (m := _CHECKPOINT.fullmatch(p.name)) and zipfile.is_zipfile(p)
    )
    if not found:
        return None
    steps, path = found[-1]
    stats = folder / f"model_vecnormalize_{steps}_steps.pkl"
    return steps, path, stats if stats.is_file() else None


def _resume_point(
    run_dir: Path, used: Mapping[str, Any]
) -> tuple[int, Path, Path | None] | TrainResult | None:
    """Where ``--resume`` continues: the latest checkpoint, the finished run's result, or
    None (start afresh).

    Raises:
        HyperparamsError: if a setting other than ``n_timesteps`` differs from the run's.
    """
    settings = run_dir / "hyperparams.json"
    if settings.is_file():
        old = json.loads(settings.read_text())
        new = json.loads(json.dumps(used, default=repr))
        differ = [
            f"{k}: run {old.get(k)!r}, given {new.get(k)!r}"
            for k in sorted(set(old) | set(new))
            if k != "n_timesteps" and old.get(k) != new.get(k)
        ]
        if differ:
            raise HyperparamsError(
                f"{settings}: --resume with other settings than the run's ({'; '.join(differ)}); "
                f"resume with the run's own (only --n-timesteps may change) or train into a "
                f"new --log-dir"
            )
    result = run_dir / "train_result.json"
    if result.is_file() and (run_dir / "model.zip").is_file():
        record = json.loads(result.read_text())
        norm = run_dir / "vecnormalize.pkl"
        return TrainResult(
            run_dir,
            run_dir / "model.zip",
            norm if norm.is_file() else None,
            int(record["timesteps"]),
            float(record["wall_time_s"]),
        )
    return latest_checkpoint(run_dir)


def _keep_earlier_logs(run_dir: Path) -> None:
    """Move an earlier attempt's ``monitor.csv`` and ``progress.csv`` to ``<name>-<k>.csv``
    (SB3 starts both afresh)."""
    for name in ("monitor", "progress"):
        path = run_dir / f"{name}.csv"
        if path.is_file():
            k = 1
            while (run_dir / f"{name}-{k}.csv").exists():
                k += 1
            path.rename(run_dir / f"{name}-{k}.csv")


def restore_evaluations(
    evaluator: Any, path: Path, done: int, stopper: StopOnSuccessRate | None = None
) -> None:
    """Give a resumed run's ``EvalCallback`` the evaluations up to ``done`` steps.

    Reads ``evaluations.npz`` (if any): its timesteps, rewards, lengths and successes up to
    ``done``, the best mean reward among them (``best_model.zip`` is replaced only by a
    better one), and ``stopper``'s streak of evaluations at its success rate.
    """
    if not path.is_file():
        return
    import numpy as np

    with np.load(path) as z:
        keep = z["timesteps"] <= done
        evaluator.evaluations_timesteps = [int(t) for t in z["timesteps"][keep]]
        evaluator.evaluations_results = [list(map(float, r)) for r in z["results"][keep]]
        evaluator.evaluations_length = [list(map(int, r)) for r in z["ep_lengths"][keep]]
        if "successes" in z.files:
            evaluator.evaluations_successes = [list(map(bool, r)) for r in z["successes"][keep]]
    if evaluator.evaluations_results:
        evaluator.best_mean_reward = max(float(np.mean(r)) for r in evaluator.evaluations_results)
    if stopper is not None:
        streak = 0
        for r in evaluator.evaluations_successes:
            streak = streak + 1 if sum(r) / max(len(r), 1) >= stopper.rate else 0
        stopper.streak = streak


def _run_record(
    model: Any,
    seconds: float,
    conf: str | Path | None,
    algo: str,
    seed: int,
    eval_freq: int,
    n_eval_episodes: int,
    stop_success_rate: float | None,
    stop_after_evals: int,
) -> dict[str, Any]:
    """``train_result.json``: what a model card states about the run, measured or set here."""
    import torch

    conf_path = Path(conf) if conf is not None else DEFAULT_CONF_DIR / f"{algo}.yml"
    root = Path(__file__).resolve().parents[1]
    try:  # repository-relative when it lies in the repository, as the cards quote it
        conf_text = str(conf_path.resolve().relative_to(root))
    except ValueError:
        conf_text = str(conf_path)
    return {
        "timesteps": int(model.num_timesteps),
        "wall_time_s": seconds,
        "conf": conf_text,
        "machine": machine(),
        "torch_threads": torch.get_num_threads(),
        # 1, 5 and 15 min: above the torch threads, other work shared the cores.
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "evaluation": (
            {
                "episodes": n_eval_episodes,
                "deterministic": True,
                "seed": seed + EVAL_SEED_OFFSET,
                "every_steps": eval_freq,
            }
            if eval_freq > 0
            else None
        ),
        "stop_success_rate": stop_success_rate,
        "stop_after_evals": stop_after_evals if stop_success_rate is not None else None,
    }


def _parse_override(text: str) -> tuple[str, Any]:
    key, sep, raw = text.partition(":")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"--hyperparams takes key:value, got {text!r}")
    try:
        value: Any = json.loads(raw)
    except json.JSONDecodeError:
        value = raw  # a bare string, e.g. policy:MlpPolicy
    return key, value


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface."""
    p = argparse.ArgumentParser(
        prog="python -m baselines.train",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--algo", choices=ALGOS, default="ppo")
    p.add_argument("--env", required=True, help="registered env id, e.g. HVFF-SPSet08-v0")
    p.add_argument(
        "--n-timesteps",
        type=int,
        default=None,
        help="steps to train (default: the file's n_timesteps)",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--vec",
        "--vec-env",
        dest="vec",
        choices=("dummy", "subproc", "batched"),
        default="dummy",
        help="batched: the batched vector env (baselines/vec_env.py), no env_wrapper",
    )
    p.add_argument("--log-dir", default="runs")
    p.add_argument(
        "--conf",
        default=None,
        help="hyperparameter file (default: baselines/hyperparams/<algo>.yml)",
    )
    p.add_argument(
        "--hyperparams",
        nargs="*",
        type=_parse_override,
        default=[],
        metavar="KEY:VALUE",
        help="override single hyperparameters (JSON values)",
    )
    p.add_argument("--eval-freq", type=int, default=50_000, help="env steps; 0 disables")
    p.add_argument("--eval-episodes", type=int, default=10)
    p.add_argument("--save-freq", type=int, default=250_000, help="env steps; 0 disables")
    p.add_argument("--no-progress-bar", action="store_true")
    p.add_argument("--verbose", type=int, default=1)
    p.add_argument("--device", default="cpu")
    p.add_argument(
        "--stop-success-rate",
        type=float,
        default=None,
        metavar="RATE",
        help="stop early once --stop-after-evals evaluations in a row reach RATE",
    )
    p.add_argument("--stop-after-evals", type=int, default=2)
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue the run in its folder from its latest checkpoint (model, "
        "VecNormalize statistics, timesteps done, evaluations); only --n-timesteps may "
        "differ from the run's settings; without a checkpoint it starts afresh",
    )
    p.add_argument(
        "--torch-threads",
        type=int,
        default=None,
        help="torch.set_num_threads (1 lets two runs share two cores)",
    )
    return p


def main(argv: Sequence[str] | None = None) -> TrainResult:
    """Run the command line; returns what was trained."""
    args = build_parser().parse_args(argv)
    try:
        result = train(
            args.env,
            algo=args.algo,
            n_timesteps=args.n_timesteps,
            seed=args.seed,
            vec=args.vec,
            log_dir=args.log_dir,
            conf=args.conf,
            overrides=dict(args.hyperparams),
            eval_freq=args.eval_freq,
            n_eval_episodes=args.eval_episodes,
            save_freq=args.save_freq,
            progress_bar=not args.no_progress_bar,
            verbose=args.verbose,
            device=args.device,
            stop_success_rate=args.stop_success_rate,
            stop_after_evals=args.stop_after_evals,
            torch_threads=args.torch_threads,
            resume=args.resume,
        )
    except HyperparamsError as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    print(
        f"trained {result.timesteps} steps in {result.seconds:.1f} s "
        f"({result.timesteps_per_s:.0f} steps/s); saved {result.model_path}"
        + (f" and {result.vecnormalize_path}" if result.vecnormalize_path else "")
    )
    return result


if __name__ == "__main__":
    main()
