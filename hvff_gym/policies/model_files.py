"""Every model file the package loads goes through here, checked before it is read.

Loading a Stable-Baselines3 model can run code from the file: ``PPO.load`` unpickles, with
cloudpickle, every ``:serialized:`` entry of the zip's ``data`` (torch's ``weights_only``
covers only the ``.pth`` weights), and a ``vecnormalize.pkl`` is a pickle. So:

- A **shipped** file is one whose sha256 the committed manifest :data:`MANIFEST`
  (``baselines/models/SHA256SUMS``, in ``sha256sum`` format; ``cd baselines/models &&
  sha256sum -c SHA256SUMS`` checks it) lists. Its bytes are hashed before anything is
  parsed, and the hashed bytes are what is loaded. A shipped ``model.zip`` is loaded with
  ``custom_objects`` replacing every pickled entry (:func:`safe_custom_objects`), so that no
  pickle in it runs; a shipped model's normalisation is read from its ``vecnormalize.json``
  (:mod:`hvff_gym.policies.normalization`), not from the pickle beside it.
- A file inside the shipped models folder that the manifest does not list with these bytes
  is refused (:class:`ModelHashError`), whatever the trust setting: re-ship it or regenerate
  the manifest (``python -m baselines.ship --hash``, :func:`write_manifest`).
- Any other file that runs code when loaded (a ``.zip``, a ``.pkl``) is refused
  (:class:`UntrustedModelError`) unless accepted, with ``hvff-bench --trust-models`` or the
  environment variable ``HVFF_GYM_TRUST_MODELS=1`` (:data:`TRUST_MODELS_ENV`; the
  benchmark's process-pool and Ray workers inherit it); it is then loaded as SB3 loads it,
  pickles and all, with a ``UserWarning`` once per file in each process. Data files
  (``.json``) run no code and need no acceptance.

Importing this module imports neither torch nor stable-baselines3.
"""

from __future__ import annotations

import hashlib
import importlib
import io
import json
import os
import pickle
import re
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from hvff_gym.policies.normalization import NormalizationStats

SHIPPED_MODELS_DIR = Path(__file__).resolve().parents[2] / "baselines" / "models"
"""The repository's shipped models (``hvff-bench``'s default ``$HVFF_GYM_MODELS``)."""

MANIFEST_FILE = "SHA256SUMS"
MANIFEST = SHIPPED_MODELS_DIR / MANIFEST_FILE
"""The committed sha256 of every shipped file in :data:`CHECKED_NAMES`; the only manifest
that makes a file shipped (one in ``$HVFF_GYM_MODELS`` would vouch for itself)."""

CHECKED_NAMES = (
    "model.zip",
    "vecnormalize.json",
    "vecnormalize.pkl",
    "observation.json",
    "model.pt",
    "architecture.json",
)
"""The shipped files that loaders read, and so the ones the manifest lists."""

TRUST_MODELS_ENV = "HVFF_GYM_TRUST_MODELS"
"""``1`` accepts model files that are not shipped (loading them runs their code)."""

TRUST_FLAG = "--trust-models"
"""``hvff-bench``'s flag that sets :data:`TRUST_MODELS_ENV` for the run and its workers."""

_TRUE, _FALSE = ("1", "true", "yes"), ("", "0", "false", "no")
_HEX64 = re.compile(r"[0-9a-f]{64}")


class ModelFileError(ValueError):
    """A model file may not be loaded (the message names the file and the fix)."""


class ModelHashError(ModelFileError):
    """A file in the shipped models folder is not the one the manifest records."""


class UntrustedModelError(ModelFileError):
    """A model file that is not shipped, and was not accepted."""


# ------------------------------------------------------------------------------ manifest


def sha256_hex(data: bytes) -> str:
    """The sha256 of ``data``, as 64 lowercase hex digits."""
    return hashlib.sha256(data).hexdigest()


def read_manifest(path: Path | None = None) -> dict[str, str]:
    """``{name: sha256}`` from a ``sha256sum``-format manifest (default :data:`MANIFEST`),
    names relative to its folder; ``{}`` if there is none (e.g. a wheel, without models).

    Raises:
        ModelFileError: naming the file and line of a malformed entry.
    """
    path = MANIFEST if path is None else path
    if not path.is_file():
        return {}
    entries = {}
    for number, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        digest, _, name = line.partition(" ")
        name = name[1:] if name[:1] in (" ", "*") else name
        if not (_HEX64.fullmatch(digest) and name):
            raise ModelFileError(
                f"{path}:{number}: expected '<64 hex digits>  <file>', got {line!r}; "
                f"regenerate it with python -m baselines.ship --hash"
            )
        entries[name] = digest
    return entries


def write_manifest(models_dir: str | Path) -> Path:
    """Write ``models_dir/SHA256SUMS``: the sha256 of every file named as in
    :data:`CHECKED_NAMES` below ``models_dir``, sorted by path (``python -m baselines.ship
    --hash``; ``baselines.ship`` calls it whenever it ships a model).

    Only :data:`MANIFEST`, the repository's, makes files shipped; one written elsewhere is
    for ``sha256sum -c`` only. Nothing is unpickled.
    """
    root = Path(models_dir)
    names = sorted(
        p.relative_to(root).as_posix()
        for p in root.rglob("*")
        if p.name in CHECKED_NAMES and p.is_file() and not p.is_symlink()
    )
    lines = [f"{sha256_hex((root / name).read_bytes())}  {name}\n" for name in names]
    out = root / MANIFEST_FILE
    out.write_text("".join(lines))
    return out


# ------------------------------------------------------------------------------ the check


def trust_accepted() -> bool:
    """Whether :data:`TRUST_MODELS_ENV` accepts files that are not shipped.

    Raises:
        ModelFileError: for a value other than 1/true/yes or 0/false/no (or empty).
    """
    value = os.environ.get(TRUST_MODELS_ENV, "").strip().lower()
    if value in _TRUE:
        return True
    if value in _FALSE:
        return False
    raise ModelFileError(
        f"{TRUST_MODELS_ENV}={os.environ[TRUST_MODELS_ENV]!r}: expected 1 (accept model files "
        f"that are not shipped) or 0"
    )


@dataclass(frozen=True)
class CheckedFile:
    """A file read once and checked: load :attr:`data`, not the file again.

    Attributes:
        path: The file.
        data: Its bytes, as hashed.
        sha256: Their sha256.
        shipped: Whether the manifest lists these bytes (then no pickle in them is run).
    """

    path: Path
    data: bytes
    sha256: str
    shipped: bool


_WARNED: set[tuple[str, str]] = set()


def _in_shipped_dir(path: Path) -> str | None:
    """``path``'s name relative to :data:`SHIPPED_MODELS_DIR`, or None outside it."""
    try:
        return path.resolve().relative_to(SHIPPED_MODELS_DIR.resolve()).as_posix()
    except ValueError:
        return None


def check_file(path: str | Path, *, runs_code: bool, trusted: bool = False) -> CheckedFile:
    """Read ``path`` and decide whether it may be loaded (see the module docstring).

    Args:
        path: The model file (``model.zip``, ``vecnormalize.pkl``) or data file beside it.
        runs_code: Whether loading it runs code from it (a zip or pickle; not a JSON).
        trusted: The caller vouches for the file (one its own run just wrote), as the
            trust setting would.

    Raises:
        FileNotFoundError: if there is no file at ``path``.
        ModelHashError: if it lies in the shipped models folder but the manifest does not
            list these bytes for it (expected and actual sha256, and the fix).
        UntrustedModelError: if it is not shipped, runs code and was not accepted.
    """
    path = Path(path)
    data = path.read_bytes()
    digest = sha256_hex(data)
    manifest = read_manifest()
    if digest in manifest.values():
        return CheckedFile(path, data, digest, shipped=True)
    name = _in_shipped_dir(path)
    if name is not None:
        fix = (
            f"if you replaced it on purpose, re-ship it (python -m baselines.ship) or "
            f"regenerate the manifest (python -m baselines.ship --hash); otherwise restore it "
            f"(git checkout -- {path})"
        )
        if name in manifest:
            raise ModelHashError(
                f"{path}: sha256 {digest} does not match {manifest[name]}, the value {MANIFEST} "
                f"records for {name}: the file changed since it was shipped; {fix}"
            )
        raise ModelHashError(
            f"{path}: lies in the shipped models folder but {MANIFEST} has no entry for "
            f"{name}; {fix}"
        )
    if not runs_code or trusted:
        return CheckedFile(path, data, digest, shipped=False)
    if trust_accepted():
        key = (str(path.resolve()), digest)
        if key not in _WARNED:
            _WARNED.add(key)
            warnings.warn(
                f"{path}: loading a model file that is not shipped (sha256 {digest}), "
                f"accepted by {TRUST_MODELS_ENV}=1 or {TRUST_FLAG}; loading it runs any code "
                f"it holds",
                UserWarning,
                stacklevel=2,
            )
        return CheckedFile(path, data, digest, shipped=False)
    shipped_as = [n for n in manifest if path.as_posix().endswith("/" + n)]
    hint = (
        f" (the shipped {shipped_as[0]} has sha256 {manifest[shipped_as[0]]})" if shipped_as else ""
    )
    what = "pickled entries of its data" if path.suffix == ".zip" else "pickle"
    raise UntrustedModelError(
        f"{path}: not a shipped model file: its sha256 {digest} is not in {MANIFEST}{hint}. "
        f"Loading it runs code stored in the file (Stable-Baselines3 unpickles the {what}), "
        f"so it is refused; if you trust the file, accept it with hvff-bench {TRUST_FLAG} "
        f"or {TRUST_MODELS_ENV}=1 (any command)"
    )


# ------------------------------------------------------------------------------ SB3 zips


def load_sb3(
    path: str | Path,
    algo: Any = None,
    *,
    trusted: bool = False,
    custom_objects: dict[str, Any] | None = None,
    **kwargs: Any,
) -> Any:
    """``algo.load(path, ...)`` after :func:`check_file`: without running its pickles if
    shipped, as SB3 loads it (with a warning) if accepted; on the CPU unless ``device`` is
    given.

    Args:
        path: The ``.zip`` written by ``model.save``.
        algo: The SB3 algorithm class (default ``PPO``).
        trusted: The caller vouches for the file (see :func:`check_file`).
        custom_objects: As ``load``'s; they replace the safe loader's replacements too.
        kwargs: Passed on to ``load`` (``env``, ``device``, ``seed``, ...).

    Raises:
        ModelFileError: see :func:`check_file`, and for a shipped zip whose pickled
            entries :func:`safe_custom_objects` cannot replace.
    """
    return load_checked(
        check_file(path, runs_code=True, trusted=trusted), algo, custom_objects, **kwargs
    )


def load_checked(
    checked: CheckedFile,
    algo: Any = None,
    custom_objects: dict[str, Any] | None = None,
    **kwargs: Any,
) -> Any:
    """Load the model held in ``checked`` (see :func:`load_sb3`)."""
    if algo is None:
        from stable_baselines3 import PPO  # lazily: torch is heavy and optional

        algo = PPO
    objects = dict(custom_objects or {})
    if checked.shipped:
        objects = {**safe_custom_objects(checked.data, checked.path), **objects}
    kwargs.setdefault("device", "cpu")
    return algo.load(io.BytesIO(checked.data), custom_objects=objects or None, **kwargs)


_TRAINING_STATE = (
    "_last_obs",
    "_last_episode_starts",
    "_last_original_obs",
    "ep_info_buffer",
    "ep_success_buffer",
)
"""Rollout state that ``learn()`` rebuilds when it is None (``BaseAlgorithm._setup_learn``)."""

_CLASSES = {
    "policy_class": ("stable_baselines3.common.policies", ("ActorCriticPolicy",)),
    "rollout_buffer_class": ("stable_baselines3.common.buffers", ("RolloutBuffer",)),
}
"""Classes a shipped zip may name, imported from these modules (never from the file)."""

_CONSTANTS = ("learning_rate", "clip_range", "clip_range_vf")
_BOX_TYPE = "<class 'gymnasium.spaces.box.Box'>"
_CONSTANT = re.compile(r"ConstantSchedule\(val=([^()]+)\)")
_INIT = re.compile(r"<function (\w+)\.__init__ at ")


def safe_custom_objects(archive: bytes, where: Path | str) -> dict[str, Any]:
    """A replacement for every entry of the zip's ``data`` that SB3 would unpickle (each
    top-level value with a ``:serialized:`` key, as ``json_to_data`` decides), built from
    the plain JSON SB3 writes beside each pickle, without running it.

    - ``observation_space``, ``action_space``: a ``Box`` from ``dtype``, ``_shape``, ``low``
      and ``high`` (numpy's printed arrays, read only where they print every digit).
    - ``policy_class``, ``rollout_buffer_class``: ``ActorCriticPolicy`` and
      ``RolloutBuffer``, imported from SB3 (the file only names them; others are refused).
    - ``learning_rate``, ``clip_range``, ``clip_range_vf``: the value of a constant schedule.
    - ``lr_schedule``: None (``_setup_model`` rebuilds it from ``learning_rate``); the rollout
      state (``_last_obs``, ``ep_info_buffer``, ...): None (``learn()`` rebuilds it).

    Raises:
        ModelFileError: naming ``where`` and the entry, for anything else pickled.
    """
    try:
        with zipfile.ZipFile(io.BytesIO(archive)) as z:
            stored = json.loads(z.read("data"))
    except (zipfile.BadZipFile, KeyError, ValueError) as exc:
        raise ModelFileError(f"{where}: not an SB3 model zip with a 'data' entry ({exc})") from None
    if not isinstance(stored, dict):
        raise ModelFileError(f"{where}: data: expected a JSON object, got {type(stored).__name__}")
    objects: dict[str, Any] = {}
    for key, entry in stored.items():
        if isinstance(entry, dict) and ":serialized:" in entry:
            objects[key] = _replacement(key, entry, f"{where}: data[{key!r}]")
    return objects


def _replacement(key: str, entry: dict[str, Any], where: str) -> Any:
    kind = entry.get(":type:")
    if key in ("observation_space", "action_space"):
        if kind != _BOX_TYPE:
            raise ModelFileError(
                f"{where}: a pickled {kind}, not a Box; the safe loader rebuilds Box spaces only"
            )
        return _box(entry, where)
    if key in _CLASSES:
        module, allowed = _CLASSES[key]
        match = _INIT.match(str(entry.get("__init__", "")))
        name = match.group(1) if match else None
        if entry.get("__module__") != module or name not in allowed:
            raise ModelFileError(
                f"{where}: a pickled class {entry.get('__module__')}.{name}; the safe loader "
                f"accepts {', '.join(f'{module}.{a}' for a in allowed)} only"
            )
        return getattr(importlib.import_module(module), name)
    if key in _CONSTANTS:
        match = _CONSTANT.fullmatch(str(entry.get("value_schedule", "")))
        if not match:
            raise ModelFileError(
                f"{where}: a pickled {kind} that is not a constant schedule; pass its value "
                f"as custom_objects={{{key!r}: ...}}"
            )
        return float(match.group(1))
    if key == "lr_schedule" or key in _TRAINING_STATE:
        return None
    raise ModelFileError(
        f"{where}: a pickled {kind} with no safe replacement (the safe loader knows "
        f"PPO/A2C models with an MlpPolicy on Box spaces); pass it as custom_objects"
    )


def _box(entry: dict[str, Any], where: str) -> spaces.Box:
    """The ``Box`` described by the JSON attributes SB3 stores beside its pickle."""
    try:
        dtype = np.dtype(str(entry["dtype"]))
        shape = tuple(int(n) for n in entry["_shape"])
        low, high = (_printed_array(str(entry[k]), shape, f"{where}.{k}") for k in ("low", "high"))
    except (KeyError, TypeError) as exc:
        raise ModelFileError(f"{where}: cannot rebuild the Box ({exc!r})") from None
    return spaces.Box(low.astype(dtype), high.astype(dtype), shape=shape, dtype=dtype)


def _printed_array(text: str, shape: tuple[int, ...], where: str) -> np.ndarray:
    """An array from numpy's ``str()``, refused where printing may have rounded (8 digits
    after the point, numpy's default precision) or elided (``...``) a value."""
    tokens = text.replace("[", " ").replace("]", " ").split()
    try:
        values = [float(t) for t in tokens]
    except ValueError:
        raise ModelFileError(f"{where}: not a printed array: {text!r}") from None
    rounded = [t for t in tokens if len(t.lower().split("e")[0].partition(".")[2]) >= 8]
    if rounded or len(values) != int(np.prod(shape)):
        raise ModelFileError(
            f"{where}: the printed bounds {text!r} may not be exact (or do not hold "
            f"{int(np.prod(shape))} values); the safe loader cannot rebuild this space"
        )
    return np.array(values, dtype=np.float64).reshape(shape)


# ------------------------------------------------------------------------------ normalisers


def load_normalization(path: str | Path, *, trusted: bool = False) -> Any:
    """The normalisation statistics at ``path``, after :func:`check_file`.

    A ``.json`` (:data:`~hvff_gym.policies.normalization.NORMALIZATION_FILE`) is read as
    data, a :class:`~hvff_gym.policies.normalization.NormalizationStats`; anything else is a
    ``VecNormalize`` pickle (``vecnormalize.pkl``), unpickled once it is shipped or accepted.

    Raises:
        ModelFileError: see :func:`check_file`; ValueError for an invalid JSON file.
    """
    path = Path(path)
    if path.suffix == ".json":
        checked = check_file(path, runs_code=False)
        try:
            doc = json.loads(checked.data)
        except ValueError as exc:
            raise ValueError(f"{path}: not JSON ({exc})") from None
        return NormalizationStats.from_dict(doc, str(path))
    checked = check_file(path, runs_code=True, trusted=trusted)
    return pickle.loads(checked.data)  # a VecNormalize; no env is needed to apply it
