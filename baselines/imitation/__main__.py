"""Command line: ``python -m baselines.imitation train|finetune|evaluate ...``.

```sh
# DAgger on HVFF-Random-v0, the student seeing the env's observation only
python -m baselines.imitation train --out runs/il/base
# ... and the known map's cost-to-go window (the a-priori map HVFF reads)
python -m baselines.imitation train --out runs/il/map --known-map cost
# a model (its observation.json beside it) or a scripted policy on the test split
python -m baselines.imitation evaluate runs/il/map/model.zip --split test --episodes 100
python -m baselines.imitation evaluate hvff --split test --episodes 100
# ... on the staggered-walls family's validation set (baselines.imitation.maps)
python -m baselines.imitation evaluate hvff --split validation --family staggered \
    --first-index 2 --episodes 15
# ... on partially known maps: each map a random share of its obstacles unknown (a quarter
# of them fully known), labelled by the oracle on the known map plus what it has met
python -m baselines.imitation train --out runs/il/partial --known-map cost \
    --unknown-fraction-range 0,1 --unknown-zero-share 0.25 --expert sensed-oracle
# sensors only: the window of a map the student builds from its own ranges, every obstacle
# of every map unknown, labelled by a planner on that same sensed grid
python -m baselines.imitation train --out runs/il/sensed --known-map cost \
    --map-source sensed --hide-map --expert sensed-map
# partially known maps, the window on the known map completed by that sensed grid
python -m baselines.imitation train --out runs/il/known-sensed --known-map cost \
    --map-source known+sensed --unknown-fraction-range 0,1 --unknown-zero-share 0.25 \
    --expert known-sensed-map
# PPO fine-tuning of a student (geodesic reward, actor frozen while the critic warms up)
python -m baselines.imitation finetune runs/il/map/model.zip --out runs/il/map-ppo
python -m baselines.imitation finetune runs/il/partial/model.zip --out runs/il/partial-ppo \
    --unknown-fraction-range 0,1 --unknown-zero-share 0.25
# PPO from scratch on the student's observation: recurrent (LSTM) or memoryless
python -m baselines.imitation rl --algo recurrent-ppo --out runs/il/rppo-map --known-map cost
python -m baselines.imitation rl --algo ppo --out runs/il/ppo-map --known-map cost
# copy a run into baselines/models/il/HVFF-Random-v0/ and write its card from its files
python -m baselines.imitation ship runs/il/map --bench results/il/summary.json \
    --test runs/il/map/test.json
```

``train`` into a folder that holds a run resumes it after its last finished round (the
same settings, only ``--rounds`` and ``--max-wall-time-min`` may change to extend it;
``baselines.imitation.dagger.resumable_run``); a new run needs a new ``--out``.

Torch runs on one thread. ``evaluate`` prints one JSON line per difficulty and, with
``--json PATH``, writes them to a file.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from baselines.imitation.dagger import DaggerConfig, run_dagger
from baselines.imitation.episodes import FAMILIES, TEST_FIRST_SEED, VALIDATION_FIRST_SEED
from baselines.imitation.expert import EXPERTS
from baselines.imitation.finetune import FinetuneConfig, run_finetune
from baselines.imitation.partial import DEFAULT_ZERO_SHARE, UnknownFractions
from baselines.imitation.student import SHIPPED_MODEL, StudentObservation, load_model
from baselines.imitation.validation import evaluate, student_factory
from hvff_gym.envs.observations import MAP_SOURCES, KnownMapObservationConfig
from hvff_gym.policies import SCRIPTED_POLICIES


def _floats(text: str) -> tuple[float, ...]:
    return tuple(float(v) for v in text.split(","))


def _sets(text: str) -> tuple[tuple[str, float], ...]:
    out = []
    for item in text.split(","):
        family, _, d = item.partition(":")
        if family not in FAMILIES or not d:
            raise argparse.ArgumentTypeError(
                f"{item!r}: need family:difficulty with a family from {FAMILIES}"
            )
        out.append((family, float(d)))
    return tuple(out)


def _range(text: str) -> tuple[float, float]:
    try:
        fractions = UnknownFractions.parse(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return (fractions.low, fractions.high)


def _seed_run(text: str) -> Any:
    from baselines.imitation.card import SeedRun

    try:
        return SeedRun.parse(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _add_unknown_arguments(parser: argparse.ArgumentParser) -> None:
    """The partial-map options of ``train`` and ``finetune``
    (:class:`baselines.imitation.partial.UnknownFractions`)."""
    parser.add_argument(
        "--unknown-fraction-range",
        type=_range,
        default=None,
        metavar="LOW,HIGH",
        help="give every training and validation map a random share of its obstacles "
        "unknown: 0 with probability --unknown-zero-share, else uniform in [LOW, HIGH] "
        "(e.g. 0,1); the known-map window then shows the known ones only, the sensors the "
        "rest. Default: every map fully known",
    )
    parser.add_argument(
        "--unknown-zero-share",
        type=float,
        default=DEFAULT_ZERO_SHARE,
        help="with --unknown-fraction-range, the share of maps drawn fully known "
        f"(default {DEFAULT_ZERO_SHARE})",
    )


def _add_window_arguments(parser: argparse.ArgumentParser) -> None:
    """The known-map window options of ``train`` and ``rl`` (read by :func:`_known_map`)."""
    parser.add_argument(
        "--known-map",
        default="",
        help="comma-separated channels of the known-map window (cost, obstacles); "
        "empty: the env's observation only",
    )
    parser.add_argument("--window-cells", type=int, default=9)
    parser.add_argument("--window-cell-m", type=float, default=0.5)
    parser.add_argument(
        "--map-source",
        choices=MAP_SOURCES,
        default="known",
        help="the window's map: known (the a-priori map's obstacles), sensed (an "
        "occupancy grid the student builds from its own ranges and pose, no a-priori "
        "obstacle; hvff_gym.envs.observations.SensedMapFeatures) or known+sensed (that "
        "grid on top of the a-priori map, for partially known maps)",
    )


def _add_hide_map_argument(parser: argparse.ArgumentParser) -> None:
    """``--hide-map`` of ``train`` and ``evaluate`` (read by :func:`_unknown_range`)."""
    parser.add_argument(
        "--hide-map",
        action="store_true",
        help="every obstacle of every map unknown: --unknown-fraction-range 1,1 "
        "--unknown-zero-share 0 (refused beside --unknown-fraction-range)",
    )


def _unknown_range(args: argparse.Namespace) -> tuple[tuple[float, float] | None, float]:
    """``(unknown_fraction_range, unknown_zero_share)`` of the options, ``--hide-map``
    folded in.

    Raises:
        SystemExit: for ``--hide-map`` beside ``--unknown-fraction-range``.
    """
    if not getattr(args, "hide_map", False):
        return args.unknown_fraction_range, args.unknown_zero_share
    if args.unknown_fraction_range is not None:
        raise SystemExit(
            "python -m baselines.imitation: --hide-map is --unknown-fraction-range 1,1 "
            "--unknown-zero-share 0; pass one or the other"
        )
    return (1.0, 1.0), 0.0


def _known_map(args: argparse.Namespace) -> KnownMapObservationConfig | None:
    """The known-map window the options of :func:`_add_window_arguments` ask for (None:
    the env's observation only)."""
    if not args.known_map:
        if args.map_source != "known":
            raise SystemExit(
                f"python -m baselines.imitation: --map-source {args.map_source} needs "
                f"the window's channels, e.g. --known-map cost"
            )
        return None
    return KnownMapObservationConfig(
        window_cells=args.window_cells,
        window_cell_m=args.window_cell_m,
        channels=tuple(args.known_map.split(",")),
        map_source=args.map_source,
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser."""
    p = argparse.ArgumentParser(
        prog="python -m baselines.imitation", description=__doc__.split("\n\n")[0]
    )
    sub = p.add_subparsers(dest="cmd", required=True)
    t = sub.add_parser(
        "train",
        help="behaviour cloning then DAgger; writes a run folder (resumes the run in --out)",
    )
    d = DaggerConfig(out_dir="")
    t.add_argument(
        "--out",
        required=True,
        help="the run folder; a run already in it resumes after its last finished round "
        "(with its own settings: only --rounds and --max-wall-time-min may change)",
    )
    t.add_argument("--seed", type=int, default=d.seed)
    _add_window_arguments(t)
    t.add_argument("--frame-stack", type=int, default=1)
    t.add_argument("--rounds", type=int, default=d.rounds)
    t.add_argument("--bc-episodes", type=int, default=d.bc_episodes)
    t.add_argument("--episodes-per-round", type=int, default=d.episodes_per_round)
    t.add_argument("--difficulties", type=_floats, default=d.difficulties)
    t.add_argument("--beta0", type=float, default=d.beta0)
    t.add_argument("--beta-decay", type=float, default=d.beta_decay)
    t.add_argument("--epochs", type=int, default=d.epochs)
    t.add_argument("--bc-epochs", type=int, default=d.bc_epochs)
    t.add_argument("--batch-size", type=int, default=d.batch_size)
    t.add_argument("--learning-rate", type=float, default=d.learning_rate)
    t.add_argument("--max-steps", type=int, default=d.max_steps)
    t.add_argument("--validation-episodes", type=int, default=d.validation_episodes)
    t.add_argument("--validation-difficulties", type=_floats, default=d.validation_difficulties)
    t.add_argument("--net-arch", default="", help="hidden layers, e.g. 64,64 (default: ppo.yml's)")
    t.add_argument("--max-wall-time-min", type=float, default=d.max_wall_time_s / 60)
    t.add_argument(
        "--turned-start-share",
        type=float,
        default=d.turned_start_share,
        help="share of training episodes started with a uniform heading",
    )
    t.add_argument(
        "--staggered-difficulties",
        type=_floats,
        default=(),
        help="also train on procedural maps crossed by staggered walls with gaps "
        "(baselines.imitation.maps) at these base difficulties",
    )
    t.add_argument(
        "--validation-staggered-difficulties",
        type=_floats,
        default=(),
        help="also validate on the staggered family at these",
    )
    t.add_argument(
        "--train-maps",
        type=int,
        default=0,
        help="distinct training workspaces in all (0: a new one every episode)",
    )
    _add_unknown_arguments(t)
    _add_hide_map_argument(t)
    t.add_argument(
        "--expert",
        choices=sorted(EXPERTS),
        default=d.expert,
        help="who labels: oracle (every obstacle, known or not), sensed-oracle (the "
        "known map plus the unknown obstacles that have come within sensor range) or "
        "sensed-map (a planner on the grid built from the robot's own ranges, no "
        "a-priori map)",
    )
    f = sub.add_parser("finetune", help="PPO fine-tuning of a student (geodesic reward)")
    c = FinetuneConfig(model="", out_dir="")
    f.add_argument("model", help="the student's model.zip (observation.json beside it)")
    f.add_argument("--out", required=True, help="the run folder")
    f.add_argument("--seed", type=int, default=c.seed)
    f.add_argument("--timesteps", type=int, default=c.timesteps)
    f.add_argument("--value-warmup-steps", type=int, default=c.value_warmup_steps)
    f.add_argument("--n-envs", type=int, default=c.n_envs)
    f.add_argument(
        "--sets",
        type=_sets,
        default=c.sets,
        help="training sets, e.g. procedural:0.5,procedural:0.9,staggered:0.5",
    )
    f.add_argument("--learning-rate", type=float, default=c.learning_rate)
    f.add_argument("--clip-range", type=float, default=c.clip_range)
    f.add_argument("--ent-coef", type=float, default=c.ent_coef)
    f.add_argument("--n-steps", type=int, default=c.n_steps)
    f.add_argument("--eval-every-steps", type=int, default=c.eval_every_steps)
    f.add_argument("--validation-sets", type=_sets, default=c.validation_sets)
    f.add_argument("--validation-episodes", type=int, default=c.validation_episodes)
    _add_unknown_arguments(f)
    r = sub.add_parser("rl", help="PPO or recurrent PPO from scratch on the student's observation")
    _add_rl_arguments(r)
    s = sub.add_parser("ship", help="copy a run into baselines/models/il/ and write its card")
    s.add_argument("run", help="the run folder")
    s.add_argument("--bench", required=True, help="hvff-bench summary.json of this model")
    s.add_argument(
        "--test",
        default=None,
        help="evaluate --split test --json output (optional: without it the card has no "
        "test-split line)",
    )
    s.add_argument("--dest", default=str(SHIPPED_MODEL.parent))
    s.add_argument("--note", default="", help="text no file knows, added to the card")
    s.add_argument(
        "--partial",
        default=None,
        help="hvff-bench summary.json of this model on held-out partial maps "
        "(--unknown-fraction ...), shipped and tabled",
    )
    s.add_argument(
        "--heldout",
        default=None,
        help="hvff-bench summary.json of this model on held-out procedural maps "
        "(--procedural N --procedural-seed 1000000, with --hide-map or not), shipped and "
        "summed up on the card",
    )
    s.add_argument(
        "--seed-run",
        dest="seed_runs",
        action="append",
        type=_seed_run,
        default=[],
        metavar="RUN,TABLE2[,HELDOUT]",
        help="a training seed of the recipe (repeat for each, the shipped run included): "
        "its run folder, its hvff-bench summary on Table 2 and optionally one on held-out "
        "maps (--unknown-fraction ..., or --procedural N with or without --hide-map); "
        "tabled on the card",
    )
    e = sub.add_parser("evaluate", help="a model or scripted policy on a procedural split")
    e.add_argument("policy", help="a student's model.zip, or a scripted policy's name")
    e.add_argument("--split", choices=("validation", "test"), default="test")
    e.add_argument("--episodes", type=int, default=100)
    e.add_argument("--difficulties", type=_floats, default=(0.5,))
    e.add_argument(
        "--family",
        choices=FAMILIES,
        default="procedural",
        help="map family (staggered: procedural maps crossed by staggered walls)",
    )
    e.add_argument(
        "--first-index",
        type=int,
        default=0,
        help="seeds start at the split's first seed + 1000 * (this + i) for the "
        "i-th difficulty (validation: the staggered sets follow the procedural "
        "ones, index 2 with the default two)",
    )
    e.add_argument(
        "--first-episode",
        type=int,
        default=0,
        help="skip this many episodes of each set (e.g. 10: episodes beyond a run's own "
        "--validation-episodes 10)",
    )
    _add_unknown_arguments(e)
    _add_hide_map_argument(e)
    e.add_argument("--json", default=None, help="also write the results to this file")
    return p


def _add_rl_arguments(r: argparse.ArgumentParser) -> None:
    """The ``rl`` subcommand's options (defaults: :class:`RLConfig`'s, without importing
    sb3-contrib)."""
    r.add_argument("--out", required=True, help="the run folder")
    r.add_argument("--algo", choices=("recurrent-ppo", "ppo"), default="recurrent-ppo")
    _add_window_arguments(r)
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--timesteps", type=int, default=1_000_000)
    r.add_argument("--n-envs", type=int, default=6)
    r.add_argument("--sets", type=_sets, default=None, help="training sets (default: finetune's)")
    r.add_argument("--n-steps", type=int, default=512)
    r.add_argument("--batch-size", type=int, default=256)
    r.add_argument("--n-epochs", type=int, default=10)
    r.add_argument("--learning-rate", type=float, default=3e-4)
    r.add_argument("--lstm-hidden-size", type=int, default=128)
    r.add_argument("--eval-every-steps", type=int, default=100_000)
    r.add_argument("--validation-episodes", type=int, default=15)
    r.add_argument("--final-validation-episodes", type=int, default=0)
    r.add_argument("--max-wall-time-min", type=float, default=40.0)


def _rl(args: argparse.Namespace, command: str) -> dict[str, Any]:
    from baselines.imitation.recurrent import RLConfig, run_rl

    known = _known_map(args)
    extra = {} if args.sets is None else {"sets": args.sets}
    config = RLConfig(
        out_dir=args.out,
        algo=args.algo,
        observation=StudentObservation(known).to_dict(),
        seed=args.seed,
        timesteps=args.timesteps,
        n_envs=args.n_envs,
        n_steps=args.n_steps,
        batch_size=args.batch_size,
        n_epochs=args.n_epochs,
        learning_rate=args.learning_rate,
        lstm_hidden_size=args.lstm_hidden_size,
        eval_every_steps=args.eval_every_steps,
        validation_episodes=args.validation_episodes,
        final_validation_episodes=args.final_validation_episodes,
        max_wall_time_s=60.0 * args.max_wall_time_min,
        **extra,
    )
    return run_rl(config, command)


def _train(args: argparse.Namespace, command: str) -> dict[str, Any]:
    known = _known_map(args)
    observe = StudentObservation(known, args.frame_stack)
    unknown_range, zero_share = _unknown_range(args)
    config = DaggerConfig(
        out_dir=args.out,
        seed=args.seed,
        observation=observe.to_dict(),
        rounds=args.rounds,
        bc_episodes=args.bc_episodes,
        episodes_per_round=args.episodes_per_round,
        difficulties=args.difficulties,
        beta0=args.beta0,
        beta_decay=args.beta_decay,
        epochs=args.epochs,
        bc_epochs=args.bc_epochs,
        batch_size=args.batch_size,
        learning_rate=args.learning_rate,
        max_steps=args.max_steps,
        validation_episodes=args.validation_episodes,
        validation_difficulties=args.validation_difficulties,
        net_arch=tuple(int(v) for v in args.net_arch.split(",")) if args.net_arch else None,
        max_wall_time_s=60.0 * args.max_wall_time_min,
        turned_start_share=args.turned_start_share,
        staggered_difficulties=args.staggered_difficulties,
        validation_staggered_difficulties=args.validation_staggered_difficulties,
        train_maps=args.train_maps,
        unknown_fraction_range=unknown_range,
        unknown_zero_share=zero_share,
        expert=args.expert,
    )
    return run_dagger(config, command)


def _evaluate(args: argparse.Namespace, command: str) -> list[dict[str, Any]]:
    first = TEST_FIRST_SEED if args.split == "test" else VALIDATION_FIRST_SEED
    scripted = SCRIPTED_POLICIES.get(args.policy)
    if scripted is not None:
        factory: Any = scripted.from_env
    elif Path(args.policy).with_name("rl.json").is_file():  # a run of the rl subcommand
        from baselines.imitation.recurrent import load_rl_model, rl_factory

        factory = rl_factory(load_rl_model(args.policy), StudentObservation.beside(args.policy))
    else:
        factory = student_factory(load_model(args.policy), StudentObservation.beside(args.policy))
    results = []
    unknown = None
    unknown_range, zero_share = _unknown_range(args)
    if unknown_range is not None:
        low, high = unknown_range
        unknown = UnknownFractions(low, high, zero_share)
    for i, d in enumerate(args.difficulties):
        t0 = time.perf_counter()
        set_first = first + 1000 * (args.first_index + i) + args.first_episode
        v = evaluate(factory, args.episodes, set_first, d, args.family, unknown)
        res = {
            "policy": args.policy,
            "split": args.split,
            **asdict(v),
            "success_rate": v.success_rate,
            "collision_rate": v.collision_rate,
            "wall_time_s": round(time.perf_counter() - t0, 1),
            "command": command,
        }
        print(json.dumps(res), flush=True)
        results.append(res)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
    return results


def main(argv: Sequence[str] | None = None) -> Any:
    """Parse ``argv`` and run the subcommand."""
    import torch

    torch.set_num_threads(1)
    argv = list(sys.argv[1:] if argv is None else argv)
    command = "python -m baselines.imitation " + shlex.join(argv)
    args = build_parser().parse_args(argv)
    if args.cmd == "train":
        return _train(args, command)
    if args.cmd == "ship":
        from baselines.imitation.card import ship

        path = ship(
            args.run,
            args.bench,
            args.test,
            args.dest,
            args.note,
            args.partial,
            args.seed_runs,
            args.heldout,
        )
        print(path)
        return path
    if args.cmd == "rl":
        return _rl(args, command)
    if args.cmd == "finetune":
        keys = [k for k in vars(args) if k not in ("cmd", "out")]
        return run_finetune(
            FinetuneConfig(out_dir=args.out, **{k: getattr(args, k) for k in keys}), command
        )
    return _evaluate(args, command)


if __name__ == "__main__":
    main()
