"""The evaluation report: one self-contained HTML page with its images in one folder.

`write_html_report(records, results_path, out_dir)` writes ``out_dir/index.html`` and,
beside it, the plots (``*.png``, `symgrasp.reporting.plots`) and the failure gallery's
thumbnails (``gallery/*.jpg``, decoded from the records: `symgrasp.tasks.gallery`).
The page has no external references: the folder can be copied or served as it is.
The folder's files are written together, atomically, through
`symgrasp.reporting.owned_files`: its manifest names what the report wrote, so a rewrite
replaces and removes only those (a previous report's images), never a file of the user's.

Sections:
- the summary tables, the Markdown of `symgrasp.reporting.report.summary_text` (per
  planner, concave and convex objects, per varied mass, grip force and camera error, per
  object, the failure reasons; 95 % Wilson intervals from `symgrasp.reporting.statistics`)
  rendered as HTML (`markdown_html`), or the friction experiment's tables for a sweep;
- the plots: success against mu, per object, and against each varied condition;
- the failure gallery: per failed episode (in results order) its object, planner, seed and
  conditions, the failure's kind, detail and phase, the wrist thumbnail with the planned
  grasp, the frame at the failure, and a link to its video when one was recorded (a file
  ``<object>_seed<N>.mp4`` in ``videos_dir``, the names `symgrasp video --objects` writes).
"""

from __future__ import annotations

import html
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from symgrasp.reporting.owned_files import FolderUpdate, OwnedFolder
from symgrasp.reporting.plots import (
    condition_values,
    plot_per_object,
    plot_success_vs,
    plot_success_vs_mu,
)
from symgrasp.reporting.report import VARIED, results_provenance, summary_text
from symgrasp.reporting.statistics import failure_kind
from symgrasp.tasks.errors import EvaluationError
from symgrasp.tasks.gallery import gallery_images

RECORD_KEYS = ("object", "planner", "mu", "success")  # what every episode record has
STYLE = """
body { font-family: sans-serif; margin: 2em auto; max-width: 75em; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.6em; text-align: left; }
th { background: #eee; }
img.plot { max-width: 100%; margin: 0.5em 0; }
.failure { border: 1px solid #ccc; border-radius: 4px; padding: 0.6em; margin: 0.8em 0;
           display: flex; gap: 1em; align-items: flex-start; }
.failure figure { margin: 0; font-size: 0.8em; color: #555; }
.failure .text { min-width: 20em; }
.kind { font-weight: bold; color: #a01010; }
"""


def report_dir(results_path: str | Path) -> Path:
    """The report folder of a results file by default: ``<stem>.report/`` beside it."""
    results_path = Path(results_path)
    return results_path.with_name(results_path.with_suffix("").name + ".report")


def check_records(records: Sequence[Any], path: str | Path) -> None:
    """Refuses a file whose lines are not episode records (one line naming the first).

    Raises:
        EvaluationError: no records, or a line without `RECORD_KEYS`.
    """
    if not records:
        raise EvaluationError(f"{path}: no episodes to report")
    for number, record in enumerate(records, start=1):
        missing = [k for k in RECORD_KEYS if not isinstance(record, dict) or k not in record]
        if missing:
            raise EvaluationError(
                f"{path}:{number}: not an episode record (no {', '.join(missing)})"
            )


def write_html_report(
    records: Sequence[dict[str, Any]],
    results_path: str | Path,
    out_dir: str | Path,
    videos_dir: str | Path | None = None,
) -> Path:
    """Writes the report of a results file into ``out_dir``; returns ``index.html``'s path.

    Args:
        records: the results file's records, in its order (`batch.load_records`).
        results_path: that file (named on the page with its line count and SHA-256).
        out_dir: the report's folder (created; its index, plots and gallery replaced).
        videos_dir: where episode videos were recorded, or None (no links).

    Raises:
        EvaluationError: no records, a line that is not an episode record, or records
            that are not the file's lines.
    """
    check_records(records, results_path)
    out_dir = Path(out_dir)
    sweep = all("ratio" in r for r in records)
    provenance = results_provenance(results_path, len(records))
    with report_folder(out_dir).updating() as update:
        if sweep:
            from symgrasp.reporting.friction_report import report_text

            text, plots = report_text(records), []
        else:
            text, plots = summary_text(records), write_plots(records, update.write)
        head, _, rest = text.partition("\n")
        parts = [
            "<!DOCTYPE html>",
            '<html lang="en"><head><meta charset="utf-8">',
            f"<title>{html.escape(head.lstrip('# '))}</title>",
            f"<style>{STYLE}</style></head><body>",
            markdown_html(head),
            f"<p>{markdown_inline(provenance)}</p>",
            '<p><a href="#plots">Plots</a> · <a href="#gallery">Failure gallery</a></p>',
            markdown_html(rest),
            '<h2 id="plots">Plots</h2>',
        ]
        parts += [f'<img class="plot" src="{n}" alt="{n}">' for n in plots] or ["<p>none</p>"]
        parts += gallery_html(records, update, out_dir, videos_dir)
        parts.append("</body></html>")
        index = update.write_text("index.html", "\n".join(parts) + "\n")
        update.remove_stale()  # a previous report's images and plots (ours only)
    return index


def report_folder(out_dir: str | Path) -> OwnedFolder:
    """A report's folder: the files the report writes there are symgrasp's (`OwnedFolder`)."""
    return OwnedFolder(out_dir, "--out")


def check_report_folder(out_dir: str | Path) -> None:
    """Refuses, before any work, a report folder the report cannot write in, or one where
    a file the report may write (its index, a plot, a gallery image) is the user's.

    Raises:
        PathError, OwnershipError: one line naming the path.
    """
    from symgrasp.sim.paths import output_dir

    out_dir = output_dir(out_dir, "report folder")
    names = ["index.html", "per_object.png", *(f"success_vs_{n}.png" for n in ("mu", *VARIED))]
    gallery = out_dir / "gallery"
    if gallery.is_dir():
        names += sorted(f"gallery/{p.name}" for p in gallery.glob("[0-9]*_*.jpg"))
    report_folder(out_dir).check(names)


def write_plots(
    records: Sequence[dict[str, Any]], write: Callable[[str, Callable[[Path], object]], Path]
) -> list[str]:
    """The evaluation plots as PNG files, each through ``write(name, produce)``
    (`FolderUpdate.write`); returns their file names."""
    names = ["success_vs_mu.png", "per_object.png"]
    write(names[0], lambda tmp: plot_success_vs_mu(records, tmp))
    write(names[1], lambda tmp: plot_per_object(records, tmp))
    for name in VARIED:
        if len(condition_values(records, name)) > 1:
            names.append(f"success_vs_{name}.png")
            write(names[-1], lambda tmp, name=name: plot_success_vs(records, name, tmp))
    return names


def gallery_html(
    records: Sequence[dict[str, Any]],
    update: FolderUpdate,
    out_dir: Path,
    videos_dir: str | Path | None,
) -> list[str]:
    """The failure gallery's HTML, writing each failure's thumbnails to ``gallery/``
    through the report folder's update."""
    failed = [(n, r) for n, r in enumerate(records, start=1) if not r["success"]]
    parts = [f'<h2 id="gallery">Failure gallery ({len(failed)} failures)</h2>']
    if not failed:
        parts.append("<p>none</p>")
    for number, record in failed:
        parts += _failure_html(number, record, update, out_dir, videos_dir)
    return parts


def _failure_html(
    number: int,
    record: dict[str, Any],
    update: FolderUpdate,
    out_dir: Path,
    videos_dir: str | Path | None,
) -> list[str]:
    failure = record.get("failure") or {}
    phase = failure.get("phase") or "-"
    detail = failure.get("detail") or ""
    lines = [
        f"<b>{html.escape(str(record['object']))}</b> · {html.escape(str(record['planner']))}"
        f" · seed {html.escape(str(record.get('seed', '-')))} · line {number}",
        f'<span class="kind">{html.escape(failure_kind(record))}</span>'
        f"{': ' + html.escape(detail) if detail else ''} (phase {html.escape(phase)})",
        html.escape(conditions_text(record)),
    ]
    video = _video(record, videos_dir, out_dir)
    if video is not None:
        lines.append(f'<a href="{html.escape(video)}">video</a>')
    parts = [f'<div class="failure" id="failure-{number}">']
    parts.append('<div class="text">' + "<br>".join(lines) + "</div>")
    try:
        images = gallery_images(record)
    except (ValueError, UnicodeError):
        images = {}
        parts.append("<p>(gallery images unreadable)</p>")
    gallery = record.get("gallery") or {}
    captions = {
        "wrist": f"wrist camera, {gallery.get('wrist_source', '?')} view, planned grasp",
        "frame": f"at the failure (end of {gallery.get('frame_phase', '?')})",
    }
    for name, data in images.items():
        file = f"gallery/{number:05d}_{name}.jpg"
        update.write_bytes(file, data)
        parts.append(
            f'<figure><img src="{file}" alt="{name}"><figcaption>'
            f"{html.escape(captions[name])}</figcaption></figure>"
        )
    if not images and "gallery" not in record:
        parts.append("<p>(no pictures recorded)</p>")
    parts.append("</div>")
    return parts


def conditions_text(record: dict[str, Any]) -> str:
    """The conditions of an episode in one line: mu, mass, grip force, camera error, look."""
    parts = [f"mu {float(record['mu']):g}"]
    if record.get("mass") is not None:
        parts.append(f"mass {float(record['mass']):.3g} kg")
    if record.get("grip_force") is not None:
        parts.append(f"grip {float(record['grip_force']):g} N")
    size = (record.get("camera_error") or {}).get("size")
    if size:
        parts.append(f"camera error {1e3 * size[0]:g} mm {57.29577951308232 * size[1]:.3g} deg")
    visual = (record.get("visual") or {}).get("mode")
    if visual and visual != "default":
        parts.append(f"visual {visual}")
    return ", ".join(parts)


def _video(record: dict[str, Any], videos_dir: str | Path | None, out_dir: Path) -> str | None:
    """The relative link to the episode's video in ``videos_dir``, if it is there."""
    if videos_dir is None:
        return None
    path = Path(videos_dir) / f"{Path(str(record['object'])).stem}_seed{record.get('seed')}.mp4"
    if not path.is_file():
        return None
    return Path(os.path.relpath(path.resolve(), out_dir.resolve())).as_posix()


def markdown_html(text: str) -> str:
    """HTML of the Markdown `report.summary_text` writes: ``#``/``##`` headings, tables
    (a header row, a ``|---|`` rule, rows) and paragraphs; inline code and emphasis."""
    out: list[str] = []
    table: list[list[str]] = []

    def flush() -> None:
        if not table:
            return
        header, *rows = table
        out.append("<table><tr>" + "".join(f"<th>{c}</th>" for c in header) + "</tr>")
        out.extend("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
        out.append("</table>")
        table.clear()

    for line in text.splitlines():
        stripped = line.strip()
        if stripped.startswith("|"):
            cells = [c.strip() for c in stripped.strip("|").split("|")]
            if not all(set(c) <= {"-", ":"} and c for c in cells):  # not the rule row
                table.append([markdown_inline(c) for c in cells])
            continue
        flush()
        if stripped.startswith("## "):
            out.append(f"<h2>{markdown_inline(stripped[3:])}</h2>")
        elif stripped.startswith("# "):
            out.append(f"<h1>{markdown_inline(stripped[2:])}</h1>")
        elif stripped:
            out.append(f"<p>{markdown_inline(stripped)}</p>")
    flush()
    return "\n".join(out)


def markdown_inline(text: str) -> str:
    """Escaped text with ``code`` spans as <code>."""
    pieces = html.escape(text).split("`")
    return "".join(f"<code>{p}</code>" if i % 2 else p for i, p in enumerate(pieces))
