"""Loading an RGB-D view at a working size and finding the object in it.

The object is the nearest large blob of the depth map: the background depth is
estimated from the image border, pixels clearly nearer than it are candidates, the
largest connected component is kept and its holes (depth dropouts on dark or shiny
surfaces) are filled.  Without usable depth the mask comes from colour contrast
against the border colour instead, and failing that it is the whole image, so every
view yields some mask.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from udm.core.errors import InputError

# pixels at the image border that count as background when segmenting
BORDER_PX = 3


@dataclass(frozen=True)
class View:
    """One view at working size: rgb float32 in [0, 1] (RGB order), depth in mm
    (float32, 0 = missing) or None, and the resize factor working/original."""

    rgb: np.ndarray
    depth: np.ndarray | None
    scale: float


def resolve(path: str, base_dir: str | Path | None) -> Path:
    p = Path(path)
    return p if p.is_absolute() or base_dir is None else Path(base_dir) / p


def load_view(
    rgb_path: str | Path,
    depth_path: str | Path | None,
    work_size: int,
    image_id: str = "",
) -> View:
    """Read the PNGs, convert BGR to RGB, and scale so the longer side is `work_size`
    (area interpolation for colour, nearest for depth so holes stay holes)."""
    bgr = cv2.imread(str(rgb_path), cv2.IMREAD_COLOR)
    if bgr is None:
        raise InputError(rgb_path, f"cannot read the RGB image of image_id {image_id!r} (missing or not an image)")
    h, w = bgr.shape[:2]
    scale = work_size / max(h, w)
    size = (max(1, round(w * scale)), max(1, round(h * scale)))
    rgb = cv2.cvtColor(cv2.resize(bgr, size, interpolation=cv2.INTER_AREA), cv2.COLOR_BGR2RGB)
    depth = None
    if depth_path is not None:
        raw = cv2.imread(str(depth_path), cv2.IMREAD_UNCHANGED)
        if raw is None:
            raise InputError(
                depth_path, f"cannot read the depth image of image_id {image_id!r} (missing or not an image)"
            )
        if raw.ndim != 2:
            raise InputError(
                depth_path, f"depth image of image_id {image_id!r} must have one channel, found {raw.shape[2]}"
            )
        depth = cv2.resize(raw.astype(np.float32), size, interpolation=cv2.INTER_NEAREST)
    return View(rgb=rgb.astype(np.float32) / 255.0, depth=depth, scale=float(scale))


def border_mask(shape: tuple[int, int], width: int = BORDER_PX) -> np.ndarray:
    m = np.zeros(shape, dtype=bool)
    w = max(1, min(width, min(shape) // 4 or 1))
    m[:w], m[-w:], m[:, :w], m[:, -w:] = True, True, True, True
    return m


def clean_blob(candidates: np.ndarray) -> np.ndarray:
    """Largest connected component of a boolean mask, closed and with its holes
    filled (flood fill from outside)."""
    if not candidates.any():
        return candidates
    m = candidates.astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
    largest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    blob = (labels == largest).astype(np.uint8)
    blob = cv2.morphologyEx(blob, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    # fill holes: everything not reachable from the outside through background
    padded = np.pad(blob, 1)
    flood = padded.copy()
    ffmask = np.zeros((padded.shape[0] + 2, padded.shape[1] + 2), np.uint8)
    cv2.floodFill(flood, ffmask, (0, 0), 1)
    holes = flood[1:-1, 1:-1] == 0
    return blob.astype(bool) | holes


def depth_mask(depth: np.ndarray, tolerance_mm: float, min_pixels: int) -> np.ndarray | None:
    """Object mask from depth, or None when depth cannot tell the object apart.

    Background = median of the valid border depths when most of the border has
    depth; pixels nearer than background - max(tolerance, 5% of it) are candidates.
    When the border is mostly holes (background out of the sensor's range), all
    valid pixels are candidates.
    """
    valid = depth > 0
    if valid.sum() < min_pixels:
        return None
    border = border_mask(depth.shape)
    border_valid = valid & border
    if border_valid.sum() >= 0.5 * border.sum():
        background = float(np.median(depth[border_valid]))
        margin = max(tolerance_mm, 0.05 * background)
        candidates = valid & (depth < background - margin)
    else:
        candidates = valid & ~border
    blob = clean_blob(candidates)
    return blob if blob.sum() >= min_pixels else None


def colour_mask(rgb: np.ndarray, min_pixels: int) -> np.ndarray | None:
    """Object mask from colour contrast with the median border colour (Lab
    distance above an Otsu threshold, at least 10 units), or None."""
    lab = cv2.cvtColor(rgb, cv2.COLOR_RGB2LAB)
    border = border_mask(rgb.shape[:2])
    ref = np.median(lab[border], axis=0)
    dist = np.linalg.norm(lab - ref, axis=2)
    top = float(dist.max())
    if top < 10.0:
        return None
    d8 = np.clip(dist / top * 255.0, 0, 255).astype(np.uint8)
    otsu, _ = cv2.threshold(d8, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    threshold = max(10.0, otsu / 255.0 * top)
    blob = clean_blob(dist > threshold)
    return blob if blob.sum() >= min_pixels else None


def object_mask(view: View, tolerance_mm: float, min_fraction: float) -> tuple[np.ndarray, str]:
    """The object's mask and where it came from: 'depth', 'colour' or 'image'."""
    shape = view.rgb.shape[:2]
    min_pixels = max(4, int(min_fraction * shape[0] * shape[1]))
    if view.depth is not None:
        m = depth_mask(view.depth, tolerance_mm, min_pixels)
        if m is not None:
            return m, "depth"
    m = colour_mask(view.rgb, min_pixels)
    if m is not None:
        return m, "colour"
    return np.ones(shape, dtype=bool), "image"


def bounding_box(mask: np.ndarray, margin: int = 2) -> tuple[int, int, int, int]:
    """(y0, y1, x0, x1) of the mask, widened by `margin` pixels within the image."""
    ys, xs = np.nonzero(mask)
    h, w = mask.shape
    return (
        max(0, int(ys.min()) - margin),
        min(h, int(ys.max()) + 1 + margin),
        max(0, int(xs.min()) - margin),
        min(w, int(xs.max()) + 1 + margin),
    )
