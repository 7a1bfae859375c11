"""The distribution as a user installs it: a wheel of one import name that carries its robot.

The wheel is built from a clean copy of the checkout (so no stale build/ folder leaks into
it); the slow test installs it with the lock's versions into a new venv outside the
checkout and runs the command line and Gymnasium from another directory.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
LEFT_OUT = (".git", ".venv", ".venv-latest", "build", "out", "dist", "__pycache__", "*.egg-info")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel `pip wheel --no-deps .` builds from a clean copy of the checkout."""
    base = tmp_path_factory.mktemp("wheel")
    source = base / "src"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(*LEFT_OUT))
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
         "-w", str(base / "dist"), str(source)],
        check=True, capture_output=True,
    )  # fmt: skip
    (path,) = (base / "dist").glob("symgrasp-*.whl")
    return path


def test_the_wheel_installs_one_package_with_its_assets(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    top = {name.split("/")[0] for name in names}
    info = [t for t in top if t.endswith(".dist-info")]
    assert top == {"symgrasp", *info} and len(info) == 1
    for path in (
        "symgrasp/assets/adept1/adept1.xml",
        "symgrasp/assets/adept1/scene.xml",
        "symgrasp/assets/objects/l_bracket.stl",
        "symgrasp/planner/grasps.py",
        "symgrasp/sim/robot.py",
        "symgrasp/controllers/sequence.py",
        "symgrasp/tasks/episode.py",
        "symgrasp/running/batch.py",
        "symgrasp/scripts/cli.py",
    ):
        assert path in names, path
    # every asset of the checkout is in the wheel; no test, no stray top-level module
    assets = {
        f"symgrasp/assets/{p.relative_to(ROOT / 'assets').as_posix()}"
        for p in (ROOT / "assets").rglob("*")
        if p.is_file() and "__pycache__" not in p.parts
    }
    assert assets <= set(names)
    assert not [n for n in names if n.startswith("symgrasp/tests") or "/tests/" in n]
    entry_points = zipfile.ZipFile(wheel).read(f"{info[0]}/entry_points.txt").decode()
    assert "symgrasp = symgrasp.scripts.cli:main" in entry_points


@pytest.mark.slow
def test_the_installed_wheel_runs_an_episode_and_plans_outside_the_checkout(wheel, tmp_path):
    """A new venv outside the checkout, the lock's versions and the wheel; from a folder
    that is not the checkout: `symgrasp episode --json` succeeds, `symgrasp plan` plans
    an image, and Gymnasium makes the env by name."""
    import cv2

    venv = tmp_path / "venv"
    uv = Path(sys.executable).parent / "uv"
    subprocess.run([str(uv), "venv", "-q", "--python", sys.executable, str(venv)], check=True)
    python = venv / "bin" / "python"
    install = [str(uv), "pip", "install", "-q", "--python", str(python), "--no-deps"]
    subprocess.run([*install, "-r", str(ROOT / "requirements.lock")], check=True)
    subprocess.run([*install, str(wheel)], check=True)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["MUJOCO_GL"] = "egl"

    def run(*args: str) -> str:
        done = subprocess.run(
            args, cwd=elsewhere, env=env, capture_output=True, text=True, timeout=600
        )
        assert done.returncode == 0, done.stderr
        return done.stdout

    where = run(str(python), "-c", "import symgrasp.sim.robot as r; print(r.ASSET_DIR)")
    assert Path(where.strip()).is_relative_to(venv)  # the robot comes from the wheel
    import json

    symgrasp = str(venv / "bin" / "symgrasp")
    record = json.loads(run(symgrasp, "episode", "--object", "box", "--json"))
    assert record["success"] is True, record["failure_reason"]
    image = np.full((240, 320, 3), 40, np.uint8)
    cv2.ellipse(image, (160, 120), (70, 40), 20, 0, 360, (230, 230, 230), -1)
    cv2.imwrite(str(elsewhere / "ellipse.png"), image)
    plan = json.loads(run(symgrasp, "plan", "ellipse.png", "--json"))
    assert plan["objects"][0]["grasps"]
    code = (
        "import gymnasium\nenv = gymnasium.make('symgrasp:symgrasp/Grasp-v0')\nprint(env.spec.id)"
    )
    assert run(str(python), "-c", code).strip() == "symgrasp/Grasp-v0"
