"""Clearing a cluttered table into a bin: the task (its configuration:
`symgrasp.tasks.clear_config`; its record: `symgrasp.tasks.clear_record`).

A clear episode composes several objects (`ClearConfig.objects`, or `random_objects`: a
seeded mix of built-in and report-range novel objects) on the table with the bin beside
it (`symgrasp.sim.drop_bin`), lets them settle, and runs
`symgrasp.controllers.clearing.Picker` until the survey sees nothing left or `max_picks`
picks were tried. Each pick is scored by where its object ends: in the bin (success), or,
when every phase ran, outside it (`FailureKind.MISSED_BIN`); a failed phase is the pick's
failure. The record lists every pick, the objects left on the table, those knocked off
it, the picks per hour of simulated time and the wall time; the episode is a success when
every object is in the bin.

Planners: the selective built-ins (symmetry, paper, brute) judge their grasps among the
neighbours (`symgrasp.planner.neighbours.among_neighbours`) and take the best that fits; the
baselines (pca, random) and contour-level plug-ins execute what they return, as a naive
planner would.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence

import cv2
import numpy as np

from symgrasp.controllers.clearing import ClearPlanner, Picker, PickState
from symgrasp.controllers.errors import ControlError
from symgrasp.controllers.failures import Failure, FailureKind
from symgrasp.controllers.rig import Rig
from symgrasp.planner.bspline import Contour
from symgrasp.planner.camera import PinholeCamera
from symgrasp.planner.errors import PlannerError
from symgrasp.planner.gripper import ParallelJawGripper
from symgrasp.planner.neighbours import Neighbour, among_neighbours
from symgrasp.sim.compose import build_scene
from symgrasp.sim.drop_bin import DEFAULT_BIN
from symgrasp.sim.errors import SimError
from symgrasp.sim.frames import lowest_point
from symgrasp.sim.layout import layout_scene
from symgrasp.sim.objects import load_object
from symgrasp.sim.render import PLANNER_SAMPLES, SceneRenderer, wrist_camera
from symgrasp.sim.scene import Scene
from symgrasp.sim.workspace import TABLE_HEIGHT, TABLE_TOP
from symgrasp.tasks.clear_config import ClearConfig
from symgrasp.tasks.clear_dynamics import BeltPicks
from symgrasp.tasks.clear_record import ClearRecord, PickRecord
from symgrasp.tasks.planners import (
    PLANNERS,
    SELECTIVE,
    first_executable,
    make_planner,
    ranking,
)
from symgrasp.tasks.plugins import ContourPlugin
from symgrasp.tasks.setup import BLOW_UP_WARNINGS, SETTLE_MAX_TIME, sequence_setup

DROP_ABOVE_WALLS = 0.02  # the carried object's lowest point over the bin's walls [m]

# on_frame(scene, phase name), at ~30 Hz of simulated time.
ClearFrameCallback = Callable[[Scene, str], None]


def clear_planner(name: str, seed: int) -> ClearPlanner:
    """The grasp chooser a clear episode runs for planner `name` (module doc).

    Raises:
        SimError: an unknown planner, or an image-level plug-in (clearing plans on each
            object's world contour).
    """
    if name in PLANNERS:
        rank = ranking(name, seed)
        if name in SELECTIVE:

            def choose(contour, gripper, mu, neighbours):
                grasps = among_neighbours(rank(contour, gripper, mu), gripper, neighbours)
                return first_executable(grasps)

            return choose
        return lambda contour, gripper, mu, neighbours: next(iter(rank(contour, gripper, mu)), None)
    planner = make_planner(name, seed)
    if not isinstance(planner, ContourPlugin):
        raise SimError(
            f"planner {name!r} plans on an image; clearing runs built-in and contour-level "
            "planners (contour, gripper, mu) -> grasp"
        )

    def plugin(
        contour: Contour,
        gripper: ParallelJawGripper,
        mu: float | None,
        neighbours: Sequence[Neighbour],
    ):
        return planner(contour, gripper, mu)

    return plugin


class ClearEpisode:
    """One clear episode: the scene, the picks, the outcome (module doc).

    Args:
        config: the episode.
        on_frame: optional callback at ~30 Hz of simulated time (videos).
    """

    def __init__(self, config: ClearConfig, on_frame: ClearFrameCallback | None = None):
        self.config = config
        self.on_frame = on_frame
        self.choose = clear_planner(config.planner, config.seed)
        c = config
        self.objects = [load_object(name, size=c.size) for name in c.objects]
        if c.touching > 0:
            self.scene = layout_scene(
                self.objects, c.seed, c.touching, c.mu, drop_bin=DEFAULT_BIN
            ).scene
        else:
            self.scene = build_scene(self.objects, c.mu, c.seed, drop_bin=DEFAULT_BIN)
        self._vertices = [np.asarray(o.vertices) for o in self.objects]
        self.renderer: SceneRenderer | None = None  # while the picks run
        self._seen: tuple[float, PinholeCamera, np.ndarray] | None = None  # `_segmentation`
        self.belt: BeltPicks | None = None  # a conveyor's closed-loop picks, while they run

    def monitor(self) -> None:
        """Raises ControlError on a physics blow-up."""
        warnings = self.scene.warnings()
        bad = [name[7:] for name in BLOW_UP_WARNINGS if warnings.get(name)]
        if bad or not np.all(np.isfinite(self.scene.data.qacc)):
            raise ControlError(", ".join(bad) or "non-finite qacc", FailureKind.BLOW_UP)

    def where(self, k: int) -> str:
        """Object k is "bin", "table" or "off"."""
        p = self.scene.object_position(k)
        if DEFAULT_BIN.contains(p, TABLE_HEIGHT):
            return "bin"
        if TABLE_TOP.contains(p[:2]) and p[2] > TABLE_HEIGHT - 0.02:
            return "table"
        return "off"

    def identify(self, contour_world: np.ndarray) -> int | None:
        """Body id of the object on the table that the inspected contour outlines, or None.

        Bookkeeping, from the renderer's segmentation: the object seen at most of the
        pixels inside the contour, projected into the wrist camera where it is now (after
        parallax, 2 cm from the inspection view).

        Args:
            contour_world: the world contour (N, 3) [m].
        """
        camera, seg = self._segmentation()
        try:
            uv = camera.project(np.asarray(contour_world, dtype=float))
        except PlannerError:  # a point behind the camera (a wild world contour): no object
            return None
        mask = np.zeros(seg.shape, np.uint8)
        cv2.fillPoly(mask, [np.round(uv).astype(np.int32)], 1)
        seen = seg[(mask > 0) & (seg >= 0)]
        on_table = [k for k in range(len(self.objects)) if self.where(k) == "table"]
        counts = np.bincount(seen, minlength=len(self.objects))[on_table] if seen.size else []
        if not len(counts) or counts.max() == 0:
            return None
        return int(self.scene.ids.object_bodies[on_table[int(np.argmax(counts))]])

    def _segmentation(self) -> tuple[PinholeCamera, np.ndarray]:
        """The wrist camera and its segmentation image now, rendered once per simulated
        instant (a pick identifies its object twice from the same pose: by its contour,
        then by its grasp, with no time passing in planning)."""
        if self._seen is None or self._seen[0] != self.scene.data.time:
            camera = wrist_camera(self.scene)
            self._seen = (self.scene.data.time, camera, self.renderer.wrist_segmentation())
        return self._seen[1], self._seen[2]

    def lowest(self, body: int) -> float:
        """The lowest point of the object with body id `body` [m]."""
        k = int(np.flatnonzero(self.scene.ids.object_bodies == body)[0])
        return lowest_point(self.scene.data, body, self._vertices[k])

    def run(self) -> ClearRecord:
        """Settle, pick until the table looks clear or the budget is spent, record."""
        t_wall = time.perf_counter()
        scene = self.scene
        settle = scene.settle(SETTLE_MAX_TIME)
        t0 = scene.data.time
        picks: list[PickRecord] = []
        failure = None
        if settle.off_table:
            failure = Failure(
                FailureKind.OFF_TABLE, f"while settling: {', '.join(settle.off_table)}"
            )
        elif not settle.at_rest:
            failure = Failure(FailureKind.NOT_SETTLED, f"still moving after {settle.time:.1f} s")
        else:
            failure = self._picks(picks)
        where = [self.where(k) for k in range(len(self.objects))]
        names = scene.names
        picks = _rescored(picks, dict(zip(names, where, strict=True)))
        in_bin = tuple(n for n, w in zip(names, where, strict=True) if w == "bin")
        sim_time = float(scene.data.time - t0)
        good = sum(p.success for p in picks)
        return ClearRecord(
            config=self.config,
            picks=tuple(picks),
            in_bin=in_bin,
            left=tuple(n for n, w in zip(names, where, strict=True) if w == "table"),
            knocked_off=tuple(n for n, w in zip(names, where, strict=True) if w == "off"),
            success=failure is None and len(in_bin) == len(names),
            failure=failure,
            picks_per_hour=3600.0 * good / sim_time if sim_time > 0 else 0.0,
            sim_time=sim_time,
            wall_time=time.perf_counter() - t_wall,
            left_workspace=() if self.belt is None else self.belt.left_workspace(names, where),
        )

    def _picks(self, picks: list[PickRecord]) -> Failure | None:
        scene = self.scene
        setup = dataclasses.replace(sequence_setup(scene, self.config.mu), separate_touching=True)
        rig = Rig(scene.model, scene.data, self.monitor)
        if self.on_frame is not None:
            on_frame = self.on_frame
            rig.on_frame = lambda: on_frame(scene, rig.phase)
        self.renderer = renderer = SceneRenderer(scene, None, PLANNER_SAMPLES)
        self.belt = None if self.config.motion is None else BeltPicks(self, rig)
        picker = Picker(
            rig,
            setup,
            lambda: (renderer.wrist_rgb(), wrist_camera(scene)),
            self.choose,
            self.identify,
            self.lowest,
            DEFAULT_BIN.drop_spots,
            TABLE_HEIGHT + DEFAULT_BIN.wall_height + DROP_ABOVE_WALLS,
            closed=None if self.belt is None else self.belt.loop,
        )
        try:
            for _ in range(self.config.pick_budget):
                t0 = scene.data.time
                pick = picker.pick()
                if pick.table_clear or pick.given_up:
                    break
                picks.append(self._score(pick, float(scene.data.time - t0)))
                if pick.failure is not None and pick.failure.kind is FailureKind.BLOW_UP:
                    return pick.failure
        finally:
            renderer.close()
        return None

    def _score(self, pick: PickState, sim_time: float) -> PickRecord:
        name, ok, failure = None, False, pick.failure
        if pick.body is not None:
            k = int(np.flatnonzero(self.scene.ids.object_bodies == pick.body)[0])
            name = self.scene.names[k]
            ok = failure is None and self.where(k) == "bin"
            if failure is None and not ok:
                failure = Failure(FailureKind.MISSED_BIN, f"it ended on the {self.where(k)}")
        grasp = pick.sequence.grasp
        return PickRecord(
            object=name,
            success=ok,
            failure=failure,
            grasp=None if grasp is None else grasp.to_dict(),
            attempted=any(p.name == "pre_grasp" for p in pick.sequence.phases),
            neighbours=len(pick.neighbours),
            sim_time=sim_time,
        )


def _rescored(picks: list[PickRecord], where: dict[str, str]) -> list[PickRecord]:
    """A pick succeeded when its object is in the bin at the end and no later pick went for
    it: one that reached the bin and came out again (bounced, or knocked out by a later
    drop) is a MISSED_BIN failure."""
    out = []
    for i, p in enumerate(picks):
        again = any(q.object == p.object for q in picks[i + 1 :])
        if p.success and (again or where.get(p.object) != "bin"):
            p = dataclasses.replace(
                p,
                success=False,
                failure=Failure(FailureKind.MISSED_BIN, "it reached the bin and came out again"),
            )
        out.append(p)
    return out


def run_clear(config: ClearConfig, on_frame: ClearFrameCallback | None = None) -> ClearRecord:
    """Run one clear episode headless (`ClearEpisode`)."""
    return ClearEpisode(config, on_frame).run()
