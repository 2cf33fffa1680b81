"""The student as a benchmark plugin; what it observes lives in the package.

:class:`~hvff_gym.policies.learned.StudentObservation` (the env's observation, optionally
the known-map windows of :class:`hvff_gym.envs.observations.KnownMapFeatures`, optionally
a frame stack; saved beside the model as ``observation.json``) and
:class:`~hvff_gym.policies.learned.StudentPolicy` moved to :mod:`hvff_gym.policies.learned`
and are re-exported here, so ``baselines.imitation`` imports them from one place.

``hvff-bench`` runs the shipped student as ``il-general``; any other student (one that
reads the map or stacks frames) as the plugin ``baselines.imitation.student:ILStudent``
(run from the repository root, or with it on ``PYTHONPATH``; the model is
``$HVFF_IL_MODEL``, else the shipped ``baselines/models/il/HVFF-Random-v0/model.zip``). A
student that reads only the env's observation also runs as ``ppo:path/to/model.zip``.
"""

from __future__ import annotations

import os
from pathlib import Path

import gymnasium as gym

from hvff_gym.policies.learned import (
    OBSERVATION_FILE,
    StudentObservation,
    StudentPolicy,
    deterministic_action,
    load_model,
)

__all__ = [
    "MODEL_ENV",
    "OBSERVATION_FILE",
    "SHIPPED_MODEL",
    "ILStudent",
    "StudentObservation",
    "StudentPolicy",
    "deterministic_action",
    "load_model",
]

MODEL_ENV = "HVFF_IL_MODEL"
"""Environment variable naming the model that :class:`ILStudent` loads."""

SHIPPED_MODEL = (
    Path(__file__).resolve().parents[1] / "models" / "il" / "HVFF-Random-v0" / "model.zip"
)
"""The shipped imitation generalist (if one is shipped); ``hvff-bench``'s ``il-general``."""


class ILStudent(StudentPolicy):
    """``hvff-bench`` plugin: ``--policies baselines.imitation.student:ILStudent``.

    Loads ``$HVFF_IL_MODEL`` if set, else :data:`SHIPPED_MODEL`; a model that is not
    shipped needs ``--trust-models`` (:mod:`hvff_gym.policies.model_files`).
    """

    name = "il"
    information = "known-map"
    planner = "global"

    @classmethod
    def from_env(cls, env: gym.Env) -> ILStudent:
        """The student for ``env``."""
        path = os.environ.get(MODEL_ENV) or str(SHIPPED_MODEL)
        if not Path(path).is_file():
            raise FileNotFoundError(
                f"ILStudent: no model at {path}; set {MODEL_ENV} to a student's model.zip"
            )
        return cls(load_model(path), StudentObservation.beside(path), env)
