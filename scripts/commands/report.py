"""`symgrasp report RESULTS.jsonl --out report/`: the evaluation as one HTML page.

Writes ``index.html`` into ``--out`` with the summary tables (95 % Wilson intervals), the
plots and the failure gallery (each failure's wrist thumbnail with the planned grasp and
the frame where it failed, kept in its record), images beside it in the folder
(`symgrasp.reporting.html_report`). ``--videos DIR`` links each failure to its video
there (``<object>_seed<N>.mp4``, as ``symgrasp video --objects`` names them). The results
file is read by the one reader of results files
(`symgrasp.reporting.results_reader`): a malformed line is skipped and named on stderr; a
missing, binary or FIFO results file, or one with no episode, is one line and exit 2. The
report replaces only files it wrote itself (`symgrasp.reporting.owned_files`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("results", type=Path, help="JSON lines results file of an evaluation")
    parser.add_argument(
        "--out", type=Path, default=None, help="report folder (default: <results>.report/)"
    )
    parser.add_argument(
        "--videos", type=Path, default=None, help="folder of episode videos to link"
    )


def run(args: argparse.Namespace) -> int:
    from symgrasp.reporting.html_report import check_report_folder, report_dir, write_html_report
    from symgrasp.reporting.results_reader import read_results

    out = args.out or report_dir(args.results)
    read = read_results(args.results)
    check_report_folder(out)
    records = read.require_records()
    if read.notice():
        print(f"symgrasp report: {read.notice()}", file=sys.stderr)
    index = write_html_report(records, args.results, out, videos_dir=args.videos)
    failures = sum(1 for r in records if not r["success"])
    print(f"{len(records)} episodes, {failures} failures: wrote {index}")
    return 0
