"""`symgrasp bench`: runs every benchmark section and prints its figures.

Each section is a module with ``run(quick: bool) -> None`` that prints medians and ratios
measured side by side in one run. Nothing here asserts a time: the machines are noisy.
"""

from __future__ import annotations

import argparse
import importlib

SECTIONS: dict[str, str] = {
    "planar": "scripts.experiments.bench_planar",
    "grasps": "scripts.experiments.bench_grasps",
    "vision": "scripts.experiments.bench_vision",
    "sim": "scripts.experiments.bench_sim",
    "friction": "scripts.experiments.bench_friction",
    "episode": "scripts.experiments.bench_episode",
    "segmentation": "scripts.experiments.bench_segmentation",
    "ranking": "scripts.experiments.bench_ranking",
    "scale": "scripts.experiments.bench_scale",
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
