"""Render one RGB-D view of a model: Lambert + Blinn shading, sensor effects.

Camera: orthographic, looking down at the object from an elevation angle; the
crop is framed around the object (like the UW RGB-D "crop" images), so the
object fills most of the frame and its size in pixels says little, while the
depth map keeps true millimetres.

Depth conventions (uint16 PNG, millimetres): object surface ~600-950 mm,
background wall 1500-2000 mm, 0 = no reading (IR shadow beside the object,
flying pixels at its silhouette, random dropout, some specular spots).  A
feature extractor segments the object as the valid pixels nearer than
1200 mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from udm.data.synthetic.raycast import Solid, cast, reach, rotation
from udm.data.synthetic.textures import Noise, shade_material


@dataclass(frozen=True)
class View:
    """Everything that varies between two photographs of one instance."""

    elevation: float  # radians above the table plane
    yaw: float  # object rotation about its vertical axis
    fill: float  # crop side / object diameter
    shift: tuple[float, float]  # object centre offset, fraction of the crop
    distance: float  # mm from camera to object centre
    light: tuple[float, float, float]  # unit vector towards the light (camera frame)
    light_gain: float
    ambient: float
    background: tuple[float, float, float]
    background_mm: float
    background_tilt: tuple[float, float]  # mm per pixel in x, y
    rgb_noise: float  # sd, 0..255 units
    depth_noise: float  # sd in mm at 1 m
    edge_holes: float  # drop probability of silhouette pixels
    dropout: float  # random drop probability of any pixel
    shadow_px: int  # width of the IR shadow left of the object


def sample_view(
    g: np.random.Generator,
    distance_mm: tuple[float, float],
    background_mm: tuple[float, float],
    rgb_noise: float,
    edge_holes: float,
    dropout: float,
) -> View:
    light = np.array([g.uniform(-0.8, 0.8), g.uniform(-1.0, 0.1), -1.0])
    grey = g.uniform(0.45, 0.8)
    tint = g.uniform(-0.05, 0.05, 3)
    return View(
        elevation=float(g.uniform(np.radians(20), np.radians(60))),
        yaw=float(g.uniform(0, 2 * np.pi)),
        fill=float(g.uniform(1.15, 1.45)),
        shift=(float(g.uniform(-0.06, 0.06)), float(g.uniform(-0.06, 0.06))),
        distance=float(g.uniform(*distance_mm)),
        light=tuple(light / np.linalg.norm(light)),
        light_gain=float(g.uniform(0.75, 1.15)),
        ambient=float(g.uniform(0.22, 0.38)),
        background=tuple(float(v) for v in np.clip(grey + tint, 0, 1)),
        background_mm=float(g.uniform(*background_mm)),
        background_tilt=(float(g.uniform(-1.5, 1.5)), float(g.uniform(-3, 0))),
        rgb_noise=float(rgb_noise * g.uniform(0.6, 1.4)),
        depth_noise=float(g.uniform(1.0, 2.5)),
        edge_holes=edge_holes,
        dropout=dropout,
        shadow_px=int(g.integers(1, 5)),
    )


def camera_rotation(view: View) -> np.ndarray:
    """Object frame (z up) -> camera frame (x right, y down, z forward)."""
    e = view.elevation
    world_to_cam = np.array([[1, 0, 0], [0, -np.sin(e), -np.cos(e)], [0, np.cos(e), -np.sin(e)]])
    return world_to_cam @ rotation("z", view.yaw)


def render_view(
    solids: list[Solid],
    radius: float,
    colour: np.ndarray,
    noise: Noise,
    view: View,
    g: np.random.Generator,
    size: int = 128,
) -> tuple[np.ndarray, np.ndarray]:
    """Returns (BGR uint8 image, depth uint16 mm), both ``size x size``."""
    rot = camera_rotation(view)
    mm_per_px = 2 * radius * view.fill / size
    centre = np.array([view.shift[0] * size * mm_per_px, view.shift[1] * size * mm_per_px, view.distance])
    rows, cols = np.mgrid[0:size, 0:size]
    px = (cols.ravel() - size / 2 + 0.5) * mm_per_px
    py = (rows.ravel() - size / 2 + 0.5) * mm_per_px
    # only rays through the object's bounding circle can hit it
    near = np.flatnonzero((px - centre[0]) ** 2 + (py - centre[1]) ** 2 <= reach(solids, 1.5 * radius) ** 2)
    cam = np.stack([px[near], py[near], np.zeros(len(near))], 1)
    origin = (cam - centre) @ rot  # rot^T applied to row vectors
    direction = rot.T @ np.array([0.0, 0.0, 1.0])
    t_near, normal_near, index_near = cast(solids, origin, direction)
    t = np.full(size * size, np.inf)
    t[near] = t_near
    hit = np.isfinite(t)
    hit_near = np.isfinite(t_near)
    p_obj = origin[hit_near] + t_near[hit_near, None] * direction
    normal_hit = normal_near[hit_near]
    index_hit = index_near[hit_near]

    # albedo per material, instance colour except for stems and leaves
    albedo = np.zeros((hit.sum(), 3))
    spec = np.zeros(hit.sum())
    bump = np.zeros((hit.sum(), 3))
    materials = np.array([s.material for s in solids])
    hit_material = materials[index_hit]
    for material in np.unique(hit_material):
        sel = hit_material == material
        a, s, b = shade_material(str(material), p_obj[sel], colour, noise)
        albedo[sel], spec[sel], bump[sel] = a, s, b
    n_cam = normal_hit @ rot.T + bump @ rot.T * 0.5
    n_cam /= np.maximum(np.linalg.norm(n_cam, axis=1, keepdims=True), 1e-9)
    light = np.array(view.light)
    diffuse = np.clip(n_cam @ light, 0, None)
    half = light + np.array([0, 0, -1.0])
    half /= np.linalg.norm(half)
    highlight = spec * np.clip(n_cam @ half, 0, None) ** 40
    shaded = albedo * (view.ambient + view.light_gain * diffuse[:, None]) + highlight[:, None] * 0.8

    # background: wall with a soft shadow of the object cast away from the light
    mask = hit.reshape(size, size)
    bg = np.empty((size, size, 3))
    gradient = 0.9 + 0.2 * (rows / size)[..., None]
    bg[:] = np.array(view.background) * gradient
    shift = (-light[:2] / max(-light[2], 0.3) * 6).round().astype(int)
    shadow = np.roll(mask.astype(np.float32), (shift[1], shift[0]), axis=(0, 1))
    shadow = cv2.GaussianBlur(shadow, (0, 0), 3)
    bg *= (1 - 0.35 * shadow)[..., None]
    image = bg.reshape(-1, 3)
    image[hit] = shaded
    image = image.reshape(size, size, 3)
    image = cv2.GaussianBlur(image.astype(np.float32), (0, 0), 0.6)
    rgb = np.clip(image * 255 + view.rgb_noise * g.standard_normal(image.shape, dtype=np.float32), 0, 255).astype(
        np.uint8
    )
    bgr = np.ascontiguousarray(rgb[..., ::-1])

    # depth: true mm plus sensor effects
    depth = np.empty(size * size)
    wall = (
        view.background_mm + view.background_tilt[0] * (cols - size / 2) + view.background_tilt[1] * (rows - size / 2)
    )
    depth[:] = wall.ravel()
    depth[hit] = t[hit]
    depth = depth.reshape(size, size)
    depth += g.standard_normal(depth.shape, dtype=np.float32) * view.depth_noise * (depth / 1000) ** 2
    holes = g.random(depth.shape) < view.dropout
    m8 = mask.astype(np.uint8)
    edge = (cv2.dilate(m8, np.ones((3, 3), np.uint8)) - cv2.erode(m8, np.ones((3, 3), np.uint8))) > 0
    holes |= edge & (g.random(depth.shape) < view.edge_holes)
    left_of = cv2.dilate(m8, np.ones((1, 2 * view.shadow_px + 1), np.uint8), anchor=(0, 0)) > 0
    holes |= left_of & ~mask
    glare = np.zeros(size * size, bool)
    glare[hit] = highlight > 0.5
    holes |= glare.reshape(size, size) & (g.random(depth.shape) < 0.5)
    depth[holes] = 0
    return bgr, np.clip(np.round(depth), 0, 65535).astype(np.uint16)
