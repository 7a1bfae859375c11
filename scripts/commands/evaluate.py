"""`symgrasp evaluate`: grasp success over objects x trials x mu values x planners.

One JSON line per episode is appended (and flushed) to ``--out`` as each ends; a progress
bar runs on stderr; at the end the summary (success with 95 % Wilson intervals per planner,
overall, on concave and convex objects, per object) is printed and written beside the
results with two plots (``<out>.summary.md``, ``<out>.success_vs_mu.png``,
``<out>.per_object.png``), and the HTML report with the failure gallery in ``<out>.report/``
(`symgrasp.reporting.html_report`, as ``symgrasp report`` writes it).

``--summary-of RESULTS.jsonl`` runs nothing: it rewrites the summary and plots of an
existing results file (plain evaluation or friction sweep) from its lines.

``--suite default|hard`` sets the defaults of a named benchmark (`SUITES`); an option
given explicitly overrides the suite's value. ``default`` is today's table (built-in
objects, mu 1, the catalogue's masses, 30 N, a perfect camera, the scene's own look);
``hard`` is the adversity of issue 9: the built-in objects plus the first `HARD_NOVEL`
novel objects of the report range, masses 0.1, 0.3 and 0.5 kg (each episode at all three),
grip force 10 N, mu drawn per trial from 0.3 to 0.8, a hand-eye error of 2 mm and 1
degree (directions per trial) and ``--visual random``.

``limit`` is the friction limit of issue 23: the built-in objects plus the first
`LIMIT_NOVEL` 3-D solids of the report range (`symgrasp.sim.novel3d`), each trial's mass,
grip force and mu drawn so that 2 mu F / (m g) lies in ``--limit-ratio`` (1.3 to 2,
`symgrasp.running.limit_draw`), the planners symmetry, pca and random on the same
episodes; the summary adds their paired differences with bootstrap intervals.

``--gripper jaws|fingers``, ``--finger-radius M`` and ``--grasp-mode
external|internal|any`` are every episode's (as in ``symgrasp episode``; each record
carries them).

``--friction-sweep`` runs the friction experiment instead: type 2 grasps of known
mu_required executed at mu = ratio x mu_required for each ``--ratios`` value (see
`symgrasp.tasks.friction`; with ``--gripper jaws`` the type 2a grasps, with
``--gripper fingers`` the type 2s ones; squeezed from outside only); ``--objects all``
means its default objects there.

Every option is checked before the first episode: counts, seeds, probabilities and
ranges as they are parsed (`symgrasp.scripts.options`), the plan's size (at most
`symgrasp.running.plan.MAX_EPISODES` episodes), and the outputs: ``--out`` must be a
results file of symgrasp's or none (a file of other text is never written, ``--restart``
included), and the summary and report beside it may replace only files symgrasp wrote
(`symgrasp.reporting.owned_files`). Results files are read by the one reader
(`symgrasp.reporting.results_reader`): a malformed line is skipped and named.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from symgrasp.scripts.commands.episode import (
    add_gripper_options,
    add_motion_options,
    gripper_fields,
)
from symgrasp.scripts.options import (
    MuRange,
    count,
    mu_values,
    positive,
    positives,
    probability,
    seed,
    table_sizes,
)
from symgrasp.scripts.suites import SUITES, apply_suite
from symgrasp.sim.paths import input_file
from symgrasp.tasks.errors import EvaluationError

MAX_COUNT = 1_000_000  # --trials, --scenes at most (`symgrasp.running.plan.MAX_EPISODES`)


def _names(text: str) -> tuple[str, ...]:
    return tuple(x.strip() for x in text.split(",") if x.strip())


def _camera_errors(text: str | None) -> tuple[tuple[float, float] | None, ...]:
    """``--camera-error``: ``MM,DEG`` or several separated by ';', as (m, rad) pairs."""
    if text is None:
        return (None,)
    from symgrasp.sim.calibration import parse_camera_error

    return tuple(parse_camera_error(item.strip()) for item in text.split(";"))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--task",
        choices=("grasp", "clear"),
        default="grasp",
        help="grasp: one object per episode (default); clear: clear cluttered tables into "
        "the bin (uses --scenes, --objects-per-table, --objects, --planner, --mu, --seed)",
    )
    parser.add_argument(
        "--scenes",
        type=count(1, MAX_COUNT, "--scenes"),
        default=20,
        help="clear: number of tables (default 20)",
    )
    parser.add_argument(
        "--objects-per-table",
        type=table_sizes,
        default=(5, 8),
        metavar="LOW:HIGH",
        help="clear: objects on a random table, drawn per scene (default 5:8)",
    )
    parser.add_argument(
        "--touching",
        type=probability,
        default=0.0,
        help="clear: probability that an object is laid against an earlier one (default 0)",
    )
    parser.add_argument(
        "--suite",
        choices=tuple(SUITES),
        default="default",
        help="defaults of a named benchmark (default: today's table; hard: novel objects, "
        "0.1-0.5 kg, 10 N, mu 0.3:0.8, camera error 2 mm 1 deg, visual random; dynamic: "
        "novel objects too, --motion random, --loop open,closed; limit: 3-D solids and "
        "built-ins near the friction limit, three planners); "
        "options given explicitly override it",
    )
    parser.add_argument(
        "--objects",
        help="'all' (the built-in objects) or comma-separated object names and mesh paths "
        "(default: the suite's)",
    )
    parser.add_argument(
        "--trials",
        type=count(1, MAX_COUNT, "--trials"),
        default=10,
        help="poses per object (default 10)",
    )
    parser.add_argument(
        "--mu",
        type=mu_values,
        help="comma-separated mu values (default 1.0), or a range LOW:HIGH sampled per trial",
    )
    parser.add_argument(
        "--mass", type=positives, help="comma-separated object masses [kg] (default: densities)"
    )
    parser.add_argument(
        "--grip-force", type=positives, help="comma-separated pad force limits [N] (default 30)"
    )
    parser.add_argument(
        "--limit-ratio",
        type=mu_values,
        metavar="LOW:HIGH",
        help="draw each trial's mass, grip force and mu so that 2 mu F / (m g) lies in "
        "LOW:HIGH (instead of --mu, --mass, --grip-force; the limit suite's 1.3:2)",
    )
    parser.add_argument(
        "--camera-error",
        metavar="MM,DEG[;MM,DEG...]",
        help="hand-eye error of the wrist camera: translation [mm] and rotation [deg], "
        "directions drawn per trial; several separated by ';' (default none)",
    )
    parser.add_argument(
        "--visual",
        choices=("default", "random"),
        help="random: lights, shadows, colours and a noisy, blurred wrist camera drawn per "
        "trial (default: the scene's own look)",
    )
    parser.add_argument(
        "--planner",
        type=_names,
        help="comma-separated planners: symmetry, paper, brute, pca, random, or 'all'; "
        "module:Class or module:function runs one of your own (default: the suite's, "
        "symmetry; the limit suite's symmetry, pca and random)",
    )
    parser.add_argument("--seed", type=seed, default=0, help="base seed of the poses")
    parser.add_argument(
        "--out", type=Path, default=Path("out/results.jsonl"), help="JSON lines results file"
    )
    parser.add_argument(
        "--jobs",
        type=count(1, 4096, "--jobs"),
        default=1,
        help="worker processes (output order is unchanged)",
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
        type=positive,
        default=600.0,
        help="wall-time limit of one episode [s] (default 600); a longer one is a crash",
    )
    parser.add_argument(
        "--friction-sweep",
        action="store_true",
        help="run the friction experiment on type 2 grasps instead (uses --ratios)",
    )
    add_gripper_options(parser)  # --gripper, --finger-radius, --grasp-mode, as an episode's
    add_motion_options(parser, loops=True)  # --motion, --loop open,closed
    parser.add_argument(
        "--ratios",
        type=positives,
        default=(0.5, 0.7, 0.85, 1.0, 1.15, 1.3, 1.6, 2.0),
        help="friction sweep: values of mu / mu_required",
    )
    parser.add_argument(
        "--summary-of",
        type=Path,
        metavar="RESULTS",
        help="only rewrite the summary and plots of an existing results file",
    )


def check_outputs(results: Path, option: str = "--out") -> None:
    """Before any work: the results file is symgrasp's or none (``--restart`` or not), and
    the summary and report files beside it are none or symgrasp's."""
    from symgrasp.reporting.html_report import check_report_folder, report_dir
    from symgrasp.reporting.report import check_summary
    from symgrasp.running.results_file import check_results_file

    check_results_file(results, option)
    check_summary(results)
    check_report_folder(report_dir(results))


def _run_options(args: argparse.Namespace) -> dict:
    """The `run_batch` options of the command line: resume, isolation, time limit, backend."""
    from symgrasp.reporting import report
    from symgrasp.running.batch import max_jobs

    if args.address and args.backend != "ray":
        raise EvaluationError("--address needs --backend ray")
    if args.jobs > max_jobs(args.backend):
        raise EvaluationError(f"--jobs must be from 1 to {max_jobs(args.backend)}")
    report.discard_summary(args.out)  # the old summary no longer describes --out
    return {
        "restart": args.restart,
        "isolate": True,
        "timeout": args.timeout,
        "backend": args.backend,
        "address": args.address,
    }


def run_clear(args: argparse.Namespace) -> int:
    """``--task clear``: clear tables over scenes and planners; the summary beside --out."""
    from symgrasp.running import batch
    from symgrasp.running.clear_batch import (
        ClearPlan,
        load_clear_records,
        run_clear_spec,
        write_clear_summary,
    )
    from symgrasp.tasks.planners import PLANNERS

    if args.motion is not None or args.loop is not None:
        raise EvaluationError("--task clear takes no --motion or --loop (yet)")
    if args.summary_of is not None:
        records = load_clear_records(args.summary_of)
        paths = write_clear_summary(records, args.summary_of)
    else:
        planners = PLANNERS if args.planner == ("all",) else args.planner or ("symmetry",)
        mus = (1.0,) if args.mu is None else args.mu
        if isinstance(mus, MuRange) or len(mus) != 1:
            raise EvaluationError("--task clear takes one --mu value")
        objects = None if args.objects in (None, "random") else _names(args.objects)
        plan = ClearPlan(
            scenes=args.scenes,
            sizes=args.objects_per_table,
            planners=tuple(planners),
            mu=mus[0],
            seed=args.seed,
            objects=objects,
            touching=args.touching,
        )
        records = batch.run_batch(
            plan.specs(), args.out, jobs=args.jobs, runner=run_clear_spec, **_run_options(args)
        )
        paths = write_clear_summary(records, args.out)
    print(paths["summary"].read_text(encoding="utf-8"), end="")
    print(f"results: {args.summary_of or args.out}")
    for path in paths.values():
        print(f"wrote {path}")
    return 0


def run(args: argparse.Namespace) -> int:
    from symgrasp.reporting import friction_report, report
    from symgrasp.running import batch, friction_sweep
    from symgrasp.running import plan as planning
    from symgrasp.running.clear_batch import is_clear_results
    from symgrasp.tasks.planners import PLANNERS

    if args.summary_of is not None:
        check_outputs(input_file(args.summary_of, "--summary-of"), "--summary-of")
    else:
        check_outputs(args.out)
    if args.task == "clear" or (args.summary_of is not None and is_clear_results(args.summary_of)):
        return run_clear(args)
    apply_suite(args)
    if args.summary_of is not None:
        records = batch.load_records(args.summary_of)
        if not records:
            raise EvaluationError(f"{args.summary_of}: no episodes to summarise")
        sweep = all("ratio" in r for r in records)
        write = friction_report.write_report if sweep else report.write_summary
        paths = write(records, args.summary_of)
    elif args.friction_sweep:
        if args.motion is not None or args.loop != ("open",):
            raise EvaluationError("--friction-sweep takes no --motion or --loop")
        if args.grasp_mode != "external":
            raise EvaluationError("--friction-sweep squeezes from outside: no --grasp-mode")
        names = None if args.objects.strip() == "all" else args.objects.split(",")
        records = friction_sweep.run_sweep(
            objects=None if names is None else [n.strip() for n in names if n.strip()],
            ratios=args.ratios,
            trials=args.trials,
            seed=args.seed,
            out_path=args.out,
            jobs=args.jobs,
            gripper=args.gripper,
            finger_radius=args.finger_radius,
            **_run_options(args),
        )
        paths = friction_report.write_report(records, args.out)
    else:
        if args.limit_ratio is not None and not isinstance(args.limit_ratio, MuRange):
            raise EvaluationError("--limit-ratio is a range LOW:HIGH")
        objects = planning.resolve_objects(args.objects)
        planners = PLANNERS if args.planner == ("all",) else args.planner
        plan = planning.EvaluationPlan(
            objects=tuple(name for name, _ in objects),
            concave=tuple(concave for _, concave in objects),
            trials=args.trials,
            mus=() if isinstance(args.mu, MuRange) else args.mu or (),
            planners=tuple(planners),
            seed=args.seed,
            masses=args.mass or (None,),
            grip_forces=args.grip_force or (None,),
            mu_range=tuple(args.mu) if isinstance(args.mu, MuRange) else None,
            camera_errors=_camera_errors(args.camera_error),
            visual=args.visual,
            limit_ratio=None if args.limit_ratio is None else tuple(args.limit_ratio),
            **gripper_fields(args),
            motion=args.motion,
            loops=args.loop,
        )
        records = batch.run_batch(plan.episodes(), args.out, jobs=args.jobs, **_run_options(args))
        paths = report.write_summary(records, args.out)
    from symgrasp.reporting.html_report import report_dir, write_html_report

    results = args.summary_of or args.out
    paths["report"] = write_html_report(records, results, report_dir(results))
    print(paths["summary"].read_text(encoding="utf-8"), end="")
    print(f"results: {results}")
    for path in paths.values():
        print(f"wrote {path}")
    return 0
