"""``unwrap(env)``: the :class:`~hvff_gym.envs.navigation.NavigationEnv` under any wrappers, typed.

``env.unwrapped`` is typed ``gym.Env``, so reading ``known_map`` or ``workspace`` from it
needed a ``# type: ignore``; :func:`unwrap` checks the type once and returns the env as what
it is. Importing this module imports neither pymunk nor pygame.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from hvff_gym.envs.navigation import NavigationEnv


def unwrap(env: Any) -> NavigationEnv:
    """The navigation env inside ``env`` (itself, or ``env.unwrapped`` through wrappers).

    Raises:
        TypeError: if it is not a :class:`~hvff_gym.envs.navigation.NavigationEnv` (or a
            subclass, e.g. ``HVFF-Random-v0``'s), naming what it is.
    """
    from hvff_gym.envs.navigation import NavigationEnv

    inner = getattr(env, "unwrapped", env)
    if not isinstance(inner, NavigationEnv):
        raise TypeError(
            f"unwrap() needs an HVFF navigation env (gym.make('HVFF-...-v0'), "
            f"wrapped or not), got {type(env).__name__} around "
            f"{type(inner).__name__}"
        )
    return inner
