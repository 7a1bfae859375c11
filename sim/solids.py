"""Triangle meshes of the fruit-like built-in solids: an egg, an apple, a pear, a banana.

Profiles are (r, z) polylines of solids of revolution about z, about unit size; the
banana is a swept tube. `symgrasp.sim.objects` scales, centres and decomposes them.
"""

from __future__ import annotations

import numpy as np
import trimesh


def egg_profile(n: int = 32) -> np.ndarray:
    """Hugelschaffer egg (Narushin et al. 2021): length 1, breadth 0.74, asymmetry 0.1.

    Sampled uniformly in theta (z = cos(theta) / 2), shifted so that the point where the egg
    rests on its side (the profile point nearest the centre of mass) is the middle of a
    segment: the stable facet of the tessellation is then centred under the centre of mass
    instead of having it near an edge, where the soft contacts would keep it rocking.
    """
    length, breadth, w = 1.0, 0.74, 0.1

    def radius(x: np.ndarray) -> np.ndarray:
        q = (length**2 - 4 * x**2) / (length**2 + 8 * w * x + 4 * w**2)
        return 0.5 * breadth * np.sqrt(np.clip(q, 0, None))

    fine = 0.5 * length * np.cos(np.linspace(0.0, np.pi, 4001))
    z_com = np.trapezoid(fine * radius(fine) ** 2, fine) / np.trapezoid(radius(fine) ** 2, fine)
    theta = np.linspace(0.0, np.pi, 4001)
    x = 0.5 * length * np.cos(theta)
    rest = theta[np.argmin(np.hypot(radius(x), x - z_com))]
    step = np.pi / (n - 1)
    grid = (np.arange(-1, n + 1) + (rest / step - 0.5) % 1.0) * step
    theta = np.concatenate([[0.0], grid[(grid > 0.2 * step) & (grid < np.pi - 0.2 * step)],
                            [np.pi]])  # fmt: skip
    x = 0.5 * length * np.cos(theta)
    return np.column_stack([radius(x), x])


def apple_profile(n: int = 48) -> np.ndarray:
    """A sphere, wider above, with a dimple at each pole (stalk and calyx)."""
    t = np.linspace(0.0, np.pi, n)
    radius = 1.0 + 0.1 * np.cos(t)
    z = (
        radius * np.cos(t)
        - 0.28 * np.exp(-((t / 0.35) ** 2))
        + 0.12 * np.exp(-(((np.pi - t) / 0.35) ** 2))
    )
    return np.column_stack([radius * np.sin(t), z])


def pear_profile(n: int = 64) -> np.ndarray:
    """A big bulb and a small one (radii 1 and 0.62) joined by a waist (4-norm union)."""
    z = 0.5 * (1.87 - 1.0) + 0.5 * (1.87 + 1.0) * np.cos(np.linspace(0.0, np.pi, n))
    bulb = np.sqrt(np.clip(1.0 - z**2, 0, None))
    top = np.sqrt(np.clip(0.62**2 - (z - 1.25) ** 2, 0, None))
    return np.column_stack([(bulb**4 + top**4) ** 0.25, z])


def revolution(profile: np.ndarray) -> trimesh.Trimesh:
    mesh = trimesh.creation.revolve(profile[::-1], sections=48)
    mesh.merge_vertices()
    return mesh


def banana(rings: int = 40, sides: int = 16) -> trimesh.Trimesh:
    """A tube along a 110 degree arc of radius 1, radius up to 0.2, rounded pointed ends."""
    phi_max = np.radians(55.0)
    phi = phi_max * np.cos(np.linspace(np.pi, 0.0, rings))
    rho = 0.2 * np.sqrt(np.clip(1.0 - np.abs(phi / phi_max) ** 3, 0, None))
    alpha = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    centre = np.column_stack([np.sin(phi), 1.0 - np.cos(phi), np.zeros_like(phi)])
    normal = np.column_stack([-np.sin(phi), np.cos(phi), np.zeros_like(phi)])
    pts = [centre[0]]
    for i in range(1, rings - 1):
        ring = centre[i] + rho[i] * (np.cos(alpha)[:, None] * normal[i] + np.sin(alpha)[:, None]
                                     * np.array([0.0, 0.0, 1.0]))  # fmt: skip
        pts.extend(ring)
    pts.append(centre[-1])
    faces = []
    m = rings - 2
    ring_index = [1 + i * sides + np.arange(sides) for i in range(m)]
    nxt = np.roll(np.arange(sides), -1)
    for a in range(sides):
        faces.append([0, ring_index[0][nxt[a]], ring_index[0][a]])
        faces.append([len(pts) - 1, ring_index[-1][a], ring_index[-1][nxt[a]]])
    for i in range(m - 1):
        r0, r1 = ring_index[i], ring_index[i + 1]
        for a in range(sides):
            faces.append([r0[a], r0[nxt[a]], r1[nxt[a]]])
            faces.append([r0[a], r1[nxt[a]], r1[a]])
    mesh = trimesh.Trimesh(np.array(pts), np.array(faces), process=True)
    trimesh.repair.fix_normals(mesh)
    return mesh
