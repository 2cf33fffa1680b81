"""Fixtures for the whole suite, and one thread per pytest-xdist worker."""

from __future__ import annotations

import os
from collections.abc import Iterator

import gymnasium
import gymnasium.envs.registration
import gymnasium.wrappers
import gymnasium.wrappers.common
import pytest

_MISSING = object()

XDIST_THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "MKL_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "NUMEXPR_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMBA_NUM_THREADS",
)
"""Set to 1 in each worker of ``pytest -n N`` (``make test``): N workers share N cores, so a
worker's torch, BLAS or numba thread pool of its own would oversubscribe them. Set here, in the
first conftest a worker imports, before any test module imports torch or numba; the children
a test starts (subprocesses, the benchmark's pool, Ray) inherit it."""

if int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")) > 1:
    for _name in XDIST_THREAD_VARIABLES:
        os.environ[_name] = "1"


@pytest.fixture(autouse=True)
def _gymnasium_time_limit_unpatched() -> Iterator[None]:
    """Put Gymnasium's ``TimeLimit`` back after every test.

    Importing rl_zoo3 (``tests/baselines/test_rl_zoo.py``, ``baselines.enjoy``) runs its
    ``gym_patches``, which replace ``gymnasium.wrappers.TimeLimit`` process-wide with a
    subclass that adds ``info["TimeLimit.truncated"]``; every later ``gym.make`` in the same
    process would then carry that key (the vector env's equivalence test saw it).
    """
    places = (gymnasium.wrappers, gymnasium.wrappers.common, gymnasium.envs.registration)
    saved = [getattr(module, "TimeLimit", _MISSING) for module in places]
    yield
    for module, value in zip(places, saved, strict=True):
        if value is _MISSING:
            if hasattr(module, "TimeLimit"):
                delattr(module, "TimeLimit")
        else:
            setattr(module, "TimeLimit", value)  # noqa: B010 - the name is the point


TRUST_MODELS_ENV = "HVFF_GYM_TRUST_MODELS"  # hvff_gym.policies.model_files.TRUST_MODELS_ENV


@pytest.fixture(autouse=True)
def _models_not_trusted(monkeypatch: pytest.MonkeyPatch) -> None:
    """No test inherits ``HVFF_GYM_TRUST_MODELS`` from the shell, nor from an earlier test
    (``hvff-bench --trust-models`` sets it in ``os.environ``; the undo removes it): a test
    that loads a model it trained asks for :func:`trusted_models`."""
    monkeypatch.setenv(TRUST_MODELS_ENV, "0")


@pytest.fixture
def trusted_models(monkeypatch: pytest.MonkeyPatch) -> None:
    """Accept model files that are not shipped (``HVFF_GYM_TRUST_MODELS=1``): for the tests
    that load the models they trained."""
    monkeypatch.setenv(TRUST_MODELS_ENV, "1")
