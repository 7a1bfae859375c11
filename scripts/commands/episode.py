"""`symgrasp episode`: one headless grasp episode on a random pose from the seed.

Prints a one-line summary; with ``--json`` the episode record goes to stdout as one JSON
document and the summary to stderr; ``--record PATH`` writes the same document to a file.
A failed episode is a result, not an error: the exit status is 0 with its record; a
plug-in planner runs in its own process, so one that raises, exits or crashes is the
episode's planning failure (`symgrasp.tasks.plugin_process`). A bad
argument (unknown object, bad mu or size, an output path that cannot be written) exits 2
with one line before the episode starts. The record and the video are written atomically
(`symgrasp.sim.atomic`): an episode that fails or is interrupted leaves files already at
those paths as they were.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from symgrasp.scripts.options import positive, seed
from symgrasp.sim import atomic
from symgrasp.sim.objects import DEFAULT_OBJECT
from symgrasp.sim.paths import output_file
from symgrasp.tasks.episode import EpisodeConfig, EpisodeRecord, run_episode
from symgrasp.tasks.planners import add_planner_option, make_planner
from symgrasp.tasks.record import LOOPS


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--object",
        default=DEFAULT_OBJECT,
        help=f"built-in object name or mesh file path (default {DEFAULT_OBJECT})",
    )
    parser.add_argument("--size", type=positive, help="largest extent of the object [m]")
    parser.add_argument("--seed", type=seed, default=0, help="pose seed (default 0)")
    parser.add_argument("--mu", type=positive, default=1.0, help="pad friction (default 1.0)")
    add_planner_option(parser)
    add_adversity_options(parser)
    add_gripper_options(parser)
    add_motion_options(parser)
    parser.add_argument("--video", metavar="OUT.mp4", type=Path, help="also record an H.264 video")
    parser.add_argument("--json", action="store_true", help="print the record as JSON")
    parser.add_argument("--record", metavar="OUT.json", type=Path, help="write the record here")


def add_gripper_options(parser: argparse.ArgumentParser) -> None:
    """--gripper, --finger-radius, --grasp-mode, --vision (one episode's; `gripper_fields`)."""
    parser.add_argument(
        "--gripper",
        choices=("jaws", "fingers"),
        default="jaws",
        help="jaws: the flat pads (default); fingers: thin cylindrical fingers (type 2s too)",
    )
    parser.add_argument(
        "--finger-radius",
        type=positive,
        default=0.003,
        help="thin fingers' radius [m] (default 0.003)",
    )
    parser.add_argument(
        "--grasp-mode",
        choices=("external", "internal", "any"),
        default="external",
        help="external: squeeze the outline (default); internal: open the jaws in a hole; "
        "any: external, else internal",
    )
    parser.add_argument(
        "--vision",
        choices=("silhouette", "rgbd"),
        default="silhouette",
        help="silhouette: the contour's heights by parallax of two views (default); rgbd: "
        "from the wrist camera's depth, through the RGB-D planner's path",
    )


def gripper_fields(args: argparse.Namespace) -> dict:
    """The `EpisodeConfig` fields of `add_gripper_options`' options."""
    return {
        "gripper": args.gripper,
        "finger_radius": args.finger_radius,
        "grasp_mode": args.grasp_mode,
        "vision": args.vision,
    }


def add_motion_options(parser: argparse.ArgumentParser, loops: bool = False) -> None:
    """--motion and --loop (``loops``: a comma-separated list, an evaluation's)."""
    parser.add_argument(
        "--motion",
        type=motion_argument,
        help="the object moves: conveyor:VX,VY (a belt under it [m/s], from when the robot "
        "starts to look), push:DX,DY (pushed [m] during the approach), random (either, "
        "drawn from the seed) (default: still)",
    )
    if loops:
        parser.add_argument(
            "--loop",
            type=loop_list,
            help="comma-separated loops run side by side on the same episodes: open, closed "
            "(default open)",
        )
    else:
        parser.add_argument(
            "--loop",
            choices=LOOPS,
            default="open",
            help="open: plan once, move blind (default); closed: track the grasp on live "
            "wrist images at 30 Hz while approaching",
        )


def motion_argument(text: str) -> str:
    """``--motion``, checked as it is parsed (`symgrasp.sim.motion.parse_motion`)."""
    from symgrasp.sim.errors import SimError
    from symgrasp.sim.motion import parse_motion

    try:
        parse_motion(text)
    except SimError as err:
        raise argparse.ArgumentTypeError(str(err).removeprefix("--motion ")) from None
    return text


def loop_list(text: str) -> tuple[str, ...]:
    """``--loop open,closed``: each one of `LOOPS`, no repeats."""
    loops = tuple(x.strip() for x in text.split(",") if x.strip())
    bad = [x for x in loops if x not in LOOPS]
    if not loops or bad or len(set(loops)) != len(loops):
        raise argparse.ArgumentTypeError(
            f"needs distinct loops from {', '.join(LOOPS)}, got {text!r}"
        )
    return loops


def add_adversity_options(parser: argparse.ArgumentParser) -> None:
    """--mass, --grip-force, --camera-error, --visual (one episode's; `adversity`)."""
    parser.add_argument("--mass", type=positive, help="object mass [kg] (default: its density)")
    parser.add_argument(
        "--grip-force", type=positive, help="squeeze force limit of each pad [N] (default 30)"
    )
    parser.add_argument(
        "--camera-error",
        metavar="MM,DEG",
        help="hand-eye error of the wrist camera: a translation of MM millimetres and a "
        "rotation of DEG degrees, their directions drawn from the seed (default none)",
    )
    parser.add_argument(
        "--visual",
        choices=("default", "random"),
        default="default",
        help="random: lights, shadows, table and object colours from the seed, and a "
        "noisy, blurred wrist camera (default: the scene's own look)",
    )


def adversity(args: argparse.Namespace) -> dict:
    """The `EpisodeConfig` fields of `add_adversity_options`' options."""
    from symgrasp.sim.calibration import parse_camera_error

    error = None if args.camera_error is None else parse_camera_error(args.camera_error)
    return {
        "mass": args.mass,
        "grip_force": args.grip_force,
        "camera_error": error,
        "visual": args.visual,
    }


def summary(record: EpisodeRecord) -> str:
    """One line: the episode, its outcome and its times."""
    c = record.config
    head = f"{c.object} seed {c.seed} mu {c.mu:g} {c.planner}"
    if c.mass is not None or c.grip_force is not None:
        head += f" ({record.object_mass:.3g} kg, grip {record.grip_force:g} N)"
    if c.camera_error is not None:
        mm, deg = c.camera_error[0] * 1e3, float(np.rad2deg(c.camera_error[1]))
        head += f" camera error {mm:g} mm {deg:g} deg"
    if c.visual != "default":
        head += f" visual {c.visual}"
    if c.motion is not None or c.loop != "open":
        head += f" motion {c.motion or 'still'} loop {c.loop}"
    if record.success:
        lift, slip = record.criteria["is_lifted"].value, record.criteria["is_held"].value
        outcome = (
            f"success: grasp {record.grasp.kind} width {record.grasp.width * 1e3:.1f} mm, "
            f"lifted {lift * 1e3:.1f} mm, slip {slip * 1e3:.2f} mm"
        )
    else:
        failed = next((p["name"] for p in record.phases if not p["ok"]), None)
        where = f" in {failed}" if failed else ""
        outcome = f"failed{where}: {record.failure_reason or 'criteria not met'}"
    return f"{head}: {outcome} ({record.wall_time:.2f} s wall, {record.sim_time:.2f} s simulated)"


def check_outputs(args: argparse.Namespace) -> None:
    """The ``--video`` and ``--record`` paths, checked before the episode
    (`symgrasp.sim.paths.output_file`); PathError otherwise."""
    if args.video:
        from symgrasp.sim.mp4 import thumbnail_path

        output_file(args.video, "--video", suffix=".mp4")
        output_file(thumbnail_path(args.video), "--video's thumbnail")
    if args.record:
        output_file(args.record, "--record")


def run(args: argparse.Namespace) -> int:
    check_outputs(args)
    config = EpisodeConfig(
        object=args.object,
        size=args.size,
        seed=args.seed,
        mu=args.mu,
        planner=args.planner,
        **adversity(args),
        **gripper_fields(args),
        motion=args.motion,
        loop=args.loop,
    )
    # a plug-in runs in its own process: one that exits or crashes is a planning failure
    planner = make_planner(config.planner, config.seed, isolate=True)
    if args.video:
        from symgrasp.sim.mp4 import mp4_path
        from symgrasp.tasks.video import record_episode

        record = record_episode(config, mp4_path(args.video), planner=planner)
    else:
        record = run_episode(config, planner=planner)
    document = json.dumps(record.to_dict(), indent=2)
    if args.json:
        print(document)
    print(summary(record), file=sys.stderr if args.json else sys.stdout)
    if args.record:
        atomic.write_text(args.record, document + "\n")
    for label, path in (("video", args.video), ("record", args.record)):
        if path:
            print(f"{label}: {path}", file=sys.stderr if args.json else sys.stdout)
    return 0
