"""The `symgrasp` dispatcher: help, unknown commands."""

import pytest

from symgrasp.scripts.cli import main


def test_help_exits_zero(capsys):
    assert main(["--help"]) == 0
    assert "figures" in capsys.readouterr().out


def test_no_command_is_an_error(capsys):
    assert main([]) == 2


def test_unknown_command_is_an_error():
    with pytest.raises(SystemExit) as exc:
        main(["frobnicate"])
    assert exc.value.code == 2


def test_negative_seed_is_a_one_line_error(capsys):
    assert main(["episode", "--seed", "-1"]) == 2
    err = capsys.readouterr().err
    assert "--seed: a seed is an integer from 0" in err and err.count("\n") == 1
    assert main(["evaluate", "--objects", "box", "--trials", "1", "--seed", "-1"]) == 2
    assert "--seed: a seed is an integer from 0" in capsys.readouterr().err


def test_pictures_must_be_png(tmp_path, capsys):
    import cv2
    import numpy as np

    image = np.full((120, 160, 3), 90, np.uint8)
    cv2.ellipse(image, (80, 60), (30, 18), 20, 0, 360, (230, 200, 60), -1)
    path = tmp_path / "ellipse.png"
    cv2.imwrite(str(path), image)
    assert main(["plan", str(path), "--overlay", str(tmp_path / "o.jpg")]) == 2
    assert "does not end in .png" in capsys.readouterr().err


def test_unwritable_output_path_is_a_one_line_error(tmp_path, capsys):
    # --out names a directory: the evaluation cannot open its JSON lines file
    assert main(["evaluate", "--objects", "box", "--trials", "1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("symgrasp evaluate: ") and str(tmp_path) in err[-1]


def test_sigterm_exits_143_and_ctrl_c_130(monkeypatch, capsys):
    import os
    import signal

    from symgrasp.scripts.commands import evaluate

    def killed(args):
        os.kill(os.getpid(), signal.SIGTERM)  # delivered to the handler main installed
        raise AssertionError("SIGTERM did not stop the command")

    def interrupted(args):
        raise KeyboardInterrupt

    before = signal.getsignal(signal.SIGTERM)
    monkeypatch.setattr(evaluate, "run", killed)
    assert main(["evaluate"]) == 143
    assert capsys.readouterr().err == "symgrasp evaluate: terminated (SIGTERM)\n"
    assert signal.getsignal(signal.SIGTERM) == before  # restored after the command
    monkeypatch.setattr(evaluate, "run", interrupted)
    assert main(["evaluate"]) == 130
    assert capsys.readouterr().err == "symgrasp evaluate: interrupted\n"


@pytest.mark.parametrize(
    "argv",
    [
        ["video", "--object", "box", "--out", "{tmp}/x.avi"],
        ["episode", "--object", "box", "--video", "{tmp}/out.avi"],
    ],
)
def test_videos_must_be_mp4(tmp_path, capfd, argv):
    """Refused before any episode runs: one line, exit 2, nothing written (issue 12)."""
    assert main([a.format(tmp=tmp_path) for a in argv]) == 2
    err = capfd.readouterr().err
    assert err.count("\n") == 1 and "does not end in .mp4" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "argv",
    [
        ["video", "--object", "nosuch", "--out", "{tmp}/v/x.mp4"],
        ["episode", "--object", "nosuch", "--video", "{tmp}/v/e.mp4"],
    ],
)
def test_video_of_a_bad_object_leaves_no_file(tmp_path, capfd, argv):
    """It left a 261-byte MP4 and printed ffmpeg's log (issue 12)."""
    assert main([a.format(tmp=tmp_path) for a in argv]) == 2
    err = capfd.readouterr().err
    assert err.count("\n") == 1 and "unknown object 'nosuch'" in err
    assert [p for p in tmp_path.rglob("*") if p.is_file()] == []
