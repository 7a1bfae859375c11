"""`symgrasp evaluate`: grasp success over objects x trials x mu values x planners.

One JSON line per episode is appended (and flushed) to ``--out`` as each ends; a progress
bar runs on stderr; at the end the summary (success with 95 % Wilson intervals per planner,
overall, on concave and convex objects, per object) is printed and written beside the
results with two plots (``<out>.summary.md``, ``<out>.success_vs_mu.png``,
``<out>.per_object.png``).

``--summary-of RESULTS.jsonl`` runs nothing: it rewrites the summary and plots of an
existing results file (plain evaluation or friction sweep) from its lines.

``--friction-sweep`` runs the friction experiment instead: type 2 grasps of known
mu_required executed at mu = ratio x mu_required for each ``--ratios`` value (see
`scripts.experiments.friction`); ``--objects all`` means its default objects there.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import NamedTuple


def _floats(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError as err:
        raise argparse.ArgumentTypeError(
            f"not a comma-separated list of numbers: {text!r}"
        ) from err
    if not values:
        raise argparse.ArgumentTypeError("empty list")
    return values


class MuRange(NamedTuple):
    """``--mu LOW:HIGH``: one mu per trial drawn uniformly (checked by the plan)."""

    low: float
    high: float


def _mus(text: str) -> tuple[float, ...] | MuRange:
    """A comma-separated mu list, or a range ``LOW:HIGH``."""
    if ":" not in text:
        return _floats(text)
    try:
        low, high = (float(x) for x in text.split(":"))
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"not a range LOW:HIGH: {text!r}") from err
    return MuRange(low, high)


def _names(text: str) -> tuple[str, ...]:
    return tuple(x.strip() for x in text.split(",") if x.strip())


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--objects",
        default="all",
        help="'all' (the built-in objects) or comma-separated object names and mesh paths",
    )
    parser.add_argument("--trials", type=int, default=10, help="poses per object (default 10)")
    parser.add_argument(
        "--mu",
        type=_mus,
        default=(1.0,),
        help="comma-separated mu values (default 1.0), or a range LOW:HIGH sampled per trial",
    )
    parser.add_argument(
        "--mass", type=_floats, help="comma-separated object masses [kg] (default: densities)"
    )
    parser.add_argument(
        "--grip-force", type=_floats, help="comma-separated pad force limits [N] (default 30)"
    )
    parser.add_argument(
        "--planner",
        type=_names,
        default=("symmetry",),
        help="comma-separated planners: symmetry, paper, brute, pca, random, or 'all'; "
        "module:Class or module:function runs one of your own",
    )
    parser.add_argument("--seed", type=int, default=0, help="base seed of the poses")
    parser.add_argument(
        "--out", type=Path, default=Path("out/results.jsonl"), help="JSON lines results file"
    )
    parser.add_argument(
        "--jobs", type=int, default=1, help="worker processes (output order is unchanged)"
    )
    parser.add_argument(
        "--restart",
        action="store_true",
        help="start --out over (default: resume it, skipping the episodes already there)",
    )
    parser.add_argument(
        "--backend",
        choices=("pool", "ray"),
        default="pool",
        help="where episodes run: local worker processes (default) or Ray tasks "
        "(pip install 'symgrasp[ray]')",
    )
    parser.add_argument(
        "--address",
        help="with --backend ray: the cluster to join (e.g. ray://head:10001, or auto); "
        "default: a local Ray runtime with --jobs CPUs",
    )
    parser.add_argument(
        "--timeout",
        type=float,
        default=600.0,
        help="wall-time limit of one episode [s] (default 600); a longer one is a crash",
    )
    parser.add_argument(
        "--friction-sweep",
        action="store_true",
        help="run the friction experiment on type 2 grasps instead (uses --ratios)",
    )
    parser.add_argument(
        "--ratios",
        type=_floats,
        default=(0.5, 0.7, 0.85, 1.0, 1.15, 1.3, 1.6, 2.0),
        help="friction sweep: values of mu / mu_required",
    )
    parser.add_argument(
        "--summary-of",
        type=Path,
        metavar="RESULTS",
        help="only rewrite the summary and plots of an existing results file",
    )


def _run_options(args: argparse.Namespace) -> dict:
    """The `run_batch` options of the command line: resume, isolation, time limit, backend."""
    from scripts.experiments import batch, report

    report.discard_summary(args.out)  # the old summary no longer describes --out
    if args.address and args.backend != "ray":
        raise batch.EvaluationError("--address needs --backend ray")
    return {
        "restart": args.restart,
        "isolate": True,
        "timeout": args.timeout,
        "backend": args.backend,
        "address": args.address,
    }


def run(args: argparse.Namespace) -> int:
    from scripts.experiments import batch, friction, friction_report, report

    if args.summary_of is not None:
        records = batch.load_records(args.summary_of)
        sweep = bool(records) and all("ratio" in r for r in records)
        write = friction_report.write_report if sweep else report.write_summary
        paths = write(records, args.summary_of)
    elif args.friction_sweep:
        names = None if args.objects.strip() == "all" else args.objects.split(",")
        records = friction.run_sweep(
            objects=None if names is None else [n.strip() for n in names if n.strip()],
            ratios=args.ratios,
            trials=args.trials,
            seed=args.seed,
            out_path=args.out,
            jobs=args.jobs,
            **_run_options(args),
        )
        paths = friction_report.write_report(records, args.out)
    else:
        objects = batch.resolve_objects(args.objects)
        planners = batch.PLANNERS if args.planner == ("all",) else args.planner
        plan = batch.EvaluationPlan(
            objects=tuple(name for name, _ in objects),
            concave=tuple(concave for _, concave in objects),
            trials=args.trials,
            mus=() if isinstance(args.mu, MuRange) else args.mu,
            planners=tuple(planners),
            seed=args.seed,
            masses=args.mass or (None,),
            grip_forces=args.grip_force or (None,),
            mu_range=tuple(args.mu) if isinstance(args.mu, MuRange) else None,
        )
        records = batch.run_batch(plan.episodes(), args.out, jobs=args.jobs, **_run_options(args))
        paths = report.write_summary(records, args.out)
    print(paths["summary"].read_text(encoding="utf-8"), end="")
    print(f"results: {args.summary_of or args.out}")
    for path in paths.values():
        print(f"wrote {path}")
    return 0
