"""Surface textures: albedo, gloss and normal bumps per material.

Textures are functions of the hit point in the *object* frame, looked up in an
instance-seeded 3D noise lattice, so an instance keeps the same spots, veins
and kernels in every view while each instance of a class looks different.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import map_coordinates

LATTICE = 24


class Noise:
    """Smooth seeded 3D value noise over a cube of side ``2*extent`` mm."""

    def __init__(self, g: np.random.Generator, extent: float):
        self.grid = g.uniform(-1, 1, size=(4, LATTICE, LATTICE, LATTICE))
        self.extent = extent

    def __call__(self, p: np.ndarray, freq: float = 1.0, channel: int = 0) -> np.ndarray:
        coords = (p / self.extent * 0.5 + 0.5) * (LATTICE - 1) * freq
        return map_coordinates(self.grid[channel], coords.T, order=1, mode="grid-wrap")


def _mix(a: np.ndarray, b, w: np.ndarray) -> np.ndarray:
    return a * (1 - w[:, None]) + np.asarray(b, float) * w[:, None]


def shade_material(material: str, p: np.ndarray, base: np.ndarray, noise: Noise):
    """Albedo (N x 3), specular weight (N,), normal perturbation (N x 3)."""
    n = len(p)
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    fine = noise(p, 4.0, 1)
    albedo = np.tile(base, (n, 1)) * (1 + 0.04 * noise(p, 1.0)[:, None])
    spec = np.full(n, 0.15)
    bump = np.zeros((n, 3))
    angle = np.arctan2(y, z)
    if material == "plastic":
        spec[:] = 0.45
        albedo *= 1 + 0.015 * fine[:, None]
    elif material == "banana":
        ridges = 0.5 + 0.5 * np.cos(angle * 5)
        albedo *= (0.9 + 0.1 * ridges)[:, None]
        spots = np.clip((noise(p, 3.0, 2) - 0.45) * 4, 0, 1)
        albedo = _mix(albedo, (0.35, 0.22, 0.08), spots * 0.8)
    elif material == "cabbage":
        leaf_angle = np.arctan2(y, x) + 0.6 * noise(p, 1.0, 2)
        veins = np.abs(np.sin(leaf_angle * 7 + z * 0.05)) ** 8
        albedo = _mix(albedo, np.minimum(base * 1.4 + 0.25, 1), veins * 0.8)
        albedo *= (1 + 0.12 * noise(p, 2.0, 3))[:, None]
        bump[:, 0] = 0.25 * np.sin(leaf_angle * 7)
    elif material == "carrot":
        rings = np.abs(np.sin(x * 0.9 + 2 * noise(p, 1.0, 2))) ** 14
        albedo *= (1 - 0.35 * rings)[:, None]
        bump[:, 2] = 0.3 * rings
    elif material == "corn":
        kx = np.sin(x * 0.55) ** 2
        ka = np.sin(angle * 14) ** 2
        gaps = 1 - (kx * ka) ** 0.5
        albedo *= (0.7 + 0.3 * (1 - gaps * 0.8))[:, None] * (1 + 0.08 * fine[:, None])
        bump[:, 0] = 0.35 * np.cos(x * 1.1)
        spec[:] = 0.3
    elif material == "cucumber":
        stripes = 0.5 + 0.5 * np.sin(angle * 9 + noise(p, 1.0, 2))
        albedo *= (0.8 + 0.35 * stripes)[:, None]
        warts = np.clip((noise(p, 6.0, 3) - 0.6) * 5, 0, 1)
        albedo = _mix(albedo, (0.55, 0.7, 0.35), warts * 0.6)
        spec[:] = 0.25
    elif material == "eggplant":
        spec[:] = 0.8
        albedo *= (1 + 0.08 * noise(p, 2.0, 2))[:, None]
    elif material == "citrus":
        pores = np.clip(noise(p, 8.0, 2), -1, 1)
        albedo *= (1 + 0.07 * pores)[:, None]
        bump += 0.12 * np.stack([pores, noise(p, 8.0, 3), np.zeros(n)], 1)
        spec[:] = 0.3
    elif material == "plum":
        bloom = np.clip(noise(p, 2.0, 2), 0, 1)
        albedo = _mix(albedo, (0.55, 0.45, 0.6), bloom * 0.3)
        spec[:] = 0.35
    elif material == "potato":
        eyes = np.clip((noise(p, 3.5, 2) - 0.5) * 5, 0, 1)
        albedo *= (1 + 0.18 * noise(p, 2.5, 3))[:, None]
        albedo = _mix(albedo, (0.35, 0.24, 0.12), eyes * 0.7)
        bump += 0.35 * np.stack([noise(p, 1.5, 1), noise(p, 1.5, 2), np.zeros(n)], 1)
        spec[:] = 0.05
    elif material in ("tomato", "skin"):
        spec[:] = 0.6 if material == "tomato" else 0.4
        albedo *= (1 + 0.06 * noise(p, 2.0, 2))[:, None]
    elif material == "stem":
        albedo[:] = (0.35, 0.30, 0.12)
        spec[:] = 0.05
    elif material == "leaf":
        albedo[:] = (0.25, 0.50, 0.15)
        albedo *= (1 + 0.2 * fine)[:, None]
    elif material == "garlic":
        albedo *= (1 + 0.1 * np.sin(angle * 8))[:, None]
    elif material == "onion":
        albedo *= (1 + 0.12 * np.sin(np.arctan2(y, x) * 10))[:, None]
        spec[:] = 0.35
    elif material in ("ceramic", "metal"):
        spec[:] = 0.7 if material == "ceramic" else 0.95
    elif material == "label":
        band = (np.abs(z) < 0.35 * np.max(np.abs(z)) + 1e-6).astype(float)
        albedo = _mix(albedo, (0.95, 0.95, 0.9), band * 0.7)
        spec[:] = 0.7
    elif material == "paper":
        patch = (noise(p, 0.7, 2) > 0.1).astype(float)
        albedo = _mix(albedo, (0.95, 0.92, 0.85), patch * 0.5)
    elif material == "keys":
        grid = (np.sin(x * 0.5) ** 2 > 0.5) & (np.sin(y * 0.5) ** 2 > 0.5)
        albedo = _mix(albedo, (0.75, 0.75, 0.75), grid.astype(float) * 0.5)
    elif material == "fabric":
        albedo *= (1 + 0.1 * np.sin(x * 2.0) * np.sin(y * 2.0))[:, None]
        spec[:] = 0.02
    elif material == "sponge":
        holes = np.clip((noise(p, 8.0, 2) - 0.3) * 4, 0, 1)
        albedo *= (1 - 0.4 * holes)[:, None]
        spec[:] = 0.02
    return np.clip(albedo, 0, 1), spec, bump
