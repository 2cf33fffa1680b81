"""``hvff-bench``: every policy on every workspace over seeded trials, with a report.

Usage::

    hvff-bench [--workspaces SPSet01,SPSet02,my_room.json] [--policies hvff,vff]
               [--trials 15] [--out results/] [--jobs N] [--seed S]
               [--backend process|ray] [--address ADDR] [--trust-models]
    hvff-bench --procedural N [--difficulty D] [--families a,b,...] [--procedural-seed S]
    hvff-bench ... [--unknown-fraction 0,0.5,1] [--unknown-seed S] | [--hide-map]
    hvff-bench --suite {table2,barn,heldout-v1,partial-v1} [--worlds 0-299:6] [--policies ...]

Defaults: the paper's Table 2 workspaces, :data:`DEFAULT_SCRIPTED` and the shipped learned
policies that can run (:func:`default_policies`), 15 trials, ``results/``,
one process per core, seed 0. ``--backend ray`` runs every episode as a Ray task
(:mod:`hvff_gym.bench.ray_backend`), on a local instance with ``--jobs`` CPUs or on the
cluster at ``--address``; the results are the process pool's.

An episode that raises does not end the run: it is a row with outcome ``error`` and its
traceback in ``episodes.csv``'s ``error`` column, one line on stderr names it, every output
is written, and the exit status is 1. Writes ``episodes.csv``, ``metrics.md``, ``summary.json``,
``table.md`` and then ``figures/`` into ``--out`` (see docs/benchmark.md);
a figure that fails is a warning. The run writes into ``--out/incomplete/`` (``episodes.csv``
a row per finished episode) and, once every output is there, moves them into ``--out``, an
earlier complete run's to ``--out/previous/`` (see :mod:`hvff_gym.bench.outputs`). Ctrl-C or
SIGTERM leaves ``incomplete/`` as it is, ``--out`` and ``previous/`` untouched, prints one
line and exits 130 (143 for SIGTERM).

``--procedural N`` replaces ``--workspaces`` by N seeded maps of the trap families
(:mod:`hvff_gym.bench.families`; map ``i`` is family ``i mod len(families)`` with seed
``S + i``) and adds the robustness summary (success over workspaces, CVaR-10 %, the
failures' families and seeds; :mod:`hvff_gym.bench.robustness`) to ``summary.json`` and
``metrics.md``; no figures are drawn but ``unknown_fraction.png``. ``--families moving``
(or ``moving-<family>``) adds seeded moving obstacles to each map; ``--procedural 200
--procedural-seed 1000000 --families moving`` is 200 held-out moving maps.

``--suite NAME`` runs a versioned suite (:mod:`hvff_gym.bench.suites`): its workspaces,
fractions, trials and seed are fixed (``--workspaces``, ``--procedural``, ``--unknown-*``,
``--hide-map``, ``--trials`` and ``--seed`` are refused beside it); ``summary.json``'s
``config.suite`` records its name, version and task hash. ``--worlds`` picks BARN worlds
for ``--suite barn`` (a subset, recorded as such); that suite adds BARN's metric to
``summary.json`` and ``table.md`` and ``figures/barn_success.png`` instead of a figure per
world.

``--unknown-fraction p1,p2,...`` runs every workspace at every fraction of its known
obstacles marked unknown (the paper's partially known environment;
:meth:`hvff_gym.workspace.Workspace.with_unknown`, seeded by ``--unknown-seed``, default 0):
each fraction is a dimension of the run like a workspace (the maps are named
``<name>-u<percent>s<seed>``, 0 keeps the map and 1 is ``--hide-map``'s), and the outputs
gain the ``unknown_fraction`` column of ``episodes.csv``, a section of ``table.md`` and
``metrics.md``, the ``unknown_fraction`` key of ``summary.json`` and, for more than one
fraction, ``figures/unknown_fraction.png`` (:mod:`hvff_gym.bench.partial`). Without the flag
every output is as before. ``--hide-map`` is ``--unknown-fraction 1``; the two are refused
together.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hvff_gym.bench import TABLE2_WORKSPACES, interrupt
from hvff_gym.bench.families import (
    DEFAULT_FAMILIES,
    FAMILIES,
    HELD_OUT_SEED_MIN,
    PARTIAL_FAMILIES,
)
from hvff_gym.bench.metrics import ERROR_OUTCOME
from hvff_gym.bench.registry import (
    IL_SENSORS,
    IL_STUDENTS,
    PPO_GENERALIST,
    PPO_SPECIALIST,
    BenchInputError,
    WorkspaceSpec,
    check_policy_workspaces,
    check_solvable,
    hide_maps,
    make_env,
    missing_specialists,
    partial_maps,
    resolve_workspaces,
    shipped_il_available,
    shipped_il_sensors_available,
    shipped_ppo_available,
    validate_policy,
)
from hvff_gym.bench.suites import SUITES, Suite, get_suite, parse_worlds, task_hash
from hvff_gym.envs import unwrap
from hvff_gym.policies import SCRIPTED_POLICIES
from hvff_gym.policies.model_files import TRUST_FLAG, TRUST_MODELS_ENV

if TYPE_CHECKING:
    from hvff_gym.bench.metrics import EpisodeRun
    from hvff_gym.bench.outputs import StagedRun

BACKENDS: tuple[str, ...] = ("process", "ray")
"""``--backend`` choices; the same as :data:`hvff_gym.bench.runner.BACKENDS` (not imported
from there, so that ``--help`` stays fast)."""


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def _names(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise argparse.ArgumentTypeError("expected a comma-separated list of names")
    return names


def _fractions(text: str) -> list[float]:
    values = []
    for part in (p.strip() for p in text.split(",")):
        try:
            value = float(part)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected comma-separated numbers in [0, 1], got {part!r}"
            ) from None
        if not 0.0 <= value <= 1.0:
            raise argparse.ArgumentTypeError(
                f"each fraction must be in [0, 1] (0: the map as given, 1: every obstacle "
                f"unknown), got {part}"
            )
        if value in values:
            raise argparse.ArgumentTypeError(f"fraction {part} is given twice")
        values.append(value)
    return values


def _worlds(text: str) -> list[int]:
    try:
        return parse_worlds(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--worlds: ")) from None


def _seed(text: str) -> int:
    value = _int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {value}")
    return value


def _difficulty(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1], got {text!r}") from None
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"must be in [0, 1], got {value}")
    return value


def procedural_specs(
    count: int, families: list[str], seed: int, difficulty: float
) -> list[WorkspaceSpec]:
    """The ``--procedural`` maps as workspace specs (see the module docstring).

    Raises:
        BenchInputError: for an unknown family (listing the valid ones).
    """
    from hvff_gym.bench.families import procedural_workspaces

    unknown = [f for f in families if f not in FAMILIES]
    if unknown:
        raise BenchInputError(
            f"--families: unknown family '{unknown[0]}'; valid: {', '.join(FAMILIES)}"
        )
    try:
        maps = procedural_workspaces(count, families, seed, difficulty)
    except ValueError as exc:
        raise BenchInputError(str(exc)) from None
    return [WorkspaceSpec(key=ws.name, workspace=ws, shipped=False) for ws in maps]


DEFAULT_SCRIPTED: tuple[str, ...] = (
    "vff",
    "vgraph-vff",
    "hvff",
    "hvff-literal",
    "hvff+",
    "oracle",
    "ga-geisler",
    "ga-hermanu",
    "ga-sedighi",
)
"""The scripted policies of the default run (Table 2's reproduction: the paper's method, its
reading, VFF, VFF along the known map's visibility-graph path (the baseline of what HVFF's
trap handling adds), the three GAs and the oracle); ``--policies all`` adds the
local-minimum escapes (``dwa``, ``dwa-global``, ``vfh+``, ``bug2``, ``tangent-bug``, ...)."""

ALL_POLICIES = "all"
"""``--policies all``: every scripted policy, then the shipped learned ones that can run."""


def default_policies(
    workspaces: list[WorkspaceSpec] | None = None, *, every_scripted: bool = False
) -> list[str]:
    """:data:`DEFAULT_SCRIPTED` (every scripted policy with ``every_scripted``), then the
    shipped learned policies that can run here: ``ppo`` (only with a specialist for every
    workspace) and ``ppo-general`` if SB3 and their models are installed, the imitation
    students ``il-general``, ``il-partial-map`` and ``il-sensed`` if SB3 and each one's
    model and layout are, and ``il-sensors`` if torch and its weights are."""
    names = SCRIPTED_POLICIES if every_scripted else DEFAULT_SCRIPTED
    policies = [p for p in names if p in SCRIPTED_POLICIES]
    if shipped_ppo_available():
        if workspaces is None or not missing_specialists(workspaces):
            policies.append(PPO_SPECIALIST)
        policies.append(PPO_GENERALIST)
    policies += [name for name in IL_STUDENTS if shipped_il_available(name)]
    if shipped_il_sensors_available():
        policies.append(IL_SENSORS)
    return policies


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser."""
    parser = argparse.ArgumentParser(
        prog="hvff-bench",
        description="Run policies on workspaces over seeded trials and "
        "write table.md, metrics.md, summary.json, episodes.csv and figures/.",
    )
    parser.add_argument(
        "--suite",
        default=None,
        metavar="NAME",
        help="run a versioned suite: "
        + "; ".join(f"{s.name} ({s.description})" for s in SUITES.values()),
    )
    parser.add_argument(
        "--worlds",
        type=_worlds,
        default=None,
        metavar="I,A-B,A-B:STEP",
        help="with --suite barn: the BARN worlds to run (default 0-299; 0-299:6 is every sixth)",
    )
    parser.add_argument(
        "--workspaces",
        type=_names,
        default=None,
        help="comma-separated shipped names or workspace file paths "
        f"(default: Table 2's {','.join(TABLE2_WORKSPACES)})",
    )
    parser.add_argument(
        "--policies",
        type=_names,
        default=None,
        help="comma-separated scripted names ("
        + ", ".join(SCRIPTED_POLICIES)
        + "), ppo (the shipped specialist of each workspace), ppo-general "
        "(the shipped generalist), ppo:<model.zip> or <module>:<Class> "
        "(default: " + ", ".join(DEFAULT_SCRIPTED) + ", plus ppo, ppo-general, "
        "il-general, il-partial-map, il-sensed and il-sensors when stable-baselines3 "
        "(torch for il-sensors) is installed and the models are present; "
        "ppo only if every workspace has a specialist; 'all': every scripted one "
        "and those)",
    )
    parser.add_argument(
        "--trials",
        type=_positive_int,
        default=None,
        help="trials per (workspace, policy); trial k is reset(seed=S+k) (default 15)",
    )
    parser.add_argument(
        "--out", type=Path, default=Path("results"), help="output folder (default: results/)"
    )
    parser.add_argument(
        "--jobs",
        type=_positive_int,
        default=None,
        help="worker processes, or the CPUs of the local Ray instance (default: the number "
        "of cores; not with --address, where the cluster's CPUs decide)",
    )
    parser.add_argument(
        "--backend",
        choices=BACKENDS,
        default="process",
        help="where the episodes run: a local process pool (default) or Ray tasks "
        "(pip install 'hvff-gym[ray]')",
    )
    parser.add_argument(
        "--address",
        default=None,
        metavar="ADDR",
        help="with --backend ray, the running Ray cluster to use (e.g. auto, or "
        "<head-ip>:6379 as printed by `ray start --head`); default: a local instance",
    )
    parser.add_argument("--seed", type=_int, default=None, help="base seed S (default 0)")
    parser.add_argument(
        "--procedural",
        type=_positive_int,
        default=None,
        metavar="N",
        help="run on N seeded trap-family maps instead of --workspaces",
    )
    parser.add_argument(
        "--difficulty",
        type=_difficulty,
        default=1.0,
        help="difficulty in [0, 1] of the --procedural maps (default 1.0)",
    )
    parser.add_argument(
        "--families",
        type=_names,
        default=None,
        help="comma-separated families for --procedural (default: "
        + ",".join(DEFAULT_FAMILIES)
        + "; also mixed, the partially known "
        + ",".join(PARTIAL_FAMILIES)
        + ", and with moving obstacles moving (mixed's maps) or moving-<family>)",
    )
    parser.add_argument(
        "--procedural-seed",
        type=_int,
        default=0,
        help="seed of the first --procedural map (default 0; seeds >= "
        f"{HELD_OUT_SEED_MIN} are the held-out split)",
    )
    parser.add_argument(
        "--hide-map",
        action="store_true",
        help="mark every obstacle unknown, so no policy has an a-priori map "
        "(the workspaces are renamed <name>-Hidden); the same as --unknown-fraction 1",
    )
    parser.add_argument(
        "--unknown-fraction",
        type=_fractions,
        default=None,
        metavar="P[,P2,...]",
        help="run every workspace at each of these shares (in [0, 1]) of its known obstacles "
        "marked unknown: the paper's partially known maps (renamed <name>-u<percent>s<seed>; "
        "0 is the map as given, 1 that of --hide-map)",
    )
    parser.add_argument(
        "--unknown-seed",
        type=_seed,
        default=None,
        help="seed of the choice of unknown obstacles, the same for every workspace and "
        "fraction (default 0; only with --unknown-fraction)",
    )
    parser.add_argument(
        TRUST_FLAG,
        action="store_true",
        help="load model files that are not shipped (ppo:PATH, a $HVFF_GYM_MODELS of other "
        "models), which runs any code they hold; without it they are refused. Sets "
        f"{TRUST_MODELS_ENV}=1 for this process and its workers",
    )
    return parser


def _prepare_out(parser: argparse.ArgumentParser, out: Path) -> None:
    """Create ``out`` and ``out/figures`` and check that they are writable."""
    try:
        (out / "figures").mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        parser.error(
            f"--out {out}: cannot write there ({exc.strerror or exc}); give a writable folder"
        )


def _env_config(spec: WorkspaceSpec) -> dict[str, Any]:
    env = make_env(spec)
    try:
        u = unwrap(env)
        return {
            "source": spec.workspace.source,
            **u.episode.as_keywords(),
            "sensor": dataclasses.asdict(u.sensor),
            "drive": dataclasses.asdict(u.drive),
        }
    finally:
        env.close()


def _check_backend(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """``--address`` only with Ray, ``--jobs`` not with ``--address``, Ray importable."""
    if args.address is not None and args.backend != "ray":
        parser.error("--address: only with --backend ray")
    if args.address is not None and args.jobs is not None:
        parser.error("--jobs: not with --address (the cluster's CPUs decide); leave it out")
    if args.jobs is None:
        args.jobs = os.cpu_count() or 1
    if args.backend == "ray":
        from hvff_gym.bench.ray_backend import INSTALL_HINT, ray_available

        if not ray_available():
            parser.error(f"--backend ray: Ray is not installed; {INSTALL_HINT}")


def _suite_workspaces(
    parser: argparse.ArgumentParser, args: argparse.Namespace, suite: Suite
) -> list[WorkspaceSpec]:
    """The suite's workspaces; its trials, seed and fractions into ``args``.
    Refuses the options that would change its tasks."""
    fixed = {
        "--workspaces": args.workspaces is not None,
        "--procedural": args.procedural is not None,
        "--families": args.families is not None,
        "--unknown-fraction": args.unknown_fraction is not None,
        "--unknown-seed": args.unknown_seed is not None,
        "--hide-map": args.hide_map,
        "--trials": args.trials is not None,
        "--seed": args.seed is not None,
    }
    for flag, given in fixed.items():
        if given:
            parser.error(
                f"{flag}: not with --suite (a suite fixes its workspaces, fractions, trials "
                f"and seed); leave it out, or run without --suite"
            )
    if args.worlds is not None and suite.name != "barn":
        parser.error(f"--worlds: only with --suite barn, not --suite {suite.name}")
    specs = suite.workspaces(args.worlds)
    args.trials, args.seed = suite.trials, suite.seed
    if suite.unknown_fractions is not None:  # applied, with unknown seed 0, as the flag's
        args.unknown_fraction = list(suite.unknown_fractions)
    if suite.name not in ("barn", "table2"):
        # Procedural maps: the robustness summary, no figure per map.
        args.procedural, args.procedural_seed, args.difficulty = len(specs), HELD_OUT_SEED_MIN, 1.0
    return specs


def _suite_config(
    suite: Suite, args: argparse.Namespace, workspaces: list[WorkspaceSpec]
) -> dict[str, Any]:
    """``summary.json``'s ``config.suite``: name, version, task hash, subset or not."""
    return {
        "name": suite.name,
        "version": suite.version,
        "tasks_sha256": task_hash(workspaces, args.trials, args.seed),
        "subset": args.worlds is not None,
        **({"worlds": args.worlds} if args.worlds is not None else {}),
    }


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``hvff-bench``; returns 0, or 1 if an episode raised (every output is
    still written; one line per such episode names it and its error), and exits with 2 on
    bad input, before anything runs. Interrupted by Ctrl-C or SIGTERM, it prints one line
    (what was kept where) and returns 130 or 143 (:class:`interrupt.Received`)."""
    staged: list[StagedRun] = []  # the run's outputs once it has begun, for that line
    with interrupt.sigterm_raises() as received:
        try:
            return _main(argv, staged)
        except KeyboardInterrupt:  # and interrupt.Terminated
            left = staged[0].interrupted() if staged else "nothing was written"
            print(f"hvff-bench: {received.verb}; {left}", file=sys.stderr)
            return received.exit_status


def _main(argv: list[str] | None, staged: list[StagedRun]) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    _check_backend(parser, args)
    if args.trust_models:  # the environment reaches the pool's and Ray's workers
        os.environ[TRUST_MODELS_ENV] = "1"
    if args.hide_map and args.unknown_fraction is not None:
        parser.error(
            "--hide-map: not with --unknown-fraction (--hide-map is --unknown-fraction 1); "
            "give one of them, e.g. --unknown-fraction 0,0.5,1"
        )
    if args.unknown_seed is not None and args.unknown_fraction is None:
        parser.error("--unknown-seed: only with --unknown-fraction")
    unknown_seed = 0 if args.unknown_seed is None else args.unknown_seed
    suite: Suite | None = None
    try:
        if args.suite is not None:
            suite = get_suite(args.suite)
            workspaces = _suite_workspaces(parser, args, suite)
            unknown_seed = 0
        elif args.worlds is not None:
            parser.error("--worlds: only with --suite barn")
        elif args.procedural is not None:
            families = args.families or list(DEFAULT_FAMILIES)
            workspaces = procedural_specs(
                args.procedural, families, args.procedural_seed, args.difficulty
            )
        else:
            workspaces = resolve_workspaces(args.workspaces or list(TABLE2_WORKSPACES))
        if suite is None or suite.name != "barn":
            # BARN's 300 worlds were each checked when converted (scripts/convert_barn.py).
            check_solvable(workspaces)
        if args.hide_map:
            workspaces = hide_maps(workspaces)
        if args.unknown_fraction is not None:
            workspaces = partial_maps(workspaces, args.unknown_fraction, unknown_seed)
        if args.policies is None:
            args.policies = default_policies(workspaces)
        elif args.policies == [ALL_POLICIES]:
            args.policies = default_policies(workspaces, every_scripted=True)
        for spec in args.policies:
            validate_policy(spec)
        check_policy_workspaces(args.policies, workspaces)
    except BenchInputError as exc:
        parser.error(str(exc))
    if len(set(args.policies)) != len(args.policies):
        parser.error("--policies: a policy is given twice")
    args.trials = 15 if args.trials is None else args.trials
    args.seed = 0 if args.seed is None else args.seed
    _prepare_out(parser, args.out)

    # Imported here so that `hvff-bench --help` and input errors stay fast.
    from hvff_gym.bench import outputs, report, runner
    from hvff_gym.bench.progress import Progress

    # Before the run: the model files hashed as the workers load them, and nothing that
    # could fail once the episodes are done.
    models = report.models_config(args.policies, [w.key for w in workspaces])
    env_config = {spec.key: _env_config(spec) for spec in workspaces}
    tasks = runner.make_tasks(workspaces, args.policies, args.trials, args.seed)
    out: Path = args.out
    stage = outputs.StagedRun(out, len(tasks))
    staged.append(stage)
    try:
        replaced = stage.begin()
    except OSError as exc:
        parser.error(f"--out {out}: {exc}")
    if replaced:
        print(
            f"hvff-bench: deleted an interrupted run's outputs in {stage.staging}/ "
            f"({len(replaced)} files)",
            file=sys.stderr,
        )
    start = time.perf_counter()
    with Progress(tasks) as progress, stage:

        def finished(run: EpisodeRun) -> None:
            progress.update(run)
            stage.add(run)

        runs = runner.run_tasks(
            tasks,
            args.jobs,
            progress=finished,
            backend=args.backend,
            address=args.address,
        )
    config = {
        "workspaces": [w.key for w in workspaces],
        "policies": args.policies,
        "trials": args.trials,
        "seed": args.seed,
        "trial_seed": "reset(seed=seed + k) for trial k",
        "hide_map": args.hide_map,
        **(
            {
                "unknown_fractions": args.unknown_fraction,
                "unknown_seed": unknown_seed,
                "unknown_choice": "Workspace.with_unknown(fraction, unknown_seed): of the n "
                "known obstacles, floor(fraction * n + 0.5), the first of "
                "default_rng([unknown_seed, UNKNOWN_CHOICE_TAG]).permutation(n) "
                "(hvff_gym.workspace.partial)",
            }
            if args.unknown_fraction is not None
            else {}
        ),
        "procedural": args.procedural is not None,
        **(
            {
                "procedural_count": args.procedural,
                "difficulty": args.difficulty,
                "families": args.families or list(DEFAULT_FAMILIES),
                "procedural_seed": args.procedural_seed,
                "held_out": f"seeds >= {HELD_OUT_SEED_MIN} of every family, and every seed of "
                "the held-out families",
            }
            if args.procedural is not None
            else {}
        ),
        **({"suite": _suite_config(suite, args, workspaces)} if suite is not None else {}),
        "env": env_config,
        "models": models,
        "jobs": None if args.address is not None else args.jobs,
        "backend": args.backend,
        "address": args.address,
        "cpu_count": os.cpu_count(),
        "wall_time_s": time.perf_counter() - start,
    }
    if suite is not None and suite.name == "barn":
        from hvff_gym.bench.suites import barn_metric

        config["suite"]["barn_metric"] = barn_metric(runs, args.policies)
    warnings = outputs.write_outputs(stage.staging, workspaces, args.policies, runs, config)
    installed = stage.install()
    if installed.retired:
        where = (
            f"moved the previous run's outputs to {installed.moved_to}"
            if installed.moved_to
            else f"deleted the previous run's outputs in {out}"
        )
        print(
            f"hvff-bench: {where} ({len(installed.retired)} files: "
            f"{', '.join(str(p.relative_to(out)) for p in installed.retired)})",
            file=sys.stderr,
        )
    if installed.dropped:
        print(
            f"hvff-bench: deleted an incomplete earlier set in {out} (no "
            f"{outputs.COMPLETE_MARKER}; {out / outputs.PREVIOUS_DIR} kept as it was): "
            f"{', '.join(str(p.relative_to(out)) for p in installed.dropped)}",
            file=sys.stderr,
        )
    for warning in warnings:
        print(f"hvff-bench: warning: {warning}", file=sys.stderr)
    errors = [r.episode for r in runs if r.episode.outcome == ERROR_OUTCOME]
    for e in errors:
        named = runner.name_episode(e.workspace, e.policy, e.trial, e.seed)
        print(
            f"hvff-bench: error: episode failed: {named}: {runner.error_summary(e.error)}",
            file=sys.stderr,
        )
    print(
        f"hvff-bench: {len(runs)} episodes in {config['wall_time_s']:.1f} s; wrote "
        f"{out}/episodes.csv, metrics.md, summary.json, table.md, figures/"
        + (f" ({len(warnings)} figure(s) missing, see the warnings)" if warnings else ""),
        file=sys.stderr,
    )
    if errors:
        print(
            f"hvff-bench: error: {len(errors)} of {len(runs)} episodes raised; each is a row "
            f"with outcome 'error' and its traceback in {out}/episodes.csv's error column",
            file=sys.stderr,
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
