"""The README's Python example runs as it stands (in a fresh interpreter, in a scratch
folder), and its numbers are the API's: a plan with grasps, a successful episode and an
evaluation of two planners."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def readme_block(heading: str) -> str:
    """The first ```python block after the README heading ``heading``."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text[text.index(heading) :]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_readme_python_example_runs_as_it_stands(tmp_path):
    code = readme_block("## From Python")
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    kind, success, evaluated = done.stdout.strip().splitlines()
    assert kind.split()[0] == "1"  # an ellipse's best grasp is type 1, across its minor axis
    assert success == "True None"
    assert evaluated == "[('symmetry', True), ('pca', True)]"
    assert (tmp_path / "out" / "api.jsonl").read_text().count("\n") == 2
