"""Workspaces and policies by name, as the benchmark's command line spells them.

A workspace is a shipped name (``SPSet08``) or a path to a workspace file; a file may not
take a shipped name (or ``<shipped>-Hidden``, ``<shipped>-u<percent>s<seed>``: the names of
its ``--hide-map`` and ``--unknown-fraction`` maps) for a different map. A policy is

- a scripted policy's short name (:data:`hvff_gym.policies.SCRIPTED_POLICIES`: ``vff``,
  ``hvff``, ``hvff+``, ``oracle``);
- ``ppo``: the shipped PPO *specialist* of each workspace (trained on that workspace
  alone), ``ppo-general``: the shipped PPO *generalist* (trained on ``HVFF-Random-v0``,
  never on a benchmark workspace), ``il-general``: the shipped *imitation generalist*
  (DAgger of the oracle on procedural maps, then PPO fine-tuning; it reads the known map
  as HVFF does, through the ``observation.json`` beside its model), ``il-partial-map``: the
  same kind of student trained on partially known maps (a random share of each training
  map's obstacles unknown, DAgger of the oracle on the known map plus the obstacles met so
  far; it reads the sensors and the known part of the map); all read from
  :func:`models_dir` and need the ``rl`` extra (stable-baselines3);
- ``il-sensed``: the shipped *sensors-only* imitation student that builds its own map (the
  cost-to-go window of a certainty grid of its own ranges and pose, DAgger of a planner on
  that grid; no a-priori obstacle, so ``--hide-map`` changes nothing for it), loaded like
  ``il-general`` (``model.zip`` and ``observation.json``), sensors track;
- ``il-sensors``: the shipped *sensors-only* imitation generalist (a GRU trained by DAgger
  of ``tangent-bug``; it reads the env's observation only, never the map:
  :data:`SENSORS_ONLY_LEARNED`), read from ``<models_dir>/il-sensors/`` (``model.pt`` and
  ``architecture.json``); it needs torch only. Not among the default policies: name it;
- ``ppo:path/to/model.zip``: a Stable-Baselines3 PPO model, acting deterministically;
  loading a model that is not shipped runs code from it, so it needs ``--trust-models``
  (:mod:`hvff_gym.policies.model_files`), as does a shipped policy read from a
  ``$HVFF_GYM_MODELS`` whose files are not the shipped ones;
- ``package.module:ClassName``: a third-party class with ``from_env(env)`` (or a constructor
  taking the env's ``known_map``) and ``reset(obs, info, *, seed=None)`` /
  ``act(obs, info)`` (:class:`hvff_gym.policies.base.Policy`); ``seed`` is the trial's.
  A class whose ``reset`` takes no ``seed`` (the contract before it) still runs, as before:
  its ``seed(s)`` method, if any, is called with the trial's seed before ``reset(obs,
  info)`` (:func:`hvff_gym.policies.rollout.reset_policy`, decided once per class from
  the signature). A class may also report its plan for the figures
  (:class:`hvff_gym.policies.base.PlanReporter`).

Every policy has a track (:func:`policy_track`): what it reads and how it plans, as its
class declares them (:data:`hvff_gym.policies.base.Information`,
:data:`~hvff_gym.policies.base.Planner`); ``ppo``, ``ppo-general`` and ``ppo:<model.zip>``
are :class:`~hvff_gym.policies.learned.SB3Policy`'s, ``il-general``
:class:`~hvff_gym.policies.learned.StudentPolicy`'s, and a plugin class that declares
nothing is ``unknown``. The reports group policies by it (:func:`order_by_track`).

Every problem raises :class:`BenchInputError` with a one-line message naming the valid
choices, and a "did you mean" for a near miss.
"""

from __future__ import annotations

import difflib
import importlib
import importlib.util
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym

from hvff_gym.policies import SCRIPTED_POLICIES
from hvff_gym.policies.base import TRACK_ORDER, UNKNOWN, Policy, Track, declared_track
from hvff_gym.policies.learned import (
    OBSERVATION_FILE,
    RecurrentStudentPolicy,
    SB3Policy,
    SensedStudentPolicy,
    StudentPolicy,
    vecnormalize_beside,
)
from hvff_gym.policies.model_files import SHIPPED_MODELS_DIR, ModelFileError, check_file
from hvff_gym.workspace import (
    Workspace,
    WorkspaceError,
    load_workspace,
    moving_workspace_names,
    shipped_workspace_names,
)
from hvff_gym.workspace.model import HIDDEN_SUFFIX
from hvff_gym.workspace.partial import base_name, fraction_text, split_partial_name

PPO_PREFIX = "ppo:"
"""Prefix of a policy spec that names a saved Stable-Baselines3 PPO model."""

PPO_SPECIALIST = "ppo"
"""The shipped PPO specialists: ``<models_dir>/ppo/HVFF-<workspace>-v0/model.zip``."""

PPO_GENERALIST = "ppo-general"
"""The shipped PPO generalist: ``<models_dir>/ppo/HVFF-Random-v0/model.zip``."""

SHIPPED_PPO = (PPO_SPECIALIST, PPO_GENERALIST)

IL_GENERALIST = "il-general"
"""The shipped imitation generalist: ``<models_dir>/il/HVFF-Random-v0/model.zip`` with its
``observation.json`` (:class:`hvff_gym.policies.learned.StudentPolicy`)."""

IL_PARTIAL = "il-partial-map"
"""The shipped imitation student of partially known maps: ``<models_dir>/il-partial-map/
model.zip`` with its ``observation.json`` (:class:`hvff_gym.policies.learned.StudentPolicy`,
known-map track)."""

IL_SENSED = "il-sensed"
"""The shipped sensors-only imitation student that builds its own map: ``<models_dir>/
il-sensed/model.zip`` with its ``observation.json``
(:class:`hvff_gym.policies.learned.SensedStudentPolicy`, sensors track: the cost-to-go
window of a certainty grid of its own ranges, DAgger of a planner on that same grid)."""

IL_STUDENTS: dict[str, str] = {
    IL_GENERALIST: "il/HVFF-Random-v0",
    IL_PARTIAL: IL_PARTIAL,
    IL_SENSED: IL_SENSED,
}
"""The shipped imitation students (``model.zip`` and ``observation.json``) by ``hvff-bench``
name: their folder under :func:`models_dir`."""


def _student_class(name: str) -> type[StudentPolicy]:
    """The class that loads the shipped imitation student ``name`` (one of
    :data:`IL_STUDENTS`)."""
    return SensedStudentPolicy if name == IL_SENSED else StudentPolicy


SHIPPED_LEARNED = (*SHIPPED_PPO, *IL_STUDENTS)
"""Every shipped Stable-Baselines3 policy, by its ``hvff-bench`` name."""

IL_SENSORS = "il-sensors"
"""The shipped sensors-only recurrent student: ``<models_dir>/il-sensors/model.pt`` with its
``architecture.json`` (:class:`hvff_gym.policies.learned.RecurrentStudentPolicy`)."""

SENSORS_ONLY_LEARNED = (IL_SENSORS,)
"""Shipped learned policies that read the env's observation only (no known map, no
``info``): their result does not change with ``--hide-map``."""

MODELS_DIR_ENV = "HVFF_GYM_MODELS"
"""Environment variable that overrides where the shipped models are looked up."""

REPO_ROOT = Path(__file__).resolve().parents[2]
"""The folder holding the ``hvff_gym`` package: the repository in a clone or editable install."""

_GENERALIST_ENV_ID = "HVFF-Random-v0"


class BenchInputError(ValueError):
    """A workspace or policy given to the benchmark is unknown or unusable (one line)."""


def did_you_mean(value: str, choices: list[str]) -> str:
    """``" did you mean 'x'?"`` for the closest of ``choices`` (difflib), or ``""``."""
    close = difflib.get_close_matches(value, choices, n=1, cutoff=0.5)
    if not close:
        close = [c for c in choices if c.lower() == value.lower()]
    return f" did you mean '{close[0]}'?" if close else ""


# ------------------------------------------------------------------------------ workspaces


@dataclass(frozen=True)
class WorkspaceSpec:
    """A resolved workspace.

    Attributes:
        key: The name used in every output (the workspace's ``name``).
        workspace: The loaded, validated workspace.
        shipped: Whether it is a shipped one (then its registered env id is used).
        unknown_fraction: The share of its known obstacles that ``--unknown-fraction``
            marked unknown (:func:`partial_maps`); None without that flag.
        env_id, env_kwargs: The registered id and ``gym.make`` arguments its env is made
            with (``HVFF-BARN-v0``, ``world=i``: BARN's goal radius and time limit); None:
            the shipped id, else ``HVFF-Custom-v0`` with the workspace.
    """

    key: str
    workspace: Workspace
    shipped: bool
    unknown_fraction: float | None = None
    env_id: str | None = None
    env_kwargs: tuple[tuple[str, Any], ...] = ()


def _differences(ws: Workspace, ref: Workspace) -> list[str]:
    """The parts of the map in which ``ws`` differs from ``ref`` (the description aside)."""
    diff = [
        f
        for f in ("size_m", "robot_diameter_m", "start", "goal")
        if getattr(ws, f) != getattr(ref, f)
    ]
    if [o.vertices for o in ws.obstacles] != [o.vertices for o in ref.obstacles]:
        diff.append("obstacles")
    elif [o.known for o in ws.obstacles] != [o.known for o in ref.obstacles]:
        diff.append("obstacles' known flags")
    return diff


def _derived_from_shipped(name: str, shipped: list[str]) -> tuple[Workspace, str] | None:
    """The map a shipped workspace's derived name stands for, and how it was derived:
    ``SPSet05`` itself, ``SPSet05-Hidden`` (``--hide-map``), ``SPSet05-u50s0``
    (``--unknown-fraction``), or a chain of these; None for any other name."""
    if name in shipped:
        return load_workspace(name), name
    if name.endswith(HIDDEN_SUFFIX):
        found = _derived_from_shipped(name.removesuffix(HIDDEN_SUFFIX), shipped)
        return (
            None if found is None else (found[0].with_map_hidden(), f"{found[1]} with --hide-map")
        )
    split = split_partial_name(name)
    if split is None:
        return None
    base, fraction, seed = split
    found = _derived_from_shipped(base, shipped)
    if found is None:
        return None
    how = f"{found[1]} with --unknown-fraction {fraction_text(fraction)} --unknown-seed {seed}"
    return found[0].with_unknown(fraction, seed), how


def check_not_impostor(ws: Workspace) -> None:
    """Refuse a file that takes a shipped workspace's name (or ``<shipped>-Hidden``, the name
    ``--hide-map`` gives it, or ``<shipped>-u<percent>s<seed>``, that of
    ``--unknown-fraction``) for another map.

    The name decides which of the paper's Table 2 values stand beside a workspace and which
    PPO specialist ``ppo`` runs on it, so a different map under that name would silently be
    compared with them. The same map (its description aside) is accepted.

    Raises:
        BenchInputError: naming the file, what differs, and a free name to use instead.
    """
    shipped = shipped_workspace_names()
    found = _derived_from_shipped(ws.name, shipped)
    if found is None:
        return
    ref, shown = found
    base = base_name(ws.name)
    diff = _differences(ws, ref)
    if not diff:
        return
    stem = "".join(
        c if (c.isascii() and c.isalnum()) or c in "_-" else "_" for c in Path(ws.source).stem
    )
    taken = {*shipped, *(n + HIDDEN_SUFFIX for n in shipped)}
    free = stem if stem and stem not in taken else f"{ws.name}-custom"
    raise BenchInputError(
        f"{ws.source}: name '{ws.name}' is a shipped workspace's, but this map differs from "
        f"the shipped {shown} ({', '.join(diff)}); the paper's values and the {base} PPO "
        f"specialist belong to the shipped map only: give the file another name, e.g. "
        f'"name": "{free}"'
    )


def repeated_keys(specs: list[WorkspaceSpec]) -> list[str]:
    """The keys (workspace names) that more than one of ``specs`` has, sorted."""
    seen: set[str] = set()
    repeated: set[str] = set()
    for spec in specs:
        (repeated if spec.key in seen else seen).add(spec.key)
    return sorted(repeated)


def resolve_workspaces(values: list[str]) -> list[WorkspaceSpec]:
    """Load every workspace given by name or path; names must be unique.

    A shipped workspace with moving obstacles (:func:`~hvff_gym.moving_workspace_names`,
    e.g. ``UTrap-MovingBar``) is accepted by name and runs in its registered env
    (``HVFF-<name>-v0``); it is in no suite and has no paper values.

    Raises:
        BenchInputError: an unknown name (with the valid ones), an unreadable or invalid file
            (the :class:`~hvff_gym.WorkspaceError` message), a file with a shipped name but
            another map (:func:`check_not_impostor`), or two workspaces with one name.
    """
    from hvff_gym.envs import env_id

    shipped = shipped_workspace_names()
    moving = moving_workspace_names()
    specs: list[WorkspaceSpec] = []
    for value in values:
        is_path = value.endswith(".json") or "/" in value or "\\" in value or Path(value).exists()
        if value in moving and not is_path:
            ws = load_workspace(value)
            specs.append(
                WorkspaceSpec(key=ws.name, workspace=ws, shipped=False, env_id=env_id(value))
            )
            continue
        if value not in shipped and not is_path:
            known = [*shipped, *moving]
            raise BenchInputError(
                f"unknown workspace '{value}';{did_you_mean(value, known)} "
                f"valid names: {', '.join(known)} (or a path to a .json file)"
            )
        try:
            ws = load_workspace(value)
        except WorkspaceError as exc:
            raise BenchInputError(str(exc)) from None
        if value not in shipped:
            check_not_impostor(ws)
        specs.append(WorkspaceSpec(key=ws.name, workspace=ws, shipped=value in shipped))
    duplicates = repeated_keys(specs)
    if duplicates:
        raise BenchInputError(
            f"workspace name(s) given twice: {', '.join(duplicates)}; each "
            f"workspace's 'name' must be unique in one run"
        )
    return specs


def check_solvable(specs: list[WorkspaceSpec]) -> None:
    """Refuse a valid but unsolvable workspace before anything runs.

    Solvable means what the oracle needs: a collision-free path from the nominal start to
    the goal for the robot's diameter, as :func:`hvff_gym.planning.plan_path` finds
    it on its grid with no margin (the oracle would otherwise fail in every episode).

    Raises:
        BenchInputError: naming the file, the start, the goal and the robot's diameter.
    """
    from hvff_gym.planning import plan_path

    for spec in specs:
        ws = spec.workspace
        start, goal = (ws.start.x, ws.start.y), (ws.goal.x, ws.goal.y)
        try:
            plan_path(ws.scene(), start, goal, margin_m=0.0)
        except ValueError:
            raise BenchInputError(
                f"{ws.source}: no feasible path from start ({start[0]:g}, {start[1]:g}) to "
                f"goal ({goal[0]:g}, {goal[1]:g}) for the robot's diameter "
                f"{ws.robot_diameter_m:g} m (the oracle's grid planner finds none, even "
                f"touching the obstacles): the workspace is valid but cannot be solved; open "
                f"a passage wider than the robot"
            ) from None


def hide_maps(specs: list[WorkspaceSpec]) -> list[WorkspaceSpec]:
    """Every workspace with its obstacles marked unknown (``--hide-map``), as custom envs."""
    out = []
    for spec in specs:
        ws = spec.workspace.with_map_hidden()
        out.append(WorkspaceSpec(key=ws.name, workspace=ws, shipped=False))
    return out


def partial_maps(
    specs: list[WorkspaceSpec], fractions: list[float], seed: int
) -> list[WorkspaceSpec]:
    """Every workspace at every fraction (``--unknown-fraction``), fraction by fraction.

    Each is ``workspace.with_unknown(fraction, seed)`` (:mod:`hvff_gym.workspace.partial`):
    at 0 the workspace itself (a shipped one keeps its registered id), at 1 its
    ``--hide-map`` map (``<name>-Hidden``), in between ``<name>-u<percent>s<seed>``; the
    spec's ``unknown_fraction`` records the fraction.

    Raises:
        BenchInputError: if two of the maps get one name (a file already named as another's
            partial map).
    """
    out = []
    for fraction in fractions:
        for spec in specs:
            ws = spec.workspace.with_unknown(fraction, seed)
            out.append(
                WorkspaceSpec(
                    key=ws.name,
                    workspace=ws,
                    shipped=spec.shipped and ws is spec.workspace,
                    unknown_fraction=fraction,
                )
            )
    duplicates = repeated_keys(out)
    if duplicates:
        raise BenchInputError(
            f"--unknown-fraction: workspace name(s) {', '.join(duplicates)} would stand for "
            f"two maps (a file is named like another's partial map); rename the file"
        )
    return out


def make_env(spec: WorkspaceSpec) -> gym.Env:
    """The env of a workspace with the package's default settings (start jitter, sensor)."""
    from hvff_gym.envs import CUSTOM_ENV_ID, env_id

    if spec.env_id is not None:
        return gym.make(spec.env_id, **dict(spec.env_kwargs))
    if spec.shipped:
        return gym.make(env_id(spec.key))
    return gym.make(CUSTOM_ENV_ID, workspace=spec.workspace)


# ------------------------------------------------------------------------------ policies


def models_dir() -> Path:
    """Where the shipped learned policies (:data:`SHIPPED_LEARNED`) are read from:
    ``$HVFF_GYM_MODELS``, else the repository's ``baselines/models`` beside the
    ``hvff_gym`` package (a clone or an editable install; a wheel does not carry the
    models)."""
    override = os.environ.get(MODELS_DIR_ENV)
    if override:
        return Path(override)
    return SHIPPED_MODELS_DIR


def shipped_model_path(policy: str, workspace_name: str | None = None) -> Path:
    """The ``model.zip`` of ``ppo`` (for ``workspace_name``), ``ppo-general`` or an
    imitation student (:data:`IL_STUDENTS`)."""
    if policy in IL_STUDENTS:
        return models_dir() / IL_STUDENTS[policy] / "model.zip"
    if policy == PPO_GENERALIST:
        env = _GENERALIST_ENV_ID
    elif policy == PPO_SPECIALIST:
        if workspace_name is None:
            raise ValueError("the ppo specialist needs a workspace name")
        # PPO reads only its sensors and the goal, never the map: a --hide-map or
        # --unknown-fraction workspace is the same task to it, so it uses the specialist of
        # the workspace it was made from.
        env = f"HVFF-{base_name(workspace_name)}-v0"
    else:
        raise ValueError(f"not a shipped learned policy: {policy!r}; use one of {SHIPPED_LEARNED}")
    return models_dir() / "ppo" / env / "model.zip"


def specialist_workspaces() -> list[str]:
    """The workspaces that have a shipped PPO specialist, sorted."""
    root = models_dir() / "ppo"
    if not root.is_dir():
        return []
    names = []
    for d in root.iterdir():
        if (
            (d / "model.zip").is_file()
            and d.name.startswith("HVFF-")
            and d.name.endswith("-v0")
            and d.name != _GENERALIST_ENV_ID
        ):
            names.append(d.name[len("HVFF-") : -len("-v0")])
    return sorted(names)


def rl_available() -> bool:
    """Whether stable-baselines3 is importable (the ``rl`` extra)."""
    return importlib.util.find_spec("stable_baselines3") is not None


def shipped_ppo_available() -> bool:
    """Whether ``ppo`` and ``ppo-general`` can run: SB3 installed and the models present."""
    return (
        rl_available()
        and shipped_model_path(PPO_GENERALIST).is_file()
        and bool(specialist_workspaces())
    )


def shipped_il_available(policy: str = IL_GENERALIST) -> bool:
    """Whether the imitation student ``policy`` (``il-general`` by default; one of
    :data:`IL_STUDENTS`) can run: SB3 installed, its model and layout present."""
    model = shipped_model_path(policy)
    return rl_available() and model.is_file() and model.with_name(OBSERVATION_FILE).is_file()


def il_sensors_dir() -> Path:
    """The folder of ``il-sensors``' ``model.pt`` and ``architecture.json``."""
    return models_dir() / IL_SENSORS


def shipped_il_sensors_available() -> bool:
    """Whether ``il-sensors`` can run: torch installed, its weights and architecture present."""
    from hvff_gym.policies.learned import ARCHITECTURE_FILE, WEIGHTS_FILE

    folder = il_sensors_dir()
    return (
        importlib.util.find_spec("torch") is not None
        and (folder / WEIGHTS_FILE).is_file()
        and (folder / ARCHITECTURE_FILE).is_file()
    )


def missing_specialists(workspaces: list[WorkspaceSpec]) -> list[str]:
    """The workspaces (their keys) for which no ``ppo`` specialist is shipped."""
    return [w.key for w in workspaces if not shipped_model_path(PPO_SPECIALIST, w.key).is_file()]


def check_policy_workspaces(policies: list[str], workspaces: list[WorkspaceSpec]) -> None:
    """Check that each ``ppo`` specialist exists for every workspace it will run on, and
    that every model file a learned policy will load may be loaded (:func:`check_models`).

    Raises:
        BenchInputError: naming the workspaces without a specialist and those with one, or
            the model file that may not be loaded and why.
    """
    if PPO_SPECIALIST in policies:
        _check_specialists(workspaces)
    check_models(policies, workspaces)


def check_models(policies: list[str], workspaces: list[WorkspaceSpec]) -> None:
    """Check, before anything runs, each model file the policies load on the workspaces:
    shipped (the manifest's bytes), or accepted (``--trust-models``), as
    :func:`hvff_gym.policies.model_files.check_file` decides; an accepted one warns here.

    Raises:
        BenchInputError: with :class:`~hvff_gym.policies.model_files.ModelFileError`'s
            message (the file, its sha256, and the flag or the fix).
    """
    seen: set[Path] = set()
    for policy in policies:
        for spec in workspaces:
            files = model_files(policy, spec.key)
            if files is None:
                break
            layout = observation_file(policy)
            for path in (*files, layout):
                if path is None or path in seen or not path.is_file():
                    continue
                seen.add(path)
                try:
                    check_file(path, runs_code=path.suffix != ".json")
                except ModelFileError as exc:
                    raise BenchInputError(f"policy '{policy}': {exc}") from None


def _check_specialists(workspaces: list[WorkspaceSpec]) -> None:
    missing = missing_specialists(workspaces)
    if missing:
        have = specialist_workspaces()
        raise BenchInputError(
            f"policy 'ppo' has no shipped specialist for workspace(s) {', '.join(missing)} "
            f"(looked in {models_dir() / 'ppo'}); specialists exist for "
            f"{', '.join(have) or 'none'}; use ppo-general, or train one with "
            f"python -m baselines.train --env HVFF-<name>-v0"
        )


def model_files(policy: str, workspace_name: str) -> tuple[Path, Path | None] | None:
    """The model file and the ``VecNormalize`` statistics (or None) that ``policy`` loads on
    ``workspace_name``; None for a policy that is not a saved model (``il-general``'s
    layout is :func:`observation_file`)."""
    if policy in IL_STUDENTS:
        return shipped_model_path(policy), None
    if policy == IL_SENSORS:
        from hvff_gym.policies.learned import WEIGHTS_FILE

        return il_sensors_dir() / WEIGHTS_FILE, None
    if policy in SHIPPED_PPO:
        model = shipped_model_path(policy, workspace_name)
    elif policy.startswith(PPO_PREFIX):
        model = Path(policy[len(PPO_PREFIX) :])
    else:
        return None
    return model, vecnormalize_beside(model)


def observation_file(policy: str) -> Path | None:
    """The ``observation.json`` (the student's observation layout) that ``policy`` reads
    beside its model: an imitation student's (:data:`IL_STUDENTS`); None for every other
    policy."""
    if policy not in IL_STUDENTS:
        return None
    return shipped_model_path(policy).with_name(OBSERVATION_FILE)


def _import_class(spec: str) -> type:
    module_name, _, attr = spec.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise BenchInputError(
            f"policy '{spec}': cannot import module '{module_name}' ({exc}); "
            f"check that it is on PYTHONPATH"
        ) from None
    cls = getattr(module, attr, None)
    if not isinstance(cls, type):
        raise BenchInputError(f"policy '{spec}': module '{module_name}' has no class '{attr}'")
    if not (callable(getattr(cls, "reset", None)) and callable(getattr(cls, "act", None))):
        raise BenchInputError(
            f"policy '{spec}': class '{attr}' needs reset(obs, info, *, "
            f"seed=None) and act(obs, info) methods"
        )
    return cls


def validate_policy(spec: str) -> None:
    """Check a policy spec without building anything heavy (SB3 is not imported).

    Raises:
        BenchInputError: unknown name (with "did you mean"), missing model file, bad plugin.
    """
    if spec in SCRIPTED_POLICIES:
        return
    if spec == IL_SENSORS:
        if importlib.util.find_spec("torch") is None:
            raise BenchInputError(
                f"policy '{spec}' needs torch: pip install torch==2.13.0 (the CPU build), "
                f"or the rl extra"
            )
        if not shipped_il_sensors_available():
            raise BenchInputError(
                f"policy '{spec}': no model.pt and architecture.json in {il_sensors_dir()}; "
                f"set {MODELS_DIR_ENV} to the folder holding il-sensors/"
            )
        return
    if spec in SHIPPED_LEARNED:
        if not rl_available():
            raise BenchInputError(
                f"policy '{spec}' needs stable-baselines3: pip install "
                f"'hvff_gym[rl]' (and torch==2.13.0 first for the CPU wheel)"
            )
        if spec == PPO_GENERALIST and not shipped_model_path(spec).is_file():
            raise BenchInputError(
                f"policy '{spec}': no model at {shipped_model_path(spec)}; "
                f"set {MODELS_DIR_ENV} to the folder holding ppo/"
            )
        if spec in IL_STUDENTS:
            model = shipped_model_path(spec)
            if not model.is_file():
                raise BenchInputError(
                    f"policy '{spec}': no model at {model}; set {MODELS_DIR_ENV} to the "
                    f"folder holding {IL_STUDENTS[spec].split('/')[0]}/"
                )
            if not model.with_name(OBSERVATION_FILE).is_file():
                raise BenchInputError(
                    f"policy '{spec}': no {OBSERVATION_FILE} beside {model} (the student's "
                    f"observation layout, written with the model); ship the run folder "
                    f"whole (python -m baselines.imitation ship)"
                )
        return
    if spec.startswith(PPO_PREFIX):
        path = Path(spec[len(PPO_PREFIX) :])
        if not path.is_file():
            raise BenchInputError(
                f"policy '{spec}': no model file '{path}'; give the .zip written by PPO.save"
            )
        return
    if ":" in spec:
        try:
            declared_track(_import_class(spec))
        except ValueError as exc:
            if isinstance(exc, BenchInputError):
                raise
            raise BenchInputError(f"policy '{spec}': {exc}") from None
        return
    names = sorted(SCRIPTED_POLICIES) + list(SHIPPED_LEARNED) + list(SENSORS_ONLY_LEARNED)
    raise BenchInputError(
        f"unknown policy '{spec}';{did_you_mean(spec, names)} valid names: "
        f"{', '.join(names)}, ppo:<model.zip> or <module>:<Class>"
    )


def make_policy(spec: str, env: gym.Env) -> Policy:
    """Build the policy named by ``spec`` for ``env`` (see the module docstring)."""
    validate_policy(spec)
    if spec in SCRIPTED_POLICIES:
        return SCRIPTED_POLICIES[spec].from_env(env)
    unwrapped: Any = env.unwrapped
    if spec in IL_STUDENTS:
        return _student_class(spec).load(shipped_model_path(spec), env)
    if spec == IL_SENSORS:
        return RecurrentStudentPolicy.load(il_sensors_dir(), env)
    files = model_files(spec, unwrapped.workspace.name)
    if files is not None:
        model, stats = files
        return SB3Policy(str(model), None if stats is None else str(stats))
    cls: Any = _import_class(spec)
    if callable(getattr(cls, "from_env", None)):
        return cls.from_env(env)
    return cls(unwrapped.known_map)


# ------------------------------------------------------------------------------ tracks


def policy_class(spec: str) -> type | None:
    """The class that ``spec`` builds (a plugin's is imported), None for an unknown name.

    Raises:
        BenchInputError: for a plugin that cannot be imported (:func:`validate_policy`).
    """
    if spec in SCRIPTED_POLICIES:
        return SCRIPTED_POLICIES[spec]
    if spec in IL_STUDENTS:
        return _student_class(spec)
    if spec == IL_SENSORS:
        return RecurrentStudentPolicy
    if spec in SHIPPED_PPO or spec.startswith(PPO_PREFIX):
        return SB3Policy
    if ":" in spec:
        return _import_class(spec)
    return None


def policy_track(spec: str) -> Track:
    """What the policy ``spec`` reads and how it plans, as its class declares them
    (:func:`~hvff_gym.policies.base.declared_track`); ``unknown`` for a class that
    declares nothing, and for a spec that names no class this process can import.

    Raises:
        ValueError: for a class that declares a value outside the vocabulary.
    """
    try:
        cls = policy_class(spec)
    except BenchInputError:
        cls = None
    if cls is None:
        return Track(information=UNKNOWN, planner=UNKNOWN)
    return declared_track(cls)


def order_by_track(policies: list[str]) -> list[str]:
    """``policies`` grouped by information track, in the order of
    :data:`~hvff_gym.policies.base.TRACK_ORDER` (sensors, known-map, full-map, unknown),
    each group in the given order."""
    rank = {track: k for k, track in enumerate(TRACK_ORDER)}
    return sorted(policies, key=lambda p: rank[policy_track(p).information])
