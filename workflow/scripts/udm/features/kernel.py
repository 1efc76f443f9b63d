"""Classical RGB-D features ("kernel" features): colour, shape-from-depth, object
appearance, 703 values per image as in the paper.

Every view is scaled so that its longer side is ``work_size`` pixels (default 128)
and the object is segmented (see `udm.features.segment`: nearest large depth blob,
else colour contrast with the border, else the whole image).  All statistics are
taken over the object's pixels or its bounding box, so the background and the crop
size do not matter.  Group sizes (fixed, independent of `params`):

``color`` (202) - over the object's pixels:
    mean RGB (3), std RGB (3), circular hue mean (cos, sin: 2), mean and std of HSV
    saturation and value (4), mean and std of Lab (6), hue x saturation histogram
    18 x 4 (72), joint RGB histogram 4 x 4 x 4 (64), L, a, b histograms 16 each (48).
``shape`` (226) - from the depth map inside the object's bounding box:
    HOG of the depth map, 4 x 4 cells x 9 orientations, L2-Hys (144);
    surface normals: slant histogram 8 bins over 0-90 degrees, tilt histogram 8 bins
    weighted by sin(slant), mean and std of the normal's x, y, z (22);
    curvature: shape-index histogram 8 bins weighted by curvedness, mean and std of
    curvedness in 1/(100 mm) (10);
    depth edges: share of depth-discontinuity pixels in the box, inside the object
    and on its outline, mean and std of the surface slope, slope-angle histogram 6
    bins (11);
    depth profile: histogram of (z - z_min) / range 10 bins, depth range and std in
    100 mm, mean distance in m (13);
    silhouette: 7 Hu moments (signed log), area share of the image, log metric area
    (cm^2), log bounding-box aspect h/w, extent, solidity, elongation (minor/major
    axis), compactness (perimeter^2 / 4 pi area), log major and minor axis (mm),
    depth range / major axis (17);
    radial profile: |FFT| coefficients 1-8 of the centroid-to-outline distance
    over 32 angles, divided by the mean distance (8);
    has_depth: 1 when the mask came from depth, else 0 (1).
    Without usable depth (depth_path null, all holes, or no object nearer than the
    background) the depth-based blocks and the metric sizes are 0 and has_depth is
    0; the silhouette and radial blocks still come from the colour mask.
``object`` (275) - appearance of the grey image:
    HOG of the object's bounding box (background replaced by the object's mean
    grey) resized to 64 x 64, 4 x 4 cells and 2 x 2 cells x 9 orientations, each
    level L2-Hys (180); uniform LBP (8 neighbours, radius 1: 59 bins) and rotation
    invariant uniform LBP (radius 2: 10 bins) over the object's pixels (69); Gabor
    energy mean and std, wavelengths 4/8/16 px x 4 orientations, on the 64 x 64 box
    (24); Canny edge density and mean gradient magnitude over the object (2).

Metric sizes use the pinhole model: a pixel of the original crop spans
z / focal_length_px millimetres at depth z (Kinect: 570 px).
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from udm.core.errors import InputError
from udm.features import descriptors as D
from udm.features.combine import feature_frame
from udm.features.segment import View, bounding_box, load_view, object_mask, resolve

log = logging.getLogger(__name__)

# `params` keys (defaults and ranges: config schema, features.kernel):
# work_size - longer image side (px) at which features are computed;
# focal_length_px - depth camera focal length at the original resolution;
# depth_tolerance_mm - object = nearer than background - max(this, 5%);
# depth_edge_mm - a depth jump above this between neighbours is an edge;
# min_object_fraction - smaller masks are not trusted (fall back).
PARAM_KEYS = ("work_size", "focal_length_px", "depth_tolerance_mm", "depth_edge_mm", "min_object_fraction")

# (block name, size) per group: the layout documented above, used for names/sizes.
LAYOUT: dict[str, list[tuple[str, int]]] = {
    "color": [
        ("rgb_mean", 3),
        ("rgb_std", 3),
        ("hue_cos_sin", 2),
        ("sv_mean_std", 4),
        ("lab_mean_std", 6),
        ("hs_hist", 72),
        ("rgb_hist", 64),
        ("lab_hist", 48),
    ],
    "shape": [
        ("depth_hog", 144),
        ("normals", 22),
        ("curvature", 10),
        ("depth_edges", 11),
        ("depth_profile", 13),
        ("silhouette", 17),
        ("radial_fft", 8),
        ("has_depth", 1),
    ],
    "object": [("grey_hog", 180), ("lbp", 69), ("gabor", D.N_GABOR), ("edges", 2)],
}
GROUP_SIZES: dict[str, int] = {g: sum(n for _, n in blocks) for g, blocks in LAYOUT.items()}
CROP = 64  # side of the resized bounding-box crop for HOG / Gabor


def feature_names() -> dict[str, list[str]]:
    """Human-readable name of every column, per group (column `<group>__<i>` is
    the i-th name), e.g. names["color"][0] == "rgb_mean_0" (mean red)."""
    return {g: [f"{b}_{i}" for b, n in blocks for i in range(n)] for g, blocks in LAYOUT.items()}


# ---------------------------------------------------------------- colour


def colour_features(rgb: np.ndarray, mask: np.ndarray) -> np.ndarray:
    px = rgb[mask].astype(np.float64)  # (n, 3) in [0, 1]
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)[mask].astype(np.float64)  # H deg, S, V in [0,1]
    lab = cv2.cvtColor(rgb, cv2.COLOR_RGB2LAB)[mask].astype(np.float64)  # L 0..100, a, b
    lab_n = lab / np.array([100.0, 128.0, 128.0])
    hue = np.deg2rad(hsv[:, 0])
    q = np.minimum((px * 4).astype(np.int64), 3)
    parts = [
        px.mean(0),
        px.std(0),
        [np.cos(hue).mean(), np.sin(hue).mean()],
        hsv[:, 1:].mean(0),
        hsv[:, 1:].std(0),
        lab_n.mean(0),
        lab_n.std(0),
        D.normalized_histogram(D.bin_index(hsv[:, 0], 0, 360, 18) * 4 + D.bin_index(hsv[:, 1], 0, 1, 4), 72),
        D.normalized_histogram(q[:, 0] * 16 + q[:, 1] * 4 + q[:, 2], 64),
        D.normalized_histogram(D.bin_index(lab[:, 0], 0, 100, 16), 16),
        D.normalized_histogram(D.bin_index(lab[:, 1], -110, 110, 16), 16),
        D.normalized_histogram(D.bin_index(lab[:, 2], -110, 110, 16), 16),
    ]
    return np.concatenate([np.ravel(p) for p in parts])


# ---------------------------------------------------------------- shape


def fill_holes(depth: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Depth inside the mask with dropouts filled by normalised convolution
    (a Gaussian-weighted average of the valid depths around each hole)."""
    valid = (mask & (depth > 0)).astype(np.float32)
    z = np.where(valid > 0, depth, 0).astype(np.float32)
    k = (0, 0)
    num = cv2.GaussianBlur(z, k, 3.0)
    den = cv2.GaussianBlur(valid, k, 3.0)
    median = float(np.median(depth[valid > 0]))
    smooth = np.where(den > 1e-3, num / np.maximum(den, 1e-3), median)
    return np.where(valid > 0, depth, smooth).astype(np.float32)


def silhouette_features(mask: np.ndarray, pixel_mm: float | None, depth_range_mm: float) -> np.ndarray:
    """17 silhouette values; the metric ones are 0 when pixel_mm is None."""
    m8 = mask.astype(np.uint8)
    mom = cv2.moments(m8, binaryImage=True)
    area = mom["m00"]
    hu = D.signed_log(cv2.HuMoments(mom).ravel())
    y0, y1, x0, x1 = bounding_box(mask, margin=0)
    bh, bw = y1 - y0, x1 - x0
    contours, _ = cv2.findContours(m8, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    outline = max(contours, key=cv2.contourArea)
    hull_area = max(cv2.contourArea(cv2.convexHull(outline)), 1.0)
    perimeter = max(cv2.arcLength(outline, True), 1.0)
    mu20, mu02, mu11 = mom["mu20"] / area, mom["mu02"] / area, mom["mu11"] / area
    spread = math.sqrt(max((mu20 - mu02) ** 2 + 4 * mu11**2, 0.0))
    lam1 = max((mu20 + mu02 + spread) / 2, 1e-6)
    lam2 = max((mu20 + mu02 - spread) / 2, 1e-6)
    major, minor = 4 * math.sqrt(lam1), 4 * math.sqrt(lam2)  # axes of the equivalent ellipse
    metric = np.zeros(4)
    if pixel_mm is not None:
        metric = np.array(
            [
                math.log1p(area * pixel_mm**2 / 100.0),  # cm^2
                math.log1p(major * pixel_mm),
                math.log1p(minor * pixel_mm),
                depth_range_mm / max(major * pixel_mm, 1.0),
            ]
        )
    geom = np.array(
        [
            area / mask.size,
            math.log(bh / bw),
            area / (bh * bw),
            min(area / hull_area, 1.0),
            math.sqrt(lam2 / lam1),
            perimeter**2 / (4 * math.pi * max(area, 1.0)),
        ]
    )
    return np.concatenate([hu, geom[:1], metric[:1], geom[1:], metric[1:]])


def radial_fft(mask: np.ndarray, n_angles: int = 32, n_coef: int = 8) -> np.ndarray:
    """Rotation-invariant outline descriptor: magnitudes of the low Fourier
    coefficients of the centroid-to-outline distance, relative to its mean."""
    m8 = mask.astype(np.uint8)
    contours, _ = cv2.findContours(m8, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    pts = max(contours, key=cv2.contourArea).reshape(-1, 2).astype(np.float64)
    ys, xs = np.nonzero(mask)
    cx, cy = xs.mean(), ys.mean()
    ang = np.arctan2(pts[:, 1] - cy, pts[:, 0] - cx)
    dist = np.hypot(pts[:, 1] - cy, pts[:, 0] - cx)
    bins = D.bin_index(ang, -np.pi, np.pi, n_angles)
    prof = np.full(n_angles, -1.0)
    np.maximum.at(prof, bins, dist)
    seen = prof >= 0
    if not seen.any() or prof.max() <= 0:
        return np.zeros(n_coef)
    centres = -np.pi + (np.arange(n_angles) + 0.5) * 2 * np.pi / n_angles
    prof = np.interp(centres, centres[seen], prof[seen], period=2 * np.pi)
    spec = np.abs(np.fft.rfft(prof)) / n_angles
    return spec[1 : n_coef + 1] / max(spec[0], 1e-6)


def depth_features(view: View, mask: np.ndarray, params: dict) -> tuple[np.ndarray, float, float]:
    """The depth-based blocks (144 + 22 + 10 + 11 + 13 = 200 values), the pixel
    size in mm and the object's depth range in mm."""
    depth = view.depth
    z = fill_holes(depth, mask)
    zin = z[mask]
    z_lo, z_hi = np.percentile(zin, [2, 98])
    z_range = float(z_hi - z_lo)
    z_med = float(np.median(zin))
    pixel_mm = z_med / (params["focal_length_px"] * view.scale)

    # depth HOG on the bounding box, background flattened just behind the object
    far = z_hi + max(z_range, 20.0)
    zvis = np.where(mask, np.minimum(z, far), far).astype(np.float32)
    y0, y1, x0, x1 = bounding_box(mask)
    crop = cv2.resize(zvis[y0:y1, x0:x1], (CROP, CROP), interpolation=cv2.INTER_AREA)
    hog = D.l2_hys(D.hog_cells(crop, 4).ravel())

    # normals and curvature of the smoothed surface, away from the outline
    zs = cv2.GaussianBlur(np.where(mask, z, z_med).astype(np.float32), (5, 5), 1.0)
    inner = cv2.erode(mask.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    if inner.sum() < 4:
        inner = mask
    dx, dy = D.gradients(zs)
    p, q = dx[inner] / pixel_mm, dy[inner] / pixel_mm  # dimensionless slopes
    norm = np.sqrt(1 + p**2 + q**2)
    nx, ny, nz = -p / norm, -q / norm, 1 / norm
    slant = np.arccos(np.clip(nz, -1, 1))
    tilt = np.arctan2(ny, nx)
    normals = np.concatenate(
        [
            D.normalized_histogram(D.bin_index(slant, 0, np.pi / 2, 8), 8),
            D.normalized_histogram(D.bin_index(tilt, -np.pi, np.pi, 8), 8, weights=np.sin(slant)),
            [nx.mean(), ny.mean(), nz.mean(), nx.std(), ny.std(), nz.std()],
        ]
    )
    zs64 = zs.astype(np.float64)
    fxx = cv2.Sobel(zs64, cv2.CV_64F, 2, 0, ksize=3)[inner] / 4 / (pixel_mm**2)
    fyy = cv2.Sobel(zs64, cv2.CV_64F, 0, 2, ksize=3)[inner] / 4 / (pixel_mm**2)
    fxy = cv2.Sobel(zs64, cv2.CV_64F, 1, 1, ksize=3)[inner] / 4 / (pixel_mm**2)
    half_tr, det_sqrt = (fxx + fyy) / 2, np.sqrt(((fxx - fyy) / 2) ** 2 + fxy**2)
    k1, k2 = half_tr + det_sqrt, half_tr - det_sqrt
    shape_index = 2 / np.pi * np.arctan2(k1 + k2, k1 - k2)
    curvedness = np.sqrt((k1**2 + k2**2) / 2) * 100.0
    curvature = np.concatenate(
        [
            D.normalized_histogram(D.bin_index(shape_index, -1, 1, 8), 8, weights=curvedness),
            [curvedness.mean(), curvedness.std()],
        ]
    )

    # depth discontinuities of the raw map (holes excluded)
    valid = depth > 0
    jump = np.zeros(depth.shape, dtype=bool)
    for a, b, va, vb in (
        (depth[:, 1:], depth[:, :-1], valid[:, 1:], valid[:, :-1]),
        (depth[1:, :], depth[:-1, :], valid[1:, :], valid[:-1, :]),
    ):
        j = (np.abs(a - b) > params["depth_edge_mm"]) & va & vb
        if a.shape[1] < depth.shape[1]:
            jump[:, 1:] |= j
        else:
            jump[1:, :] |= j
    box = np.zeros_like(mask)
    box[y0:y1, x0:x1] = True
    outline = mask & ~cv2.erode(mask.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    slope = np.sqrt(p**2 + q**2)
    edges = np.concatenate(
        [
            [
                jump[box].mean(),
                jump[inner].mean(),
                jump[outline].mean() if outline.any() else 0.0,
                slope.mean(),
                slope.std(),
            ],
            D.normalized_histogram(D.bin_index(np.arctan(slope), 0, np.pi / 2, 6), 6),
        ]
    )

    rel = (zin - z_lo) / max(z_range, 1e-6)
    profile = np.concatenate(
        [
            D.normalized_histogram(D.bin_index(rel, 0, 1, 10), 10),
            [z_range / 100.0, float(zin.std()) / 100.0, z_med / 1000.0],
        ]
    )
    return np.concatenate([hog, normals, curvature, edges, profile]), pixel_mm, z_range


def shape_features(view: View, mask: np.ndarray, source: str, params: dict) -> np.ndarray:
    if source == "depth":
        depth_block, pixel_mm, z_range = depth_features(view, mask, params)
        has_depth = 1.0
    else:
        depth_block, pixel_mm, z_range, has_depth = np.zeros(200), None, 0.0, 0.0
    return np.concatenate(
        [
            depth_block,
            silhouette_features(mask, pixel_mm, z_range),
            radial_fft(mask),
            [has_depth],
        ]
    )


# ---------------------------------------------------------------- object appearance


def object_features(rgb: np.ndarray, mask: np.ndarray) -> np.ndarray:
    grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    mean_grey = float(grey[mask].mean())
    flat = np.where(mask, grey, mean_grey).astype(np.float32)
    y0, y1, x0, x1 = bounding_box(mask)
    crop = cv2.resize(flat[y0:y1, x0:x1], (CROP, CROP), interpolation=cv2.INTER_AREA)
    crop_mask = cv2.resize(mask[y0:y1, x0:x1].astype(np.uint8), (CROP, CROP), interpolation=cv2.INTER_NEAREST) > 0
    dx, dy = D.gradients(grey)
    canny = cv2.Canny((grey * 255).astype(np.uint8), 50, 150) > 0
    return np.concatenate(
        [
            D.hog_pyramid(crop, 4),
            D.lbp_histograms(grey, mask),
            D.gabor_energies(crop, crop_mask),
            [canny[mask].mean(), np.hypot(dx, dy)[mask].mean()],
        ]
    )


# ---------------------------------------------------------------- table


def view_features(view: View, params: dict, image_id: str = "") -> dict[str, np.ndarray]:
    """All three groups for one loaded view."""
    mask, source = object_mask(view, params["depth_tolerance_mm"], params["min_object_fraction"])
    with np.errstate(all="ignore"):
        out = {
            "color": colour_features(view.rgb, mask),
            "shape": shape_features(view, mask, source, params),
            "object": object_features(view.rgb, mask),
        }
    for group, values in out.items():
        if not np.all(np.isfinite(values)):  # a degenerate view must not stop the run
            log.warning("%s: %d non-finite %s value(s) set to 0", image_id, int((~np.isfinite(values)).sum()), group)
            out[group] = np.nan_to_num(values, nan=0.0, posinf=0.0, neginf=0.0)
    return out


def _depth_path(value: object) -> str | None:
    if value is None or (not isinstance(value, str) and pd.isna(value)) or value == "":
        return None
    return str(value)


def extract_kernel_features(
    images: pd.DataFrame,
    *,
    params: dict,
    threads: int = 1,
    base_dir: str | Path | None = None,
) -> tuple[pd.DataFrame, dict[str, int]]:
    """Kernel features of every row of an `images` table.

    `params` holds every key of `PARAM_KEYS` (the validated config); relative
    rgb/depth paths are resolved against `base_dir` (default: the working
    directory).  Returns the feature table (image_id, instance_id, color__*,
    shape__*, object__*; float32, sorted by image_id) and `GROUP_SIZES`.
    """
    if sorted(params) != sorted(PARAM_KEYS):
        raise InputError(None, f"kernel feature parameters {sorted(params)}; expected exactly {sorted(PARAM_KEYS)}")
    p = dict(params)
    cv2.setNumThreads(int(threads))
    rows = images.sort_values("image_id", kind="mergesort")
    blocks: dict[str, list[np.ndarray]] = {g: [] for g in GROUP_SIZES}
    for rec in rows.itertuples(index=False):
        depth = _depth_path(rec.depth_path)
        view = load_view(
            resolve(rec.rgb_path, base_dir),
            None if depth is None else resolve(depth, base_dir),
            int(p["work_size"]),
            image_id=rec.image_id,
        )
        for group, values in view_features(view, p, rec.image_id).items():
            blocks[group].append(values)
    matrices = {g: (np.vstack(v) if v else np.zeros((0, GROUP_SIZES[g]))) for g, v in blocks.items()}
    for g, mat in matrices.items():  # the layout is the contract: fail loudly if code drifts
        assert mat.shape[1] == GROUP_SIZES[g], (g, mat.shape)
    return feature_frame(rows["image_id"], rows["instance_id"], matrices), dict(GROUP_SIZES)
