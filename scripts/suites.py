"""The evaluation suites of `symgrasp evaluate --suite NAME`: the value each sets of the
command line's options (an option given explicitly wins)."""

from __future__ import annotations

import argparse

from symgrasp.scripts.options import MuRange

HARD_NOVEL = 26  # novel objects of the hard suite (as many as there are built-ins)
DYNAMIC_NOVEL = 10  # novel objects (report range) of the dynamic suite
LIMIT_NOVEL = 20  # 3-D novel solids of the limit suite (report range, `symgrasp.sim.novel3d`)
# --suite NAME -> the value of each option it sets (an explicit option wins).
SUITES: dict[str, dict[str, object]] = {
    "default": {
        "objects": "all",
        "mu": (1.0,),
        "mass": None,
        "grip_force": None,
        "camera_error": None,
        "visual": "default",
        "motion": None,
        "loop": ("open",),
        "planner": ("symmetry",),
    },
    "hard": {
        "objects": f"all,novel:{HARD_NOVEL}",
        "mu": MuRange(0.3, 0.8),
        "mass": (0.1, 0.3, 0.5),
        "grip_force": (10.0,),
        "camera_error": "2,1",
        "visual": "random",
        "motion": None,
        "loop": ("open",),
        "planner": ("symmetry",),
    },
    # issue 20: objects that move, the open and the closed loop on the same episodes
    "dynamic": {
        "objects": f"all,novel:{DYNAMIC_NOVEL}",
        "mu": (1.0,),
        "mass": None,
        "grip_force": None,
        "camera_error": None,
        "visual": "default",
        "motion": "random",
        "loop": ("open", "closed"),
        "planner": ("symmetry",),
    },
    "limit": {
        "objects": f"all,novel3d:{LIMIT_NOVEL}",
        "limit_ratio": MuRange(1.3, 2.0),
        "camera_error": None,
        "visual": "default",
        "motion": None,
        "loop": ("open",),
        "planner": ("symmetry", "pca", "random"),
    },
}


def apply_suite(args: argparse.Namespace) -> None:
    """Fill every option left unset (None) with the value of ``--suite``."""
    for name, value in SUITES[args.suite].items():
        if getattr(args, name) is None:
            setattr(args, name, value)
