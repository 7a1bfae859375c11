"""The grasp sequence phase by phase, on an ellipse extrusion, with a synthetic camera.

The camera here is not MuJoCo's renderer: it projects the extrusion's exact outline (top
and bottom faces and side walls, at the object's simulated pose) with the planner's pinhole
model into a flat-coloured image. The vision phases are therefore checked against exact
geometry, and quickly (no GL context).
"""

from types import SimpleNamespace

import cv2
import mujoco
import numpy as np
import pytest

from symgrasp.controllers import grasping
from symgrasp.controllers import sequence as seq
from symgrasp.controllers.errors import ControlError
from symgrasp.controllers.failures import FailureKind
from symgrasp.controllers.rig import CONTROL_DT, Rig
from symgrasp.controllers.sequence import GraspSequence, SequenceSetup, WorldGrasp
from symgrasp.planner.camera import PinholeCamera
from symgrasp.planner.grasps import find_grasps
from symgrasp.sim.compose import build_scene
from symgrasp.sim.objects import load_object
from symgrasp.sim.robot import WRIST_CAMERA, gripper_from_model, gripper_geometry
from symgrasp.sim.workspace import TABLE_HEIGHT

TABLE_RGB = (140, 153, 140)
OBJECT_RGB = (217, 115, 51)
ELLIPSE_SIZE = 0.07


def _world_outline(data, body, outline, z_local):
    R = data.xmat[body].reshape(3, 3)
    pts = np.column_stack([outline, np.full(len(outline), z_local)])
    return pts @ R.T + data.xpos[body]


class SyntheticCamera:
    """Draws the extrusion as the wrist camera would see it (exact projection)."""

    def __init__(self, scene, obj):
        self.scene = scene
        self.obj = obj
        self.cam = scene.model.camera(WRIST_CAMERA).id
        self.shots = 0

    def camera(self) -> PinholeCamera:
        m, d = self.scene.model, self.scene.data
        mujoco.mj_kinematics(m, d)
        mujoco.mj_camlight(m, d)
        T = np.eye(4)
        T[:3, :3] = d.cam_xmat[self.cam].reshape(3, 3)
        T[:3, 3] = d.cam_xpos[self.cam]
        return PinholeCamera.from_fovy(640, 480, float(m.cam_fovy[self.cam]), T)

    def capture(self):
        self.shots += 1
        camera = self.camera()
        body = int(self.scene.ids.object_bodies[0])
        h = self.obj.height / 2
        top = camera.project(_world_outline(self.scene.data, body, self.obj.outline, h))
        bottom = camera.project(_world_outline(self.scene.data, body, self.obj.outline, -h))
        image = np.full((480, 640, 3), TABLE_RGB, dtype=np.uint8)
        shift = 4  # sub-pixel polygon vertices (cv2 fixed point)
        polys = [top, bottom] + [
            np.array([top[i], top[i - 1], bottom[i - 1], bottom[i]]) for i in range(len(top))
        ]
        for poly in polys:
            cv2.fillPoly(
                image,
                [np.round(poly * (1 << shift)).astype(np.int32)],
                OBJECT_RGB,
                lineType=cv2.LINE_AA,
                shift=shift,
            )
        return image, camera


@pytest.fixture
def world():
    obj = load_object("ellipse", size=ELLIPSE_SIZE)
    scene = build_scene([obj], mu=1.0, seed=3)
    assert scene.settle().ok
    body = int(scene.ids.object_bodies[0])
    setup = SequenceSetup(
        survey_xy=np.array([[0.51, -0.125], [0.51, 0.125]]),
        table_height=TABLE_HEIGHT,
        mu=1.0,
        gripper=gripper_from_model(scene.model),
        pad_height=gripper_geometry(scene.model).pad_height,
    )
    camera = SyntheticCamera(scene, obj)
    rig = Rig(scene.model, scene.data)
    vertices = obj.vertices

    def lowest():
        R = scene.data.xmat[body].reshape(3, 3)
        return float(scene.data.xpos[body, 2] + np.min(vertices @ R[2]))

    def planner(contour, gripper, mu):
        return next((g for g in find_grasps(contour, gripper, mu) if g.accessible), None)

    sequence = GraspSequence(rig, setup, camera.capture, planner, body, lowest)
    return SimpleNamespace(scene=scene, obj=obj, body=body, sequence=sequence, camera=camera)


def _exact_grasp(scene, obj, body):
    """The ellipse's minor-axis grasp at mid height, from the exact outline."""
    outline = obj.outline
    i1 = int(np.argmin(outline[:, 1]))
    i2 = int(np.argmax(outline[:, 1]))
    p = _world_outline(scene.data, body, outline[[i1, i2]], obj.height / 2)
    d = p[1] - p[0]
    return WorldGrasp("1", p[0], p[1], float(np.linalg.norm(d)), 0.0, 1.0, np.arctan2(d[1], d[0]))


def test_vision_phases_recover_the_object_and_its_height(world):
    scene, obj, body, sequence, camera = (
        world.scene,
        world.obj,
        world.body,
        world.sequence,
        world.camera,
    )
    for name in ("survey", "inspect", "parallax", "plan"):
        log = sequence.run_phase(name)
        assert log.ok, log.reason
        assert log.sim_s <= seq.TIME_LIMITS[name]
    st = sequence.state
    top_z = scene.data.xpos[body, 2] + obj.height / 2
    assert st.parallax.height == pytest.approx(top_z, abs=2e-3)
    assert st.parallax.is_planar
    # The object estimate is its centre (within 2 mm), the camera looked 4 to 5 times.
    assert np.linalg.norm(st.object_xy - scene.data.xpos[body, :2]) < 2e-3
    assert 4 <= camera.shots <= 6
    # The planned grasp is the minor axis: width 2b and both contacts on the true outline.
    exact = _exact_grasp(scene, obj, body)
    assert st.grasp.width == pytest.approx(exact.width, abs=1e-3)
    top = _world_outline(scene.data, body, obj.outline, obj.height / 2)
    for p in (st.grasp.p1_world, st.grasp.p2_world):
        assert np.min(np.linalg.norm(top[:, :2] - p[:2], axis=1)) < 1e-3
        assert p[2] == pytest.approx(top_z, abs=2e-3)
    # Jaw axis along the grasp line; pads clear of the table, their top above the contour.
    d = st.grasp.p2_world[:2] - st.grasp.p1_world[:2]
    jaw = np.array([-np.sin(st.yaw), np.cos(st.yaw)])  # tcp y axis
    assert abs(abs(jaw @ d) / np.linalg.norm(d) - 1.0) < 1e-6
    half = 0.5 * sequence.setup.pad_height
    assert st.grasp_z - half >= TABLE_HEIGHT + grasping.TABLE_CLEARANCE - 1e-9
    assert st.grasp_z + half >= st.grasp.centre[2]


def test_jaws_close_along_the_contact_normal_not_the_chord(world):
    """A type 2a grasp: parallel contact tangents, contacts offset across the pads."""
    sequence = world.sequence
    p1, p2 = np.array([0.5, 0.0, 0.52]), np.array([0.5 + 0.04, 0.01, 0.52])
    for closing in (0.3, -2.0, np.pi):
        grasp = WorldGrasp("2a", p1, p2, 0.04 * np.cos(0.3), 0.3, None, closing)
        yaw = sequence.grasping.grasp_yaw(grasp)
        jaw = np.array([-np.sin(yaw), np.cos(yaw)])  # tcp y: the left jaw's opening axis
        assert abs(abs(jaw @ [np.cos(closing), np.sin(closing)]) - 1.0) < 1e-12


def test_motion_phases_grasp_lift_and_hold(world):
    scene, obj, body, sequence = world.scene, world.obj, world.body, world.sequence
    sequence.state.grasp = _exact_grasp(scene, obj, body)
    sequence.state.yaw = sequence.grasping.grasp_yaw(sequence.state.grasp)
    sequence.state.grasp_z = TABLE_HEIGHT + 0.025  # pads 5 mm above the table
    for name in ("pre_grasp", "descend", "close", "lift", "hold", "release"):
        log = sequence.run_phase(name)
        assert log.ok, f"{name}: {log.failure}"
        assert log.sim_s <= seq.TIME_LIMITS[name]
        if name == "pre_grasp":
            width = sequence.rig.gripper.width(scene.data)
            assert width == pytest.approx(sequence.grasping.open_width(), abs=1e-3)
        if name == "close":
            st = sequence.state
            assert st.close_contacts.both
            # The jaws stop on the minor axis: opening = 2b (pads slightly compressed).
            assert st.close_width == pytest.approx(st.grasp.width, abs=1.5e-3)
    st = sequence.state
    assert st.lift_height >= 0.05
    assert st.slip < 0.005
    assert st.hold_contacts.both
    # Released: back on the table, near where it was grasped.
    assert abs(sequence.grasping.lowest_point() - sequence.grasping.settled_low) < 5e-3


def test_unreachable_grasp_fails_pre_grasp_with_its_reason(world):
    scene, sequence = world.scene, world.sequence
    far = np.array([0.95, 0.45, TABLE_HEIGHT + 0.02])  # 1.05 m from the base
    near = far + np.array([0.0, 0.04, 0.0])
    sequence.state.grasp = WorldGrasp("1", far, near, 0.04, 0.0, 1.0, np.pi / 2)
    sequence.state.yaw = 0.0
    sequence.state.grasp_z = TABLE_HEIGHT + 0.02
    t0 = scene.data.time
    log = sequence.run_phase("pre_grasp")
    assert not log.ok
    assert log.failure.kind is FailureKind.UNREACHABLE
    assert log.failure.text.startswith("unreachable: target outside the reach annulus")
    assert log.failure.phase == "pre_grasp"
    assert scene.data.time == t0  # refused before moving
    assert sequence.state.failure == log.failure


def test_a_phase_over_its_time_limit_fails(world, monkeypatch):
    sequence = world.sequence
    monkeypatch.setitem(seq.TIME_LIMITS, "survey", 0.2)  # the first move takes longer
    log = sequence.run_phase("survey")
    assert not log.ok
    assert log.failure.kind is FailureKind.TIMED_OUT and log.failure.phase == "survey"
    assert log.sim_s == pytest.approx(0.2, abs=CONTROL_DT + 1e-9)


def test_a_monitor_abort_ends_the_phase_with_its_reason(world):
    scene, sequence = world.scene, world.sequence

    t_abort = scene.data.time + 0.2

    def monitor():
        if scene.data.time > t_abort:
            raise ControlError("injected", FailureKind.BLOW_UP)

    sequence.rig.monitor = monitor
    state = sequence.run()
    assert state.failure.kind is FailureKind.BLOW_UP
    assert state.failure_reason == "physics blow-up: injected"
    assert [p.ok for p in state.phases] == [False]


def test_no_object_in_view(world):
    sequence, camera = world.sequence, world.camera
    camera.capture = lambda: (np.full((480, 640, 3), TABLE_RGB, np.uint8), camera.camera())
    sequence.looking.capture = camera.capture
    log = sequence.run_phase("survey")
    assert not log.ok
    assert log.failure.kind is FailureKind.NO_OBJECT_IN_VIEW
    assert log.failure.values == {"views": 2}


def test_survey_prefers_a_region_wholly_in_view_and_keeps_the_others_for_inspect(world):
    # the first view shows only a dark band cut by the border (the arm's shadow), the
    # second a disc wholly inside: the disc is the estimate, the band the next candidate
    sequence, camera = world.sequence, world.camera
    band = np.full((480, 640, 3), TABLE_RGB, np.uint8)
    band[:120, :200] = 40
    disc = np.full((480, 640, 3), TABLE_RGB, np.uint8)
    cv2.circle(disc, (400, 300), 40, (200, 60, 40), -1)
    images = iter([band, disc])
    taken = []

    def capture():
        taken.append(camera.camera())
        return next(images), taken[-1]

    sequence.looking.capture = capture
    log = sequence.run_phase("survey")
    assert log.ok
    st = sequence.state
    assert len(st.candidates) >= 2  # the disc, then the band (which may come in pieces)
    expected = taken[1].intersect_plane(np.array([[400.0, 300.0]]), TABLE_HEIGHT)[0, :2]
    np.testing.assert_allclose(st.candidates[0], expected, atol=2e-4)  # the disc: 0.2 mm
    np.testing.assert_allclose(st.object_xy, st.candidates[0])
