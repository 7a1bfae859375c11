"""Clearing a table (symgrasp.controllers.clearing, symgrasp.tasks.clearing, symgrasp clear)."""

import json

import numpy as np
import pytest

from symgrasp.scripts.cli import main
from symgrasp.sim.drop_bin import DEFAULT_BIN
from symgrasp.sim.errors import SimError
from symgrasp.sim.workspace import TABLE_HEIGHT
from symgrasp.tasks.clear_config import ClearConfig, random_objects
from symgrasp.tasks.clear_record import PickRecord
from symgrasp.tasks.clearing import ClearEpisode, _rescored, run_clear


def test_a_clear_episode_on_three_objects_empties_the_table():
    record = run_clear(ClearConfig(("egg", "box", "ellipse"), seed=0))
    assert record.success, record.to_dict()
    assert sorted(record.in_bin) == ["box", "egg", "ellipse"]
    assert record.left == () and record.knocked_off == ()
    done, tried = record.pick_success
    assert done == 3 and tried == 3
    assert record.picks_per_hour == pytest.approx(3600 * 3 / record.sim_time)
    # each object was picked once, and its grasp recorded
    assert sorted(p.object for p in record.picks) == ["box", "egg", "ellipse"]
    assert all(p.grasp is not None for p in record.picks)


def test_an_object_too_wide_for_the_jaws_is_tried_once_and_left():
    """A 95 mm disc needs 115 mm of the jaws' 100 mm whichever way: with no neighbour that
    could move away, one look and one plan, then the robot gives up (no retries)."""
    record = run_clear(ClearConfig(("circle",), size=0.095, seed=0))
    assert not record.success and record.left == ("circle",)
    assert len(record.picks) == 1
    pick = record.picks[0]
    assert not pick.attempted and pick.failure.kind in ("no accessible grasp", "object too wide")
    assert record.pick_success == (0, 0)


def test_the_bin_holds_what_is_inside_its_walls_only():
    cx, cy = DEFAULT_BIN.centre
    hx, hy = DEFAULT_BIN.inner_half
    z = TABLE_HEIGHT + 0.02
    assert DEFAULT_BIN.contains(np.array([cx, cy, z]), TABLE_HEIGHT)
    assert DEFAULT_BIN.contains(np.array([cx + 0.99 * hx, cy - 0.99 * hy, z]), TABLE_HEIGHT)
    assert not DEFAULT_BIN.contains(np.array([cx + 1.01 * hx, cy, z]), TABLE_HEIGHT)
    assert not DEFAULT_BIN.contains(np.array([cx, cy, TABLE_HEIGHT - 0.1]), TABLE_HEIGHT)
    spots = DEFAULT_BIN.drop_spots
    assert len(spots) == 4 and all(DEFAULT_BIN.contains(np.r_[s, z], TABLE_HEIGHT) for s in spots)


def test_objects_are_scored_where_they_are():
    episode = ClearEpisode(ClearConfig(("egg", "box"), seed=1))
    scene = episode.scene
    assert [episode.where(k) for k in range(2)] == ["table", "table"]
    scene.place(1, np.r_[DEFAULT_BIN.centre, TABLE_HEIGHT + 0.03], np.array([1.0, 0, 0, 0]))
    assert episode.where(1) == "bin"
    scene.place(0, np.array([0.5, 0.0, TABLE_HEIGHT - 0.2]), np.array([1.0, 0, 0, 0]))
    assert episode.where(0) == "off"


def test_a_pick_whose_object_left_the_bin_is_rescored_a_failure():
    picks = [
        PickRecord("apple", True, None, None, True, 2, 8.0),
        PickRecord("box", True, None, None, True, 1, 8.0),
        PickRecord("apple", True, None, None, True, 0, 8.0),
        PickRecord("egg", True, None, None, True, 0, 8.0),
    ]
    out = _rescored(picks, {"apple": "bin", "box": "bin", "egg": "table"})
    assert [p.success for p in out] == [False, True, True, False]
    assert out[0].failure.kind == "dropped outside the bin"


def test_random_tables_are_reproducible_and_mixed():
    a, b = random_objects(8, 11), random_objects(8, 11)
    assert a == b and len(a) == 8
    assert random_objects(8, 12) != a
    many = random_objects(10, 5) + random_objects(10, 6)
    novel = [n for n in many if n.startswith("novel:")]
    assert 0 < len(novel) < len(many)
    assert all(1000 <= int(n.split(":")[1]) < 2000 for n in novel)  # the report range


def test_bad_tables_are_one_line_errors(capsys):
    with pytest.raises(SimError, match="1 to 10 objects"):
        ClearConfig(())
    with pytest.raises(SimError, match="unknown planner"):
        ClearConfig(("egg",), planner="nope")
    assert main(["clear", "--random", "0"]) == 2
    assert "--random must be from 1 to 10, got 0" in capsys.readouterr().err
    assert main(["clear", "--objects", "egg,no_such_object"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no_such_object" in err


def test_clear_command_writes_its_record(tmp_path, capsys):
    out = tmp_path / "clear.json"
    assert main(["clear", "--objects", "box", "--seed", "2", "--record", str(out)]) == 0
    text = capsys.readouterr().out
    assert "pick 1: box: in the bin" in text and "cleared: 1/1 in the bin" in text
    record = json.loads(out.read_text())
    assert record["task"] == "clear" and record["success"] is True
    assert record["in_bin"] == ["box"] and len(record["picks"]) == 1
