"""Ablation of hvff's extensions and of the paper's parts: which one each workspace needs.

    python benchmarks/ablation_hvff.py [--trials 5] [--workspaces SPSet01,...] [--jobs 2]
    python benchmarks/ablation_hvff.py --procedural N [--procedural-seed S]
        [--families convex,...] [--difficulty 1.0] [--trials 1] [--jobs 2]
    python benchmarks/ablation_hvff.py --count C [--seed S] [--families ...]
    python benchmarks/ablation_hvff.py --variants "hvff,hvff -vo" ...  (some rows only)

Runs ``hvff-literal`` and ``hvff`` with parts switched off on Table 2's workspaces (the
default; trial ``k`` is ``reset(seed=k)`` with the default start jitter, as ``hvff-bench``),
on ``--procedural N`` family maps drawn as ``hvff-bench --procedural N`` draws them (the
families in turn, map ``i`` with seed ``S + i``; seeds >= 10**6 are the held-out split), or
on ``--count C`` maps of every family (seeds ``S .. S + C - 1``, the earlier mode). It
prints one Markdown row per variant: the success rate [%] per workspace (or family) and
over all episodes, the stall re-plans per episode, and in how many episodes the grid-path
fallback steered at least one step (``fallback_steps > 0``), from the policies'
``episode_counters``.

The variants: ``hvff-literal`` (the paper's greedy virtual-goal chain, Section 4.1.4.2) with
and without its virtual obstacle (Section 4.1.2.2, Step 5; ``HVFFParams.virtual_obstacle``);
``hvff`` with all its extensions (:class:`hvff_gym.policies.HVFFExtensions`), with the
greedy chain instead of the shortest one (``-shortest_chain``), without the grid-path
fallback (``-grid_fallback``), without both, and without the virtual obstacle (``-vo``);
``none`` (every extension off: the greedy chain, legs at the graded margins, T_nso's
literal reading) with one extension only (``+x``); and ``hvff`` without one (``-x``).
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import gymnasium as gym

from hvff_gym.bench import TABLE2_WORKSPACES
from hvff_gym.bench.families import (
    DEFAULT_FAMILIES,
    DRAWS,
    family_of,
    family_workspace,
    procedural_workspaces,
)
from hvff_gym.bench.runner import pool_context
from hvff_gym.envs import env_id
from hvff_gym.policies import HVFFExtensions, HVFFLiteralPolicy, HVFFParams, HVFFPolicy
from hvff_gym.policies.rollout import rollout

SWITCHES = ("survey", "recheck", "safe_vo", "tnso", "shortest_chain", "grid_fallback")
"""The boolean fields of :class:`HVFFExtensions`, the extensions beyond the paper."""

VARIANTS: tuple[str, ...] = (
    "hvff-literal",
    "hvff-literal -vo",
    "hvff",
    "hvff -shortest_chain",
    "hvff -grid_fallback",
    "hvff -shortest_chain -grid_fallback",
    "hvff -vo",
    "none",
    *(f"+{k}" for k in SWITCHES),
    *(f"-{k}" for k in SWITCHES[:4]),
)
"""Rows: see the module docstring (``-shortest_chain`` and ``-grid_fallback`` appear once,
among the ``hvff`` rows)."""


def make_policy(variant: str, env: gym.Env) -> HVFFLiteralPolicy:
    """The policy of a variant name (see :data:`VARIANTS`), built from ``env``'s map."""
    words = variant.split()
    head, offs = words[0], [w[1:] for w in words[1:] if w.startswith("-")]
    params = HVFFParams(virtual_obstacle="vo" not in offs)
    if head == "hvff-literal":
        return HVFFLiteralPolicy.from_env(env, params=params)
    ext = HVFFExtensions()
    if head == "none" or head.startswith("+"):
        ext = dataclasses.replace(ext, **{k: k == head[1:] for k in SWITCHES})
    elif head.startswith("-"):
        offs.append(head[1:])
    elif head != "hvff":
        raise ValueError(f"unknown variant {variant!r}; valid: {', '.join(VARIANTS)}")
    ext = dataclasses.replace(ext, **{k: False for k in offs if k != "vo"})
    return HVFFPolicy.from_env(env, params=params, extensions=ext)


@dataclass(frozen=True)
class Job:
    """One variant's trials on one workspace."""

    column: str  # the workspace name, or the family
    workspace: str  # a shipped name, or "<family>:<seed>"
    difficulty: float
    variant: str
    trials: int


@dataclass(frozen=True)
class Outcome:
    """One episode's result and counters."""

    column: str
    variant: str
    success: bool
    stalls: int
    fallback_steps: int


def _env(job: Job) -> gym.Env:
    if ":" in job.workspace:
        family, seed = job.workspace.split(":")
        ws = family_workspace(family, int(seed), job.difficulty)
        return gym.make("HVFF-Custom-v0", workspace=ws)
    return gym.make(env_id(job.workspace))


def run(job: Job) -> list[Outcome]:
    """The job's episodes, trial ``k`` from ``reset(seed=k)``."""
    env = _env(job)
    policy = make_policy(job.variant, env)
    out = []
    for k in range(job.trials):
        result = rollout(env, policy, seed=k, record=False)
        c = policy.episode_counters()
        out.append(
            Outcome(
                job.column,
                job.variant,
                result.outcome == "success",
                c["stalls"],
                c["fallback_steps"],
            )
        )
    env.close()
    return out


CHAIN_ROWS: tuple[str, ...] = VARIANTS[:7]
"""The rows of the paper's parts and the named extensions: the greedy chain with and without
the virtual obstacle, and ``hvff`` with and without the shortest chain, the grid-path fallback
and the virtual obstacle (``--variants chain``)."""


def parse_variants(text: str | None) -> tuple[str, ...]:
    """``--variants``: None (every row), ``"chain"`` (:data:`CHAIN_ROWS`) or comma-separated
    names from :data:`VARIANTS`, kept in the table's order.

    Raises:
        ValueError: naming the unknown variant and the valid ones.
    """
    if text is None:
        return VARIANTS
    if text.strip() == "chain":
        return CHAIN_ROWS
    names = [" ".join(v.split()) for v in text.split(",") if v.strip()]
    unknown = [v for v in names if v not in VARIANTS]
    if unknown or not names:
        raise ValueError(
            f"--variants: unknown variant {unknown[0] if unknown else text!r}; valid: 'chain' "
            f"or comma-separated names from {', '.join(VARIANTS)}"
        )
    return tuple(v for v in VARIANTS if v in names)


def procedural_families(text: str | None) -> list[str]:
    """``--families`` for ``--procedural``, or ``hvff-bench --procedural``'s default families
    (the partial ones, ``unknown-clutter`` and ``unknown-trap``, only when named: added to
    the default they would change which maps "three of each family" draws)."""
    return text.split(",") if text else list(DEFAULT_FAMILIES)


def table(
    outcomes: Sequence[Outcome], columns: Sequence[str], variants: Sequence[str] = VARIANTS
) -> list[str]:
    """The Markdown rows (``variants``, in that order): success [%] per column and over all,
    stalls per episode, and the episodes in which the grid-path fallback steered."""
    lines = [
        "| variant | " + " | ".join(columns) + " | all | stalls/ep | fallback ep |",
        "|---|" + "---:|" * (len(columns) + 3),
    ]
    for v in variants:
        mine = [o for o in outcomes if o.variant == v]
        cells = []
        for c in columns:
            got = [o.success for o in mine if o.column == c]
            cells.append(f"{100.0 * sum(got) / len(got):.0f}")
        ok = 100.0 * sum(o.success for o in mine) / len(mine)
        stalls = sum(o.stalls for o in mine) / len(mine)
        fell_back = sum(o.fallback_steps > 0 for o in mine)
        lines.append(
            f"| {v} | " + " | ".join(cells) + f" | {ok:.1f} | {stalls:.2f} | {fell_back} |"
        )
    return lines


def main() -> None:
    """Run and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workspaces", default=",".join(TABLE2_WORKSPACES))
    parser.add_argument("--trials", type=int, default=None, help="default 5; 1 on family maps")
    parser.add_argument("--procedural", type=int, default=None, metavar="N")
    parser.add_argument("--procedural-seed", type=int, default=0)
    parser.add_argument("--count", type=int, default=None, metavar="C")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--families", default=None)
    parser.add_argument("--difficulty", type=float, default=1.0)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument(
        "--variants",
        default=None,
        help="'chain' (the first 7 rows) or comma-separated rows (default: every row)",
    )
    args = parser.parse_args()
    try:
        variants = parse_variants(args.variants)
    except ValueError as exc:
        parser.error(str(exc))
    if args.procedural is not None and args.count is not None:
        parser.error("--procedural and --count draw family maps two ways: give one")
    family_maps = args.procedural is not None or args.count is not None
    trials = args.trials if args.trials is not None else (1 if family_maps else 5)
    # (column, workspace) pairs: a column is a workspace or a family
    if args.procedural is not None:
        fams = procedural_families(args.families)
        maps = procedural_workspaces(args.procedural, fams, args.procedural_seed, args.difficulty)
        drawn = [family_of(ws.name) for ws in maps]
        places = [(fam, f"{fam}:{seed}") for fam, seed in drawn]
        columns = list(dict.fromkeys(fam for fam, _ in places))
        what = (
            f"{args.procedural} family maps (hvff-bench --procedural {args.procedural} "
            f"--procedural-seed {args.procedural_seed}), difficulty {args.difficulty:g}"
        )
    elif args.count is not None:
        fams = args.families.split(",") if args.families else list(DRAWS)
        places = [(f, f"{f}:{s}") for f in fams for s in range(args.seed, args.seed + args.count)]
        columns = fams
        what = (
            f"{args.count} maps of every family, seeds {args.seed}..{args.seed + args.count - 1}"
            f", difficulty {args.difficulty:g}"
        )
    else:
        names = args.workspaces.split(",")
        places = [(n, n) for n in names]
        columns = names
        what = "Table 2's workspaces"
    jobs = [Job(c, w, args.difficulty, v, trials) for c, w in places for v in variants]
    with ProcessPoolExecutor(args.jobs, mp_context=pool_context()) as pool:
        outcomes = [o for batch in pool.map(run, jobs) for o in batch]
    print(
        f"Success [%] on {what}, {trials} trial(s) each (trial k = reset(seed=k)); 'all' over "
        f"every episode; stalls/ep: stall re-plans per episode; fallback ep: episodes in "
        f"which the grid-path fallback steered.\n"
    )
    print("\n".join(table(outcomes, columns, variants)))


if __name__ == "__main__":
    main()
