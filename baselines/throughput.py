"""Print the stepping throughput of DummyVecEnv and SubprocVecEnv on hvff_gym envs.

```sh
python -m baselines.throughput [--env HVFF-SPSet08-v0 HVFF-Random-v0] [--n-envs 8] \\
    [--steps 20000]
```

Steps the vectorised envs (``baselines.train.make_vec_env``, so with ``VecMonitor``) with
uniform random actions and prints env steps per second (all envs together); ``--steps`` is
the total over all envs. No policy is involved: this is the ceiling the env sets on training.
Each env is built as training builds it: with the ``env_kwargs`` and ``env_wrapper`` of its
entry in ``baselines/hyperparams/ppo.yml`` (the geodesic reward, exploring starts), or
bare with ``--bare``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence

import numpy as np

from baselines.train import VecKind, load_hyperparams, make_vec_env

DEFAULT_N_ENVS = 8
"""Envs per VecEnv when ``--n-envs`` is not given (as many as ``ppo.yml`` trains with)."""


def measure(
    env_id: str, vec: VecKind, n_envs: int, steps: int, seed: int = 0, bare: bool = False
) -> float:
    """Env steps per second of ``n_envs`` copies of ``env_id`` under ``vec``."""
    params = {} if bare else load_hyperparams(env_id)
    venv = make_vec_env(
        env_id, n_envs, seed, params.get("env_kwargs"), vec, env_wrapper=params.get("env_wrapper")
    )
    try:
        venv.reset()
        rng = np.random.default_rng(seed)
        n_calls = max(steps // n_envs, 1)
        actions = rng.uniform(-1.0, 1.0, (n_calls, n_envs, 2)).astype(np.float32)
        start = time.perf_counter()
        for a in actions:
            venv.step(a)
        return n_calls * n_envs / (time.perf_counter() - start)
    finally:
        venv.close()


def main(argv: Sequence[str] | None = None) -> None:
    """Measure and print a table."""
    p = argparse.ArgumentParser(prog="python -m baselines.throughput")
    p.add_argument("--env", nargs="+", default=["HVFF-SPSet08-v0", "HVFF-Random-v0"])
    p.add_argument("--n-envs", type=int, default=DEFAULT_N_ENVS)
    p.add_argument("--steps", type=int, default=20_000)
    p.add_argument("--bare", action="store_true", help="default env settings, not ppo.yml's")
    args = p.parse_args(argv)
    print(
        f"| env | DummyVecEnv [steps/s] | SubprocVecEnv [steps/s] |  ({args.n_envs} envs, "
        f"{args.steps} steps)"
    )
    print("|---|---|---|")
    for env_id in args.env:
        dummy = measure(env_id, "dummy", args.n_envs, args.steps, bare=args.bare)
        sub = measure(env_id, "subproc", args.n_envs, args.steps, bare=args.bare)
        print(f"| {env_id} | {dummy:,.0f} | {sub:,.0f} |", flush=True)


if __name__ == "__main__":
    main()
