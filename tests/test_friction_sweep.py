"""The friction experiment: the sweep's specs (`symgrasp.running.friction_sweep`), the
reference grasp registered onto the outline seen and executed (`symgrasp.tasks.friction`,
`symgrasp.planner.registration`), and the report computed from the lines."""

from __future__ import annotations

import re
import types

import numpy as np
import pytest

from symgrasp.tasks.errors import EvaluationError
from symgrasp.tasks.spec import EpisodeSpec, trial_seed
from tests.batch_fakes import count


def test_sweep_specs_set_mu_to_ratio_times_the_reference(monkeypatch):
    from symgrasp.running import friction_sweep as sweep
    from symgrasp.tasks import friction as fx

    reference = types.SimpleNamespace(mu_required=0.25)
    monkeypatch.setattr(fx, "reference_grasp", lambda name: reference)
    monkeypatch.setattr(sweep, "load_object", lambda name: types.SimpleNamespace(concave=True))
    specs = sweep.sweep_specs(["smile", "bell"], (0.5, 1.0, 2.0), trials=2, seed=3)
    assert len(specs) == 2 * 2 * 3
    assert [s.mu for s in specs[:3]] == [0.125, 0.25, 0.5]
    assert all(s.seed == trial_seed(3, s.trial) for s in specs)
    assert {s.planner for s in specs} == {"type2a"}
    with pytest.raises(EvaluationError, match="ratio"):
        sweep.sweep_specs(["smile"], (1.0, 0.0), trials=1, seed=0)


def test_register_outline_recovers_a_known_rigid_motion():
    from symgrasp.planner.bspline import Contour
    from symgrasp.planner.registration import register_outline
    from symgrasp.planner.shapes import get_outline

    outline = 0.035 * get_outline("smile").points
    rng = np.random.default_rng(4)
    for theta in (0.3, 2.5, -2.0):
        R = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
        t = np.array([0.45, 0.2])
        seen = outline @ R.T + t + rng.normal(0, 2e-4, outline.shape)  # 0.2 mm noise
        R_est, t_est, rms = register_outline(outline, Contour.fit(seen))
        assert np.arctan2(R_est[1, 0], R_est[0, 0]) == pytest.approx(theta, abs=5e-3)
        np.testing.assert_allclose(t_est, t, atol=3e-4)
        assert rms < 4e-4


def test_friction_episode_executes_the_registered_reference_grasp(monkeypatch):
    # A stand-in for run_episode that plans like the real one: it applies the planner it is
    # handed to the smile as seen at a known pose.
    from symgrasp.planner.bspline import Contour
    from symgrasp.planner.gripper import ParallelJawGripper
    from symgrasp.planner.shapes import get_outline
    from symgrasp.tasks import friction as fx

    outline = 0.035 * get_outline("smile").points
    gripper = ParallelJawGripper(0.015, 0.025, 0.1, 0.01)
    reference = fx.best_type2(Contour.fit(outline), gripper)
    assert reference.kind == "2a" and reference.accessible and reference.mu_required > 0
    monkeypatch.setattr(fx, "reference_grasp", lambda name: reference)
    monkeypatch.setattr(fx, "load_object", lambda name: types.SimpleNamespace(outline=outline))
    theta, t = 1.1, np.array([0.4, 0.25])
    R = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    seen = Contour.fit(outline @ R.T + t)
    executed = []

    def fake_run_episode(config, planner):
        grasp = planner(seen, gripper, config.mu)
        executed.append(grasp)
        return types.SimpleNamespace(to_dict=lambda: {"success": True, "failure_reason": None})

    monkeypatch.setattr(fx, "run_episode", fake_run_episode)
    record = fx.run_friction_spec(EpisodeSpec(0, "smile", 0, 1, 0.1, "type2a", True))
    assert record["ratio"] == pytest.approx(0.1 / reference.mu_required, abs=1e-4)
    assert record["registration_rms"] < 1e-4 and record["registered"]
    np.testing.assert_allclose(
        record["contacts_planned"], [R @ reference.p1 + t, R @ reference.p2 + t], atol=2e-4
    )
    # the sequence got the reference grasp carried by the rigid motion: its contacts and
    # its closing direction (the common normal, along which the jaws close)
    jaw = executed[0]
    np.testing.assert_allclose([jaw.p1, jaw.p2], record["contacts_planned"], atol=1e-12)
    closing = R @ np.array([np.cos(reference.angle), np.sin(reference.angle)])
    assert np.array([np.cos(jaw.angle), np.sin(jaw.angle)]) @ closing == pytest.approx(1.0)
    assert jaw.width == reference.width
    assert jaw.mu_required == reference.mu_required


def test_friction_report_matches_the_lines(tmp_path):
    from symgrasp.reporting.friction_report import report_text, write_report

    rng = np.random.default_rng(2)
    records = []
    for name, mu_ref in (("smile", 0.2), ("bell", 0.3)):
        for ratio in (0.5, 1.0, 2.0):
            for trial in range(4):
                ok = bool(rng.random() < 0.9)
                as_planned = ok and bool(rng.random() < ratio / 2)
                records.append(
                    {
                        "held_as_planned": as_planned,
                        "contact_offset": 1e-3 * (1 + trial) if as_planned else 0.02,
                        "object": name,
                        "ratio": ratio,
                        "mu": ratio * mu_ref,
                        "success": ok,
                        "failure": None if ok else {"kind": "slip"},
                        "mu_required_reference": mu_ref,
                        "registration_rms": 1e-4 * (trial + 1),
                        "registered": True,
                        "trial": trial,
                    }
                )
    # an episode without a registered grasp is left out of the tables and counted apart
    lost = {**records[0], "registered": False, "success": False}
    lost["failure"] = {"kind": "lost the object"}
    text = report_text([*records, lost])
    assert "Left out (no registered grasp): 1 episodes: lost the object x1." in text
    closed_section, rest = text.split("## Held at the planned contacts")
    held_section, success_section = rest.split("## Lifted and held")
    closed_records = [{**r, "success": r["contact_offset"] < 0.003} for r in records]
    held_records = [{**r, "success": r["held_as_planned"]} for r in records]
    for section, scored in (
        (closed_section, closed_records),
        (held_section, held_records),
        (success_section, records),
    ):
        for name in ("smile", "bell", "all"):
            row = next(line for line in section.splitlines() if line.startswith(f"| {name}"))
            cells = [(int(a), int(b)) for a, b in re.findall(r"\((\d+)/(\d+)\)", row)]
            where = {} if name == "all" else {"object": name}
            assert cells == [count(scored, ratio=x, **where) for x in (0.5, 1.0, 2.0)]
    assert "0.25 (max 0.40)" in text  # registration residual [mm]: median, max of 0.1..0.4
    for name in ("smile", "bell"):
        row = next(line for line in text.splitlines() if "contact offset" in line and name in line)
        mine = [r for r in records if r["object"] == name]
        expected = [
            f"{1e3 * np.median([r['contact_offset'] for r in mine if r['ratio'] == x]):.1f}"
            for x in (0.5, 1.0, 2.0)
        ]
        assert re.findall(r"\| ([\d.]+)\s", row) == expected
    paths = write_report(records, tmp_path / "fr.jsonl")
    assert paths["plot"].read_bytes()[:4] == b"\x89PNG"
