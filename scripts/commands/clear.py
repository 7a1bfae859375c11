"""`symgrasp clear`: clear a cluttered table into the bin, one pick at a time.

Prints a line per pick and a summary line; with ``--json`` the record goes to stdout as
one JSON document and the summary to stderr; ``--record PATH`` writes the same document
to a file; ``--video OUT.mp4`` also films it. A table that is not cleared is a result, not
an error (exit 0); a bad argument or an output path that cannot be written exits 2 with
one line before the table is built. The record and the video are written atomically
(`symgrasp.sim.atomic`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from symgrasp.scripts.options import count, positive, probability, seed
from symgrasp.sim import atomic
from symgrasp.tasks.clear_config import MAX_OBJECTS, ClearConfig, random_objects
from symgrasp.tasks.clear_record import ClearRecord
from symgrasp.tasks.clearing import run_clear
from symgrasp.tasks.planners import add_planner_option


def add_arguments(parser: argparse.ArgumentParser) -> None:
    which = parser.add_mutually_exclusive_group()
    which.add_argument(
        "--objects", help="comma-separated objects (built-in names, novel:K, mesh paths)"
    )
    which.add_argument(
        "--random",
        type=count(1, MAX_OBJECTS, "--random"),
        metavar="N",
        help="N objects drawn from the seed, built-in and novel mixed (default 5)",
    )
    parser.add_argument("--size", type=positive, help="every object's largest extent [m]")
    parser.add_argument("--seed", type=seed, default=0, help="layout seed (default 0)")
    parser.add_argument("--mu", type=positive, default=1.0, help="pad friction (default 1.0)")
    add_planner_option(parser)
    parser.add_argument(
        "--touching",
        type=probability,
        default=0.0,
        help="probability that an object is laid against an earlier one (default 0: apart)",
    )
    parser.add_argument(
        "--max-picks",
        type=count(1, MAX_PICKS, "--max-picks"),
        help="most picks tried (default 2 N + 2)",
    )
    parser.add_argument(
        "--motion",
        type=conveyor_argument,
        help="conveyor:VX,VY: the table top is a belt moving at that velocity [m/s] from the "
        "first look; the picks track the objects in closed loop (default: still)",
    )
    parser.add_argument("--video", metavar="OUT.mp4", type=Path, help="also record an H.264 video")
    parser.add_argument("--json", action="store_true", help="print the record as JSON")
    parser.add_argument("--record", metavar="OUT.json", type=Path, help="write the record here")


MAX_PICKS = 1000  # --max-picks at most


def conveyor_argument(text: str) -> str:
    """``--motion`` of a clear: ``conveyor:VX,VY`` only, checked as it is parsed."""
    from symgrasp.scripts.commands.episode import motion_argument

    if not motion_argument(text).startswith("conveyor:"):
        raise argparse.ArgumentTypeError(f"a clear's motion is conveyor:VX,VY [m/s], got {text!r}")
    return text


def config_of(args: argparse.Namespace) -> ClearConfig:
    """The clear episode the options describe."""
    if args.objects:
        objects = tuple(o.strip() for o in args.objects.split(",") if o.strip())
    else:
        objects = random_objects(5 if args.random is None else args.random, args.seed)
    return ClearConfig(
        objects=objects,
        size=args.size,
        seed=args.seed,
        mu=args.mu,
        planner=args.planner,
        max_picks=args.max_picks,
        touching=args.touching,
        motion=args.motion,
    )


def pick_lines(record: ClearRecord) -> list[str]:
    """One line per pick."""
    lines = []
    for i, p in enumerate(record.picks, 1):
        what = p.object or "(nothing there)"
        outcome = "in the bin" if p.success else f"failed: {p.failure.text}"
        lines.append(f"pick {i}: {what}: {outcome} ({p.sim_time:.1f} s)")
    return lines


def summary(record: ClearRecord) -> str:
    """One line: the table, the outcome, the rates and times."""
    done, tried = record.pick_success
    n = len(record.config.objects)
    head = "cleared" if record.success else "not cleared"
    text = (
        f"{head}: {len(record.in_bin)}/{n} in the bin, {done}/{tried} picks succeeded, "
        f"{record.picks_per_hour:.0f} picks/h of simulated time "
        f"(sim {record.sim_time:.1f} s, wall {record.wall_time:.1f} s)"
    )
    if record.left:
        text += f"; left on the table: {', '.join(record.left)}"
    if record.knocked_off:
        text += f"; knocked off: {', '.join(record.knocked_off)}"
    if record.left_workspace:
        text += f"; left the workspace unpicked: {', '.join(record.left_workspace)}"
    if record.failure is not None:
        text += f"; {record.failure.text}"
    return text


def run(args: argparse.Namespace) -> int:
    from symgrasp.scripts.commands.episode import check_outputs

    check_outputs(args)
    config = config_of(args)
    if args.video:
        from symgrasp.tasks.clear_video import record_clear

        record = record_clear(config, args.video)
    else:
        record = run_clear(config)
    document = record.to_dict()
    out = sys.stderr if args.json else sys.stdout
    for line in pick_lines(record):
        print(line, file=out)
    print(summary(record), file=out)
    if args.video:
        print(f"video: {args.video}", file=out)
    if args.json:
        json.dump(document, sys.stdout, indent=1)
        print()
    if args.record:
        atomic.write_text(args.record, json.dumps(document, indent=1) + "\n")
    return 0
