"""`symgrasp` console entry point: dispatches to one thin script module per subcommand.

Each subcommand module is imported lazily, so `symgrasp plan` never imports mujoco and
`symgrasp --help` is instant. A subcommand module exposes ``add_arguments(parser)`` and
``run(args) -> int``. Errors that a user can cause (``SymgraspError``, a bad option value:
`symgrasp.scripts.options`) are printed as one line on stderr with exit status 2, never as
a traceback. A run stopped by SIGINT exits
130, by SIGTERM 143 (128 + the signal number, as shells report it); either way the code
below unwinds (`Terminated` is a KeyboardInterrupt), so files are closed and workers stop.
"""

from __future__ import annotations

import importlib
import os
import signal
import sys

# subcommand -> (module, one-line help)
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "figures": ("symgrasp.scripts.commands.figures", "draw the paper's figures under out/figures/"),
    "bench": ("symgrasp.scripts.commands.bench", "run the benchmarks and print medians and ratios"),
    "plan": (
        "symgrasp.scripts.commands.plan",
        "plan parallel-jaw grasps from a photo of an object",
    ),
    "episode": (
        "symgrasp.scripts.commands.episode",
        "run one headless grasp episode in simulation",
    ),
    "evaluate": (
        "symgrasp.scripts.commands.evaluate",
        "grasp-success evaluation over objects, poses, mu",
    ),
    "clear": (
        "symgrasp.scripts.commands.clear",
        "clear a cluttered table into the bin, pick by pick",
    ),
    "video": ("symgrasp.scripts.commands.video", "record an episode (or a batch) to H.264 MP4"),
    "report": (
        "symgrasp.scripts.commands.report",
        "an evaluation's HTML report with a failure gallery",
    ),
    "contact-sheet": (
        "symgrasp.scripts.commands.contact_sheet",
        "render every built-in object (PNG)",
    ),
}


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so that the command unwinds as for Ctrl-C."""


def _terminate(signum: int, frame: object) -> None:
    raise Terminated(f"signal {signum}")


def main(argv: list[str] | None = None) -> int:
    # The planner solves many tiny dense problems: BLAS threads only add latency there.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    argv = sys.argv[1:] if argv is None else argv
    from symgrasp.scripts.options import OneLineParser

    parser = OneLineParser(prog="symgrasp", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (_, help_text) in SUBCOMMANDS.items():
        sub.add_parser(name, help=help_text, add_help=False)
    if not argv or argv[0] in ("-h", "--help"):
        parser.print_help()
        return 0 if argv else 2
    name = argv[0]
    if name not in SUBCOMMANDS:
        parser.error(f"unknown command {name!r}; choose from {', '.join(SUBCOMMANDS)}")
    module_name, help_text = SUBCOMMANDS[name]
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as err:
        if err.name == module_name:
            print(f"symgrasp {name}: not available in this build", file=sys.stderr)
            return 2
        raise
    sub_parser = OneLineParser(prog=f"symgrasp {name}", description=help_text)
    module.add_arguments(sub_parser)
    try:
        args = sub_parser.parse_args(argv[1:])
    except SystemExit as exit_:  # --help (0), or a bad option, said in one line (2)
        return int(exit_.code or 0)
    from symgrasp.planner.errors import SymgraspError

    try:
        previous = signal.signal(signal.SIGTERM, _terminate)
    except ValueError:  # not the main thread: signals stay as they are
        previous = False
    try:
        return int(module.run(args) or 0)
    except SymgraspError as err:
        print(f"symgrasp {name}: {err}", file=sys.stderr)
        return 2
    except Terminated:
        print(f"symgrasp {name}: terminated (SIGTERM)", file=sys.stderr)
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        print(f"symgrasp {name}: interrupted", file=sys.stderr)
        return 128 + signal.SIGINT
    except BrokenPipeError:
        # the reader (e.g. `| head`) went away: stop quietly, as Unix tools do
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except OSError as err:  # a path the user gave: missing folder, no permission, a directory
        where = f": {err.filename}" if err.filename else ""
        print(f"symgrasp {name}: {err.strerror or err}{where}", file=sys.stderr)
        return 2
    except MemoryError:
        print(f"symgrasp {name}: out of memory (ask for less work)", file=sys.stderr)
        return 2
    finally:
        if previous is not False:
            signal.signal(signal.SIGTERM, previous or signal.SIG_DFL)


if __name__ == "__main__":
    raise SystemExit(main())
