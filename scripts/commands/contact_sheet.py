"""`symgrasp contact-sheet`: every built-in object on the table, seen from the wrist camera.

Each object gets its own scene (seeded pose in the workspace, settled); the arm is then
posed with the quill raised so that the wrist camera is straight above the object's
centre of mass (closed-form SCARA inverse kinematics, `symgrasp.controllers.scara`), and the wrist
camera's 640 x 480 image is shrunk into a labelled grid cell. Output: one PNG, its path
checked before the first scene is built and the file written atomically
(`symgrasp.sim.atomic`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import mujoco
import numpy as np

from symgrasp.controllers.scara import ScaraKinematics
from symgrasp.controllers.wrist import Wrist
from symgrasp.scripts.options import seed
from symgrasp.sim.atomic import staged
from symgrasp.sim.compose import build_scene
from symgrasp.sim.errors import SimError
from symgrasp.sim.objects import list_objects, load_object
from symgrasp.sim.paths import output_file
from symgrasp.sim.render import SceneRenderer
from symgrasp.sim.scene import Scene

COLUMNS = 6
CELL = (320, 240)  # (width, height) of one grid cell [px]
LABEL_HEIGHT = 28  # [px]
MU = 0.5  # friction plays no part in a still picture


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--out", type=Path, default=Path("out/contact_sheet.png"), help="PNG file to write"
    )
    parser.add_argument("--seed", type=seed, default=0, help="pose seed (default 0)")


def camera_over(scene: Scene, p_world: np.ndarray) -> None:
    """Pose the arm (quill raised) so the wrist camera is straight above `p_world` (3,).

    The camera's offset from the tcp points radially away from the robot, which keeps the
    quill axis nearer the base than the object.
    """
    m, d = scene.model, scene.data
    kin = ScaraKinematics.from_model(m)
    wrist = Wrist.from_model(m)
    heading = np.arctan2(p_world[1], p_world[0])
    yaw = heading - np.arctan2(wrist.p_tcp_cam[1], wrist.p_tcp_cam[0]) + kin.yaw0
    p_tcp = wrist.camera_over(kin, p_world, yaw)  # quill raised: the inspection height
    q = kin.inverse(p_tcp, yaw, q_near=d.qpos[scene.ids.arm_qpos])
    d.qpos[scene.ids.arm_qpos] = q
    d.ctrl[scene.ids.arm_actuators] = q
    mujoco.mj_forward(m, d)


def _cell(image: np.ndarray, label: str) -> np.ndarray:
    """Image shrunk to CELL with `label` in a strip above it, RGB uint8."""
    thumb = cv2.resize(image, CELL, interpolation=cv2.INTER_AREA)
    strip = np.full((LABEL_HEIGHT, CELL[0], 3), 255, dtype=np.uint8)
    cv2.putText(strip, label, (6, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 0), 1, cv2.LINE_AA)
    return np.vstack([strip, thumb])


def contact_sheet(seed: int = 0) -> np.ndarray:
    """The grid of wrist-camera views of every built-in object, RGB uint8 (H, W, 3)."""
    cells = []
    for name in list_objects():
        scene = build_scene([load_object(name)], mu=MU, seed=seed)
        scene.settle()
        camera_over(scene, scene.object_position(0))
        renderer = SceneRenderer(scene)
        cells.append(_cell(renderer.wrist_rgb(), name))
        renderer.close()
    blank = np.full_like(cells[0], 255)
    cells += [blank] * (-len(cells) % COLUMNS)
    rows = [np.hstack(cells[i : i + COLUMNS]) for i in range(0, len(cells), COLUMNS)]
    return np.vstack(rows)


def run(args: argparse.Namespace) -> int:
    if args.out.suffix.lower() != ".png":
        raise SimError(f"the contact sheet is a PNG: {str(args.out)!r} does not end in .png")
    output_file(args.out, "--out")
    sheet = contact_sheet(args.seed)
    with staged(args.out) as tmp:
        if not cv2.imwrite(str(tmp), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR)):
            raise SimError(f"cannot write {str(args.out)!r}")
    print(f"wrote {args.out} ({len(list_objects())} objects, {sheet.shape[1]}x{sheet.shape[0]})")
    return 0
