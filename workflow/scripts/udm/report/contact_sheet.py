"""A contact sheet of a dataset: one view per instance, RGB beside its depth.

Depth is colour-mapped per tile over the object's own near range (so the
relief of a few centimetres is visible, not swamped by the far background);
missing depth (0) is black.  Tiles are labelled with the instance id.
"""

from __future__ import annotations

import os

import cv2
import numpy as np
import pandas as pd

from udm.core.artifacts import write_bytes_atomic
from udm.core.errors import InputError

TILE = 128
LABEL = 14
NEAR_MM = 1200  # valid depth nearer than this is the object (see synthetic.render)


def depth_colormap(depth: np.ndarray, near_mm: float = NEAR_MM, size: int | None = None) -> np.ndarray:
    """BGR rendering of a uint16 mm depth map: object relief stretched over the
    colour map (near = red), background dark grey, missing black.  With `size`,
    the rendering resized to size x size (nearest neighbour): the same pixels,
    but only the sampled ones are coloured; the stretch still comes from the
    whole object."""
    d = depth.astype(np.float32)
    obj_all = (d > 0) & (d < near_mm)
    lo_hi = np.percentile(d[obj_all], [2, 98]) if obj_all.any() else None
    if size is not None:
        d = cv2.resize(d, (size, size), interpolation=cv2.INTER_NEAREST)
    valid = d > 0
    obj = valid & (d < near_mm)
    out = np.zeros(d.shape + (3,), np.uint8)
    out[valid & ~obj] = 60
    if obj.any():
        lo, hi = lo_hi
        scaled = np.clip((hi - d) / max(hi - lo, 1.0), 0, 1)
        colours = cv2.applyColorMap((scaled * 255).astype(np.uint8), cv2.COLORMAP_JET)
        out[obj] = colours[obj]
    return out


def _tile(rgb_path: str, depth_path: str | None, label: str) -> np.ndarray:
    rgb = cv2.imread(rgb_path, cv2.IMREAD_COLOR)
    if rgb is None:
        raise InputError(rgb_path, "cannot read RGB image")
    rgb = cv2.resize(rgb, (TILE, TILE), interpolation=cv2.INTER_AREA)
    depth_tile = np.zeros_like(rgb)
    if depth_path:
        depth = cv2.imread(depth_path, cv2.IMREAD_UNCHANGED)
        if depth is None:
            raise InputError(depth_path, "cannot read depth image")
        depth_tile = depth_colormap(depth, size=TILE)
    tile = np.full((TILE + LABEL, 2 * TILE, 3), 255, np.uint8)
    tile[LABEL:, :TILE] = rgb
    tile[LABEL:, TILE:] = depth_tile
    cv2.putText(tile, label, (3, LABEL - 4), cv2.FONT_HERSHEY_SIMPLEX, 0.38, (0, 0, 0), 1, cv2.LINE_AA)
    return tile


def write_contact_sheet(
    images: pd.DataFrame, instances: pd.DataFrame, path: str | os.PathLike, columns: int = 8
) -> None:
    """Grid of one view (the lowest view number) per instance, sorted by class
    then instance id; PNG written atomically."""
    first = images.sort_values(["instance_id", "view"], kind="mergesort").drop_duplicates("instance_id")
    table = instances.merge(first, on="instance_id", how="left").sort_values(["class", "instance_id"])
    tiles = []
    for row in table.itertuples(index=False):
        if pd.isna(row.rgb_path):
            continue  # an instance without images has nothing to show
        depth = None if pd.isna(row.depth_path) else str(row.depth_path)
        tiles.append(_tile(str(row.rgb_path), depth, str(row.instance_id)))
    if not tiles:
        raise InputError(None, "contact sheet: no images to show")
    blank = np.full_like(tiles[0], 255)
    while len(tiles) % columns:
        tiles.append(blank)
    sheet = np.vstack([np.hstack(tiles[i : i + columns]) for i in range(0, len(tiles), columns)])
    ok, buf = cv2.imencode(".png", sheet)
    if not ok:
        raise OSError(f"could not encode {path}")
    write_bytes_atomic(buf.tobytes(), path)
