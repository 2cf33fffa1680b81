"""``hvff-workspace``: import a map people already have as an ``hvff-workspace/1`` file.

    hvff-workspace import barn world_0.world -o barn0.json
    hvff-workspace import ros map.yaml -o office.json --start 1,2,90 --goal 8,3
    hvff-workspace import movingai arena.map.scen -o arena.json --scenario 3 --cell-size-m 0.5

The file written is validated (it loads as any workspace file) and its description names
the source and its licence. Bad input exits with status 2 and one line naming the file, the
field, the value and the fix.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from hvff_gym.workspace.importers import KINDS, import_source
from hvff_gym.workspace.importers.common import parse_xy
from hvff_gym.workspace.model import WorkspaceError


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def _non_negative(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}") from None
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser."""
    parser = argparse.ArgumentParser(
        prog="hvff-workspace", description="Convert maps into hvff-workspace/1 files."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    imp = sub.add_parser("import", help="import a BARN/Gazebo world, ROS map or MovingAI map")
    imp.add_argument("kind", choices=KINDS, help="the source format")
    imp.add_argument("src", type=Path, help="the .world, map.yaml, or .scen file")
    imp.add_argument("-o", "--out", type=Path, required=True, help="the workspace file to write")
    imp.add_argument(
        "--robot-diameter-m",
        type=_positive,
        default=None,
        help="robot diameter [m] (default: 0.43, a Jackal, for barn; 0.5 otherwise)",
    )
    imp.add_argument("--name", default=None, help="workspace name (default: from the file)")
    imp.add_argument(
        "--start",
        default=None,
        metavar="X,Y[,HEADING_DEG]",
        help="start in the source's frame [m] (barn: BARN's (-2.25, 3, 90); ros: the YAML's "
        "'start' key; movingai: the scenario's)",
    )
    imp.add_argument("--goal", default=None, metavar="X,Y", help="goal in the source's frame [m]")
    imp.add_argument("--licence", default=None, help="licence text for the description")
    imp.add_argument(
        "--tolerance-m",
        type=_non_negative,
        default=None,
        help="ros: simplification tolerance [m] (default: two pixels)",
    )
    imp.add_argument(
        "--unknown",
        choices=("occupied", "free"),
        default="occupied",
        help="ros: what unknown cells are (default: occupied)",
    )
    imp.add_argument(
        "--cell-size-m", type=_positive, default=None, help="movingai: cell side [m] (default 1)"
    )
    imp.add_argument(
        "--scenario", type=int, default=0, help="movingai: which .scen problem (default 0)"
    )
    return parser


def _options(parser: argparse.ArgumentParser, args: argparse.Namespace) -> dict[str, Any]:
    given = {
        "barn": {"start", "goal"},
        "ros": {"start", "goal", "tolerance_m", "unknown"},
        "movingai": {"cell_size_m", "scenario"},
    }[args.kind]
    defaults = {"unknown": "occupied", "scenario": 0}
    for option in ("start", "goal", "tolerance_m", "unknown", "cell_size_m", "scenario"):
        if option not in given and getattr(args, option) not in (None, defaults.get(option)):
            parser.error(f"--{option.replace('_', '-')}: not an option of '{args.kind}'")
    options: dict[str, Any] = {
        "robot_diameter_m": args.robot_diameter_m,
        "name": args.name,
        "licence": args.licence,
    }
    try:
        if args.start is not None:
            options["start"] = parse_xy(args.start, "--start", with_heading=True)
        if args.goal is not None:
            options["goal"] = parse_xy(args.goal, "--goal", with_heading=False)
    except ValueError as exc:
        parser.error(str(exc))
    if args.kind == "ros":
        options.update(tolerance_m=args.tolerance_m, unknown=args.unknown)
    if args.kind == "movingai":
        options["scenario"] = args.scenario
        if args.cell_size_m is not None:
            options["cell_m"] = args.cell_size_m
    return options


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``hvff-workspace``; 0 on success, exits with 2 on bad input."""
    parser = build_parser()
    args = parser.parse_args(argv)
    options = _options(parser, args)
    try:
        ws = import_source(args.kind, args.src, **options)
    except WorkspaceError as exc:
        parser.error(str(exc))
    try:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(ws.to_json() + "\n", encoding="utf-8")
    except OSError as exc:
        parser.error(f"-o {args.out}: cannot write ({exc.strerror or exc})")
    print(
        f"hvff-workspace: wrote {args.out} ({ws.name}: {ws.width_m:g} x {ws.height_m:g} m, "
        f"{len(ws.obstacles)} obstacles, {sum(len(o.vertices) for o in ws.obstacles)} "
        f"vertices)",
        file=sys.stderr,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
