"""Ablation of hvff's extensions per trap family: which one each failure class needs.

    python benchmarks/ablation_hvff.py [--seed 0] [--count 20] [--difficulty 1.0]
        [--families convex,...] [--jobs 2]

Runs ``hvff-literal``, ``hvff`` and ``hvff`` with each extension of
:class:`hvff_gym.policies.HVFFExtensions` switched off (one at a time) on ``count`` seeded
maps of every family (trial ``reset(seed=0)``), with none, each alone, all, and all but one,
and prints a Markdown table of the success rate [%] per family and variant. A class needs
an extension if it fails without it (``-x``); it is enough if it succeeds with it alone
(``+x``). With every extension off, ``hvff`` still differs from ``hvff-literal`` in its
chain (legs keep the survey margin) and in T_nso's openings.
"""

from __future__ import annotations

import argparse
import dataclasses
from concurrent.futures import ProcessPoolExecutor

import gymnasium as gym

from hvff_gym.bench.families import DRAWS, family_workspace
from hvff_gym.bench.runner import pool_context
from hvff_gym.policies import HVFFExtensions, HVFFLiteralPolicy, HVFFPolicy
from hvff_gym.policies.rollout import rollout

_SWITCHES = ("survey", "recheck", "safe_vo", "tnso")
VARIANTS: tuple[str, ...] = (
    "hvff-literal",
    "none",
    *(f"+{k}" for k in _SWITCHES),
    "hvff",
    *(f"-{k}" for k in _SWITCHES),
)
"""Columns: the literal reading; hvff with no extension, with one only (``+x``), with all,
and with all but one (``-x``)."""


def _run(job: tuple[str, int, float, str]) -> tuple[str, str, bool]:
    family, seed, difficulty, variant = job
    env = gym.make("HVFF-Custom-v0", workspace=family_workspace(family, seed, difficulty))
    if variant == "hvff-literal":
        policy: HVFFLiteralPolicy = HVFFLiteralPolicy.from_env(env)
    else:
        ext = HVFFExtensions()
        if variant.startswith("-"):
            ext = dataclasses.replace(ext, **{variant[1:]: False})
        elif variant == "none" or variant.startswith("+"):
            ext = dataclasses.replace(ext, **{k: k == variant[1:] for k in _SWITCHES})
        policy = HVFFPolicy.from_env(env, extensions=ext)
    return family, variant, rollout(env, policy, seed=0).outcome == "success"


def main() -> None:
    """Run and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--count", type=int, default=20)
    parser.add_argument("--difficulty", type=float, default=1.0)
    parser.add_argument("--families", default=",".join(DRAWS))
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    families = args.families.split(",")
    jobs = [
        (f, s, args.difficulty, v)
        for f in families
        for s in range(args.seed, args.seed + args.count)
        for v in VARIANTS
    ]
    with ProcessPoolExecutor(args.jobs, mp_context=pool_context()) as pool:
        results = list(pool.map(_run, jobs, chunksize=4))
    print(
        f"Success [%] over seeds {args.seed}..{args.seed + args.count - 1}, difficulty "
        f"{args.difficulty:g}, trial reset(seed=0); '+x' is hvff with extension x only, "
        f"'-x' without it.\n"
    )
    print("| family | " + " | ".join(VARIANTS) + " |")
    print("|---|" + "---:|" * len(VARIANTS))
    for f in families:
        cells = []
        for v in VARIANTS:
            got = [ok for ff, vv, ok in results if ff == f and vv == v]
            cells.append(f"{100.0 * sum(got) / len(got):.0f}")
        print(f"| {f} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
