"""The import rule: planner < sim < controllers < tasks < reporting < running < bench <
scripts (the command lines) and the package's API (symgrasp/__init__.py).

Every module's import statements (top level and inside functions) are read with `ast`;
a module may import its own layer and the layers below it, never one above. planner/
also never imports mujoco (or dm_control, mink): it plans from any camera image.
"""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# Layer of a module, by its dotted name's longest matching prefix; higher imports lower.
LAYERS = {
    "symgrasp.planner": 0,
    "symgrasp.sim": 1,
    "symgrasp.controllers": 2,
    "symgrasp.tasks": 3,
    "symgrasp.reporting": 4,
    "symgrasp.running": 5,
    "symgrasp.bench": 6,
    "symgrasp.scripts": 7,
    "symgrasp": 7,  # symgrasp/__init__.py: the public API, imported lazily
}
# Where each package's sources are in the checkout (the wheel maps them into symgrasp).
SOURCES = {
    "symgrasp.planner": "planner",
    "symgrasp.sim": "sim",
    "symgrasp.controllers": "controllers",
    "symgrasp.scripts": "scripts",
    "symgrasp": "symgrasp",
}
SIMULATORS = ("mujoco", "dm_control", "mink")


def layer_prefix(module: str) -> str | None:
    """The longest prefix of a dotted module name that names a layer, or None."""
    parts = module.split(".")
    for n in range(len(parts), 0, -1):
        prefix = ".".join(parts[:n])
        if prefix in LAYERS:
            return prefix
    return None


def layer_of(module: str) -> int | None:
    """The layer of a dotted module name, or None for a module outside the project."""
    prefix = layer_prefix(module)
    return None if prefix is None else LAYERS[prefix]


def imported_modules(source: str) -> list[tuple[int, str]]:
    """(line, dotted name) of every import in `source`, relative imports excluded.

    ``from a import b`` counts as ``a.b`` when that names a more specific layer than ``a``
    (``from scripts import commands`` imports the commands layer), else as ``a``.
    """
    names = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            base = layer_prefix(node.module) or ""
            deeper = [
                f"{node.module}.{alias.name}"
                for alias in node.names
                if len(layer_prefix(f"{node.module}.{alias.name}") or "") > len(base)
            ]
            names += [(node.lineno, n) for n in deeper] or [(node.lineno, node.module)]
    return sorted(names)


def violations(module: str, source: str) -> list[str]:
    """Imports in `source` (the text of `module`) that point to a higher layer."""
    own = layer_of(module)
    found = []
    for line, name in imported_modules(source):
        target = layer_of(name)
        if target is not None and target > own:
            found.append(f"{module}:{line} imports {name}")
    return found


def project_modules() -> list[tuple[str, Path]]:
    """(dotted name, path) of every module of the package, named as installed."""
    modules = []
    for package, folder in SOURCES.items():
        for path in sorted((ROOT / folder).rglob("*.py")):
            rel = path.relative_to(ROOT / folder).with_suffix("")
            parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
            modules.append((".".join([package, *parts]), path))
    return modules


def test_the_walk_sees_every_package_and_module():
    names = {name for name, _ in project_modules()}
    for expected in (
        "symgrasp.planner.grasps",
        "symgrasp.planner.baselines",
        "symgrasp.sim.scene",
        "symgrasp.controllers.sequence",
        "symgrasp.tasks.episode",
        "symgrasp.scripts.commands.plan",
        "symgrasp.scripts.cli",
    ):
        assert expected in names
    assert all(layer_of(name) is not None for name in names)


def test_the_check_catches_an_upward_import():
    # The rule is only worth something if it can fail: imports written the ways they occur.
    upward = (
        "import numpy\n"
        "from symgrasp.controllers.rig import Rig\n"
        "def f():\n"
        "    import symgrasp.tasks.episode\n"
        "    from symgrasp.scripts import commands\n"
    )
    found = violations("symgrasp.sim.scene", upward)
    assert found == [
        "symgrasp.sim.scene:2 imports symgrasp.controllers.rig",
        "symgrasp.sim.scene:4 imports symgrasp.tasks.episode",
        "symgrasp.sim.scene:5 imports symgrasp.scripts",
    ]
    assert violations("symgrasp.scripts.commands.plan", upward) == []
    assert violations("symgrasp.tasks.x", "from symgrasp.scripts.commands import plan\n") == [
        "symgrasp.tasks.x:1 imports symgrasp.scripts.commands",
    ]
    assert violations("symgrasp.tasks.x", "from symgrasp.running import batch\n") == [
        "symgrasp.tasks.x:1 imports symgrasp.running",
    ]


def test_no_layer_imports_a_higher_one():
    found = []
    for name, path in project_modules():
        found += violations(name, path.read_text(encoding="utf-8"))
    assert found == [], "upward imports:\n" + "\n".join(found)


def test_planner_sources_never_name_a_simulator():
    found = []
    for name, path in project_modules():
        if not name.startswith("symgrasp.planner"):
            continue
        for line, module in imported_modules(path.read_text(encoding="utf-8")):
            if module.split(".")[0] in SIMULATORS:
                found.append(f"{name}:{line} imports {module}")
    assert found == []


def test_importing_every_planner_module_and_the_plan_command_loads_no_mujoco():
    planner = [name for name, _ in project_modules() if name.startswith("symgrasp.planner")]
    assert "symgrasp.planner.baselines" in planner and "symgrasp.planner.registration" in planner
    code = (
        "import importlib, sys\n"
        f"for name in {[*planner, 'symgrasp.scripts.commands.plan']!r}:\n"
        "    importlib.import_module(name)\n"
        f"bad = [m for m in {SIMULATORS!r} if m in sys.modules]\n"
        "assert not bad, f'imported {bad}'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


@pytest.mark.parametrize(
    "name",
    [
        "symgrasp.tasks.episode",
        "symgrasp.reporting.html_report",
        "symgrasp.running.batch",
        "symgrasp.bench.episode",
        "symgrasp.scripts.commands.evaluate",
    ],
)
def test_the_top_layers_import(name):
    assert importlib.import_module(name) is not None


def test_import_symgrasp_is_light():
    """The package's API is imported on first use: ``import symgrasp`` loads no simulator,
    no planner and no gymnasium (a command line pays only for what it uses)."""
    code = (
        "import sys, symgrasp\n"
        "heavy = [m for m in ('mujoco', 'dm_control', 'mink', 'cv2', 'scipy', 'gymnasium',"
        " 'symgrasp.planner.grasps') if m in sys.modules]\n"
        "assert not heavy, heavy\n"
        "assert callable(symgrasp.plan_image) and 'mujoco' not in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


MAX_MODULE_LINES = 400  # small modules, one concept each (tests included)


def test_no_module_is_over_400_lines():
    folders = ("planner", "sim", "controllers", "scripts", "symgrasp", "tests")
    long = {
        str(path.relative_to(ROOT)): n
        for folder in folders
        for path in (ROOT / folder).rglob("*.py")
        if (n := len(path.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES
    }
    assert not long, f"modules over {MAX_MODULE_LINES} lines: {long}"
