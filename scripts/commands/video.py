"""`symgrasp video`: record one episode, or a batch, as H.264 MP4 with a PNG thumbnail.

One object: ``--object NAME [--out out/episode.mp4]`` writes that file and its thumbnail
(``.png`` beside it); ``--out`` must end in ``.mp4``, and an episode that fails to run
leaves no file. A batch: ``--objects a,b,c [--out out/videos]`` writes one MP4 and one
thumbnail per object into the ``--out`` folder (``<object>_seed<N>.mp4``), one episode at a
time, each with the same seed, mu, planner and adversity (``--mass``, ``--grip-force``,
``--camera-error``, ``--visual``, as in ``symgrasp episode``). Each episode's record is
printed as one JSON line (``--json``) or as a one-line outcome.

Every option and output path is checked before the first episode (`--resolution` from
320x240 to 1280x960, even; a folder or FIFO where the MP4 goes is refused). Each video and
its thumbnail are written atomically, together (`symgrasp.sim.atomic`): a render that fails
or is interrupted leaves files already at those paths as they were.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from symgrasp.scripts.commands.episode import (
    add_adversity_options,
    add_motion_options,
    adversity,
)
from symgrasp.scripts.options import positive, resolution, seed
from symgrasp.sim.errors import SimError
from symgrasp.sim.paths import output_dir, output_file
from symgrasp.tasks.planners import add_planner_option, make_planner


def add_arguments(parser: argparse.ArgumentParser) -> None:
    which = parser.add_mutually_exclusive_group(required=True)
    which.add_argument("--object", help="built-in object name or mesh file path")
    which.add_argument("--objects", help="batch: comma-separated names or paths, or 'all'")
    parser.add_argument("--size", type=positive, default=None, help="object size [m]")
    parser.add_argument("--seed", type=seed, default=0, help="pose seed (default 0)")
    parser.add_argument("--mu", type=positive, default=1.0, help="pad friction (default 1.0)")
    add_planner_option(parser)
    add_adversity_options(parser)
    add_motion_options(parser)  # --motion, --loop, as an episode's
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="MP4 file (one object; default out/episode.mp4) or folder (batch; out/videos)",
    )
    parser.add_argument("--fps", type=positive, default=30.0, help="playback rate (30 = real time)")
    parser.add_argument(
        "--resolution",
        type=resolution,
        default=(960, 540),
        help="video WIDTHxHEIGHT, even, 320x240 to 1280x960 (default 960x540)",
    )
    parser.add_argument("--json", action="store_true", help="print each record as JSON")


def run(args: argparse.Namespace) -> int:
    from symgrasp.sim.mp4 import mp4_path, thumbnail_path
    from symgrasp.sim.objects import list_objects
    from symgrasp.tasks.episode import EpisodeConfig
    from symgrasp.tasks.video import check_size, record_episode

    size = args.resolution
    check_size(size)
    if args.object is not None:
        jobs = [(args.object, mp4_path(args.out or Path("out/episode.mp4")))]
    else:
        names = list_objects() if args.objects.strip() == "all" else args.objects.split(",")
        folder = args.out or Path("out/videos")
        if folder.suffix.lower() == ".mp4":
            raise SimError("a batch writes one video per object: --out must be a folder")
        output_dir(folder, "--out")
        jobs = [
            (name.strip(), folder / f"{Path(name.strip()).stem}_seed{args.seed}.mp4")
            for name in names
            if name.strip()
        ]
        if not jobs:
            raise SimError("--objects names no object")
    for _, out in jobs:
        output_file(out, "--out", suffix=".mp4")
        output_file(thumbnail_path(out), "the thumbnail")
    configs = []
    for name, out in jobs:
        config = EpisodeConfig(
            object=name,
            size=args.size,
            seed=args.seed,
            mu=args.mu,
            planner=args.planner,
            **adversity(args),
            motion=args.motion,
            loop=args.loop,
        )
        configs.append((name, out, config))  # every episode's options checked first
    for name, out, config in configs:
        planner = make_planner(config.planner, config.seed, isolate=True)  # as `episode`
        record = record_episode(config, out, fps=args.fps, size=size, planner=planner)
        if args.json:
            print(json.dumps(record.to_dict(), sort_keys=True))
        else:
            outcome = "success" if record.success else f"failed ({record.failure_reason})"
            print(f"{name}: {outcome}; wrote {out} and {thumbnail_path(out)}")
    return 0
