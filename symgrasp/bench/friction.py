"""Benchmark section `friction`: creep below Coulomb's limit and the physics speed, with the
contact settings before and after issue 13, side by side in one run.

Load cases, each at 50 % and 90 % of its friction limit, mu = `MU` (the friction
experiment's range):

- tilted plane: a flat block on a plane carrying the pads' contact parameters, tilted to
  atan(r mu) (gravity is tilted instead of the plane): creep down the slope [mm/s];
- sideways push: the block on the level plane pushed by r mu m g at its centre [mm/s];
- squeezed box: the robot holds the built-in box (0.06 x 0.045 x 0.035 m, 0.047 kg, and
  again at 0.2 kg) lifted, squeezed across its 45 mm; its weight
  plus a horizontal force along the pad faces make the tangential load
  |f_t| = sqrt(W^2 + F_h^2) = r 2 mu N (N: mean pad normal force): creep relative to the
  tcp [mm/s];
- torsion: the robot holds the built-in sphere (one contact per pad) lifted; a torque
  about the grasp axis of r times the torsional limit 2 mu_t N sqrt(1 - (W / 2 mu N)^2)
  (mu_t: the pads' torsional friction [m]; the root is the elliptic cone's share left by
  the weight): rotation relative to the tcp [rad/s].

"Before" is the compiled scene with its options patched in memory to those before issue 13
(`BEFORE_OPTIONS`: no no-slip post-solver); "after" is the scene as the XML has it. Also
printed: the tilted plane's threshold (bisected), the sliding acceleration above it
against g (sin t - mu cos t), and the physics real-time factor of the robot holding the
box and the smile (medians).

The measurements are public (`symgrasp.bench.friction_plane`, the block on a pad plane;
`symgrasp.bench.friction_grip`, the robot holding an object): ``tests/test_friction.py``
asserts the same numbers against their closed forms. Every contact setting comes from the
compiled robot scene (`symgrasp.bench.friction_setup.pad_settings`), so they measure what
the robot runs.
"""

from __future__ import annotations

import os

import mujoco
import numpy as np

from symgrasp.bench.friction_grip import (
    BOX_MASS,
    gripped,
    hold_under_load,
    real_time_factor,
    restore,
    snapshot,
)
from symgrasp.bench.friction_plane import sideways_push, tilt_threshold, tilted_plane
from symgrasp.bench.friction_setup import BEFORE_OPTIONS, MU, robot_scene_model, set_options

RATIOS = (0.5, 0.9)  # the load cases' ratios of their friction limits


def run(quick: bool) -> None:
    hold = 2.0 if quick else 5.0
    repeats = 3 if quick else 7
    load = os.getloadavg()[0]
    print(f"(1-minute load average {load:.1f} on {os.cpu_count()} CPUs: times scale with it)")
    after = robot_scene_model()
    before = robot_scene_model()
    set_options(before, BEFORE_OPTIONS)
    o = after.opt
    print(
        f"mu {MU}; after = the XML: cone {mujoco.mjtCone(o.cone).name[7:].lower()}, impratio "
        f"{o.impratio:g}, noslip_iterations {o.noslip_iterations}, noslip_tolerance "
        f"{o.noslip_tolerance:g}; before = the same with noslip_iterations 0"
    )
    print(f"creep over {hold:.0f} s at 50 % and 90 % of the friction limit")
    print(
        f"  {'load case':<28}{'before 50%':>12}{'before 90%':>12}{'after 50%':>12}{'after 90%':>12}"
    )
    rows = {
        "tilted plane [mm/s]": lambda src, r: 1e3 * tilted_plane(src, r, hold).creep,
        "sideways push [mm/s]": lambda src, r: 1e3 * sideways_push(src, r, hold).creep,
    }
    for label, measure in rows.items():
        cells = [measure(src, r) for src in (before, after) for r in RATIOS]
        print(f"  {label:<28}" + "".join(f"{c:12.5f}" for c in cells))
    held = {}
    for label, name, mass, case, scale in (
        ("squeezed box 0.047 kg [mm/s]", "box", None, "combined", 1e3),
        (f"squeezed box {BOX_MASS} kg [mm/s]", "box", BOX_MASS, "combined", 1e3),
        ("torsion, sphere [rad/s]", "sphere", None, "torsion", 1.0),
    ):
        cells = []
        for options in (BEFORE_OPTIONS, None):
            scene = gripped(name, mass, options=options)
            state = snapshot(scene)
            for r in RATIOS:
                restore(scene, state)
                cells.append(scale * hold_under_load(scene, r, case, hold))
            restore(scene, state)
            held[(name, mass, options is None)] = scene
        print(f"  {label:<28}" + "".join(f"{c:12.5f}" for c in cells))

    print("tilted plane: threshold tan t / mu (angle error); sliding acceleration error")
    for label, src in (("before", before), ("after", after)):
        k = tilt_threshold(src)
        err = np.arctan(k * MU) / np.arctan(MU) - 1.0
        accs = [tilted_plane(src, r, hold=1.0) for r in (1.05, 1.2)]
        acc = ", ".join(f"{(a.acceleration / a.theory - 1) * 100:+.1f} %" for a in accs)
        print(f"  {label:<7} threshold {k:.4f} ({err * 100:+.2f} %); at 1.05 and 1.2: {acc}")

    print(f"physics real-time factor of the robot holding an object, medians of {repeats}")
    held[("smile", None, False)] = gripped("smile", options=BEFORE_OPTIONS)
    held[("smile", None, True)] = gripped("smile")
    for name in ("box", "smile"):
        rtf = [real_time_factor(held[(name, None, a)], repeats=repeats) for a in (False, True)]
        print(f"  {name:<6} before {rtf[0]:6.0f}   after {rtf[1]:6.0f}   (target >= 50)")
