"""Episode step limits: the defaults, and the one limit an env runs with (imports no physics).

Every env truncates on its own counter, ``env.unwrapped.max_episode_steps``; there is exactly
one limit per env, and it is decided once, when the env is built:

- constructed directly (``NavigationEnv(...)``, ``RandomNavigationEnv(...)``): the
  ``max_episode_steps`` argument, or the default for the workspace
  (:func:`default_max_episode_steps`) or the procedural field (:func:`random_max_episode_steps`);
- through ``gym.make(id)``: the registered spec's limit where it has one (the shipped
  workspaces), else the env's default (``HVFF-Custom-v0``, ``HVFF-Random-v0``, whose defaults
  depend on the workspace and field passed to ``gym.make``);
- through ``gym.make(id, max_episode_steps=N)``: exactly N, above or below the default;
- through ``gym.make(id, episode={"max_episode_steps": N})``: exactly N as well (the
  registered ``TimeLimit`` is set to N); giving both, with different values, raises.

Gymnasium's ``make`` hands ``max_episode_steps`` to its ``TimeLimit`` wrapper and never to the
env. Every HVFF id therefore registers :class:`SyncStepLimit` as an additional wrapper, which
``make`` applies last: it copies the ``TimeLimit``'s limit, if any, into the env, and reports
the env's limit in ``env.spec.max_episode_steps``. Env and ``TimeLimit`` then truncate on the
same step.
"""

from __future__ import annotations

import math
from copy import deepcopy
from typing import TYPE_CHECKING, Any

import gymnasium as gym
from gymnasium.envs.registration import EnvSpec, WrapperSpec
from gymnasium.wrappers import TimeLimit

from hvff_gym.envs.unwrap import unwrap
from hvff_gym.sim.config import DriveConfig
from hvff_gym.workspace import Workspace

if TYPE_CHECKING:
    from hvff_gym.workspace.procedural import ProceduralParams

EPISODE_SPEED_MPS = 0.25
"""Speed used to size the step limit: half the default v_max, a realistic average [m/s]."""
EPISODE_PATH_FACTOR = 3.0
"""The step limit fits a path this many times the start-goal distance (or field diagonal)."""


def _steps_for(distance_m: float, drive: DriveConfig | None) -> int:
    """Control steps for ``EPISODE_PATH_FACTOR * distance_m`` at ``EPISODE_SPEED_MPS``,
    rounded up to a multiple of 100."""
    drive = drive if drive is not None else DriveConfig()
    steps = EPISODE_PATH_FACTOR * distance_m / (EPISODE_SPEED_MPS * drive.control_dt_s)
    return int(math.ceil(steps / 100.0) * 100)


def default_max_episode_steps(workspace: Workspace, drive: DriveConfig | None = None) -> int:
    """Step limit that fits a path 3x the start-goal distance at half the default v_max.

    Rounded up to a multiple of 100 steps (1,600 for SPSet08).
    """
    return _steps_for(
        math.hypot(workspace.goal.x - workspace.start.x, workspace.goal.y - workspace.start.y),
        drive,
    )


def random_max_episode_steps(
    params: ProceduralParams | None = None, drive: DriveConfig | None = None
) -> int:
    """Step limit of ``HVFF-Random-v0``: a path 3x the field diagonal at 0.25 m/s.

    Rounded up to a multiple of 100 steps (2,800 for the default 16 x 16 m field, 6,800 for
    40 x 40 m). Fixed per field size, not per workspace, so that every episode has the same
    limit.
    """
    from hvff_gym.workspace.procedural import ProceduralParams

    params = params if params is not None else ProceduralParams()
    return _steps_for(math.hypot(*params.size_m), drive)


def check_max_episode_steps(value: Any) -> int:
    """``value`` as a step limit: an int (numpy ints too, never a bool) ``>= 1``.

    Raises:
        ValueError: for anything else, naming the value.
    """
    from hvff_gym._config import is_int

    if not is_int(value) or value < 1:
        raise ValueError(
            f"max_episode_steps must be an int >= 1 or None (the default), got {value!r}"
        )
    return int(value)


class SyncStepLimit(gym.Wrapper[Any, Any, Any, Any], gym.utils.RecordConstructorArgs):
    """Make the ``TimeLimit`` below (``gym.make``'s ``max_episode_steps``) the env's own limit.

    Registered for every HVFF id as an additional wrapper, so ``gym.make`` puts it on top of
    the stack, above any ``TimeLimit``. It does nothing per step. See the module notes.

    Args:
        env: The wrapped stack; its ``unwrapped`` env must be a ``NavigationEnv`` (see
            :func:`~hvff_gym.envs.unwrap.unwrap`).
    """

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)
        time_limits: list[TimeLimit[Any, Any]] = []
        layer: Any = env
        while isinstance(layer, gym.Wrapper):
            if isinstance(layer, TimeLimit):
                time_limits.append(layer)
            layer = layer.env
        if not time_limits:
            return
        # Gymnasium keeps the limit private but has named it so since gym 0.x.
        limit = check_max_episode_steps(min(t._max_episode_steps for t in time_limits))
        inner = unwrap(env)
        if not inner.step_limit_given or inner.max_episode_steps == limit:
            inner.max_episode_steps = limit
            return
        # The env was given its own limit (episode={"max_episode_steps": K}): it holds over
        # the registered one, unless gym.make's max_episode_steps= asked for another as well.
        spec = inner.spec
        registered = gym.spec(spec.id).max_episode_steps if spec is not None else None
        if limit != registered:
            raise ValueError(
                f"{spec.id if spec else 'env'}: gym.make(..., max_episode_steps={limit}) and "
                f"a step limit of {inner.max_episode_steps} in episode= are both given; "
                f"give it once"
            )
        for time_limit in time_limits:
            time_limit._max_episode_steps = inner.max_episode_steps

    # Read-only, as gym.Wrapper.spec itself (whose override mypy does not see).
    @property
    def spec(self) -> EnvSpec | None:  # type: ignore[override]
        """The stack's spec with ``max_episode_steps`` the env's limit, the one in force."""
        spec = super().spec
        if spec is not None:
            limit = unwrap(self.env).max_episode_steps
            if spec.max_episode_steps != limit:
                spec = deepcopy(spec)
                spec.max_episode_steps = limit
                self._cached_spec = spec
        return spec


SYNC_STEP_LIMIT = WrapperSpec(
    name="SyncStepLimit", entry_point="hvff_gym.envs.limits:SyncStepLimit", kwargs={}
)
"""How registration names :class:`SyncStepLimit` (``register(additional_wrappers=...)``)."""


class SingleEnvWrappers(tuple[WrapperSpec, ...]):
    """A spec's ``additional_wrappers`` for ``gym.make`` only, not for a ``vector_entry_point``.

    ``gym.make_vec(..., vectorization_mode="vector_entry_point")`` refuses a spec with
    additional wrappers (it cannot put single-env wrappers on a ``VectorEnv``) and tests that
    with ``len(spec.additional_wrappers) > 0``. The batched env needs no
    :class:`SyncStepLimit`: ``make_vec`` hands it ``max_episode_steps`` itself. So this tuple
    reports a length of 0 to that test, while ``gym.make`` (which slices and iterates it)
    applies every wrapper it holds; truthiness and ``repr`` are a plain tuple's. Measured
    with Gymnasium 1.4 (``tests/envs/test_registry_sweep.py`` makes every id both ways).
    """

    __slots__ = ()

    def __len__(self) -> int:
        return 0

    def __bool__(self) -> bool:
        return tuple.__len__(self) > 0


SYNC_STEP_LIMIT_WRAPPERS = SingleEnvWrappers((SYNC_STEP_LIMIT,))
"""``additional_wrappers`` of every HVFF id: :class:`SyncStepLimit`, for ``gym.make`` only."""
