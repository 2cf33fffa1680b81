"""Replay a model with rl-zoo3's enjoy script, the shipped models included.

```sh
python -m baselines.enjoy --algo ppo --env HVFF-SPSet08-v0 [-f baselines/models] \\
    [--no-render] [-n 5000] [any other flag of python -m rl_zoo3.enjoy]
```

``python -m rl_zoo3.enjoy -f FOLDER`` loads ``FOLDER/<algo>/<env-id>_<exp-id>/<env-id>.zip``
(``--exp-id 0``, the default, is the highest numbered run; with none, or with ``--exp-id
-1``, ``FOLDER/<algo>/<env-id>.zip``) and reads the run's settings from the folder
``<env-id>/`` beside that zip: ``config.yml`` (whether to normalise, ``env_kwargs``,
``env_wrapper``) and ``vecnormalize.pkl``. A shipped model is
``baselines/models/<algo>/<env-id>/model.zip`` with ``hyperparams.json`` and
``vecnormalize.pkl`` beside it: the zoo finds the settings folder but no ``<env-id>.zip``.
This command is the zoo's enjoy, unchanged but for two fallbacks that apply only where the
zoo finds nothing:

- the model: ``FOLDER/<algo>/<env-id>/model.zip``, when the zoo's own path does not exist
  (and neither ``--load-best`` nor a checkpoint was asked for);
- the settings: ``hyperparams.json`` in that folder, when it has no ``config.yml``: the
  ``normalize`` and ``env_kwargs`` the model was trained with, not ``env_wrapper``
  (``baselines.train`` applies it to the training envs only, so that e.g. SPSet08's
  exploring starts never move an evaluation's start).

``-f`` defaults to the shipped models (the zoo's default, ``rl-trained-agents``, downloads
from a hub) and ``hvff_gym`` is imported, so ``--gym-packages hvff_gym`` is not needed. A
folder written by ``python -m rl_zoo3.train`` loads exactly as with the zoo's script.

The zoo unpickles the model and its ``vecnormalize.pkl``, so both are checked first
(:func:`check_zoo_files`): a shipped one must match ``baselines/models/SHA256SUMS``, any
other needs ``HVFF_GYM_TRUST_MODELS=1``.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from baselines.hyperparams import parse_kwargs_string
from hvff_gym.policies.model_files import check_file

DEFAULT_FOLDER = Path(__file__).resolve().parent / "models"
"""The shipped models, ``baselines/models`` (``-f`` when not given)."""

SHIPPED_MODEL = "model.zip"
SHIPPED_SETTINGS = "hyperparams.json"


def zoo_hyperparams(settings_path: Path, norm_reward: bool = False) -> dict[str, Any]:
    """``hyperparams.json`` (as ``baselines.train`` writes it) in the form rl-zoo3's
    ``get_saved_hyperparams`` returns for a ``config.yml``, for its ``create_test_env``.

    ``normalize`` (true, or a ``"dict(...)"`` string of ``VecNormalize`` arguments, parsed
    without evaluating it) gives ``normalize_kwargs``; rewards stay raw unless
    ``norm_reward``, as in the zoo's test mode. ``env_kwargs`` and ``frame_stack`` are
    kept; ``env_wrapper`` is left out: it shapes training only.
    """
    saved = json.loads(settings_path.read_text())
    settings: dict[str, Any] = {"normalize": saved.get("normalize", False)}
    normalize = settings["normalize"]
    if normalize:
        if normalize is True:
            kwargs: dict[str, Any] = {"norm_obs": True, "norm_reward": norm_reward}
        else:
            kwargs = parse_kwargs_string(normalize, "normalize")
            kwargs["norm_reward"] = norm_reward
        settings["normalize_kwargs"] = kwargs
    for key in ("env_kwargs", "frame_stack"):
        if saved.get(key):
            settings[key] = saved[key]
    return settings


def _shipped_model_path(
    original: Callable[..., tuple[str, str, str]],
) -> Callable[..., tuple[str, str, str]]:
    """rl-zoo3's ``get_model_path``, falling back to ``<folder>/<algo>/<env-id>/model.zip``;
    the files found are checked (:func:`check_zoo_files`)."""

    def get_model_path(
        exp_id: int,
        folder: str,
        algo: str,
        env_name: Any,
        load_best: bool = False,
        load_checkpoint: Any = None,
        load_last_checkpoint: bool = False,
    ) -> tuple[str, str, str]:
        try:
            found = original(
                exp_id, folder, algo, env_name, load_best, load_checkpoint, load_last_checkpoint
            )
        except (AssertionError, ValueError) as exc:
            model = Path(folder) / algo / str(env_name) / SHIPPED_MODEL
            if load_best or load_checkpoint is not None or load_last_checkpoint:
                raise
            if not model.is_file():
                raise ValueError(f"{exc}; nor a shipped model at {model}") from None
            # log_path/<env-id> is where enjoy then looks for the settings: the same folder.
            found = f"final-model-{algo}-{env_name}", str(model), str(Path(folder) / algo)
        check_zoo_files(found[1], Path(found[2]) / str(env_name))
        return found

    return get_model_path


def check_zoo_files(model_path: str | Path, stats_path: str | Path) -> None:
    """Check what the zoo is about to unpickle, the model and the ``vecnormalize.pkl`` in
    its settings folder (:func:`hvff_gym.policies.model_files.check_file`): the zoo loads
    both with pickle, so each must be shipped or accepted (``HVFF_GYM_TRUST_MODELS=1``).

    Raises:
        hvff_gym.policies.model_files.ModelFileError: naming the file and the fix.
    """
    check_file(model_path, runs_code=True)
    stats = Path(stats_path) / "vecnormalize.pkl"
    if stats.is_file():
        check_file(stats, runs_code=True)


def _shipped_settings(
    original: Callable[..., tuple[dict[str, Any], str | None]],
) -> Callable[..., tuple[dict[str, Any], str | None]]:
    """rl-zoo3's ``get_saved_hyperparams``, reading ``hyperparams.json`` without a config.yml."""

    def get_saved_hyperparams(
        stats_path: str, norm_reward: bool = False, test_mode: bool = False
    ) -> tuple[dict[str, Any], str | None]:
        folder = Path(stats_path)
        if (folder / "config.yml").is_file() or not (folder / SHIPPED_SETTINGS).is_file():
            return original(stats_path, norm_reward=norm_reward, test_mode=test_mode)
        return zoo_hyperparams(folder / SHIPPED_SETTINGS, norm_reward), stats_path

    return get_saved_hyperparams


def _has_folder(argv: Sequence[str]) -> bool:
    """Whether ``argv`` gives the zoo's folder (``-f X``, ``-fX``, ``--folder[=]X``)."""
    return any(
        a == "--folder"
        or a.startswith("--folder=")
        or (a.startswith("-f") and not a.startswith("--"))
        for a in argv
    )


def main(argv: Sequence[str] | None = None) -> None:
    """Run ``rl_zoo3.enjoy`` with ``argv`` (default ``sys.argv[1:]``); see the module docstring.

    Needs the ``zoo`` extra (``pip install -e '.[zoo]'``).
    """
    args = list(sys.argv[1:] if argv is None else argv)
    if not _has_folder(args):
        args = ["-f", str(DEFAULT_FOLDER), *args]
    from rl_zoo3 import enjoy as zoo_enjoy

    import hvff_gym  # noqa: F401 - registers the ids, as --gym-packages hvff_gym would

    saved = zoo_enjoy.get_model_path, zoo_enjoy.get_saved_hyperparams, sys.argv
    zoo_enjoy.get_model_path = _shipped_model_path(saved[0])
    zoo_enjoy.get_saved_hyperparams = _shipped_settings(saved[1])
    sys.argv = ["python -m baselines.enjoy", *args]
    try:
        zoo_enjoy.enjoy()
    finally:
        zoo_enjoy.get_model_path, zoo_enjoy.get_saved_hyperparams, sys.argv = saved


if __name__ == "__main__":
    main()
