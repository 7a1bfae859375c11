"""`symgrasp bench`: runs every benchmark section and prints its figures.

Each section is a module with ``run(quick: bool) -> None`` that prints medians and ratios
measured side by side in one run. Nothing here asserts a time: the machines are noisy.
"""

from __future__ import annotations

import argparse
import importlib

SECTIONS: dict[str, str] = {
    "planar": "symgrasp.bench.planar",
    "grasps": "symgrasp.bench.grasps",
    "vision": "symgrasp.bench.vision",
    "sim": "symgrasp.bench.sim",
    "friction": "symgrasp.bench.friction",
    "episode": "symgrasp.bench.episode",
    "segmentation": "symgrasp.bench.segmentation",
    "ranking": "symgrasp.bench.ranking",
    "scale": "symgrasp.bench.scale",
    "rgbd": "symgrasp.bench.rgbd",
    "outlines": "symgrasp.bench.outlines",
    "real_masks": "symgrasp.bench.real_masks",
    "rendering": "symgrasp.bench.rendering",
    "loop": "symgrasp.bench.loop",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--only", choices=sorted(SECTIONS), action="append", help="run only these sections"
    )
    parser.add_argument("--quick", action="store_true", help="fewer repeats and sizes")


def run(args: argparse.Namespace) -> int:
    for name in args.only or list(SECTIONS):
        try:
            module = importlib.import_module(SECTIONS[name])
        except ModuleNotFoundError as err:
            if err.name == SECTIONS[name]:
                print(f"== {name}: not built yet, skipped")
                continue
            raise
        print(f"== {name}")
        module.run(quick=args.quick)
    return 0
