"""Image files found by file-name patterns, e.g. the UW RGB-D layout.

A pattern is a path relative to the image root with the placeholders ``{class}``,
``{instance}`` and ``{image}`` (``{image}`` required), e.g.
``{class}/{instance}/{image}_crop.png``.  RGB files are found by globbing the RGB
pattern; the depth file of each is the depth pattern filled with the same values
and must exist.  Readability is checked by decoding every file with OpenCV
(cheap for small crops), so a truncated PNG fails here, not hours later.

Depth must be what the features read it as: one channel of 16-bit integers in
millimetres, the size of its RGB view.  An 8-bit or a 3-channel depth file, or a
depth file of another size than its RGB view (the features would stretch one onto
the other), is an error naming the file; with ``verify: exists`` these checks
read only the PNG headers.

Two more things decode to numbers the features would use without a word: a
depth map that is all zeros (no depth at all: every shape feature of the view
becomes an artefact) is an error unless ``images.allow_blank_depth`` is true
(then a warning), and an RGB file with one grey channel (its colour features
become grey) is a warning. Both are counted in the dataset summary
(``blank_depth_maps``, ``grey_rgb_images``); with ``verify: exists`` only the
grey check runs (from the header), as a blank depth map needs decoding.
"""

from __future__ import annotations

import glob as globlib
import logging
import re
import string
import struct
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from udm.core.errors import InputError
from udm.data.ingest.ids import captured, check_class_name, check_item_id

log = logging.getLogger(__name__)

PLACEHOLDERS = ("class", "instance", "image")
IMAGE_COLUMNS = ["image_id", "instance_id", "image_class", "rgb_path", "depth_path"]


def compile_pattern(pattern: str, key: str) -> tuple[str, re.Pattern]:
    """(glob, regex) for a file-name pattern; the regex captures the placeholders."""
    if pattern.startswith("/") or "\\" in pattern:
        raise InputError(None, f"{key}: pattern {pattern!r} must be a relative path using '/'")
    glob_parts, rx_parts, seen = [], [], set()
    try:
        pieces = list(string.Formatter().parse(pattern))
    except ValueError as exc:
        raise InputError(None, f"{key}: bad pattern {pattern!r}: {exc}") from None
    for literal, name, spec, conv in pieces:
        glob_parts.append(globlib.escape(literal))
        rx_parts.append(re.escape(literal))
        if name is None:
            continue
        if name not in PLACEHOLDERS or spec or conv:
            raise InputError(
                None,
                f"{key}: unknown placeholder {{{name}}} in {pattern!r} (use {{class}}, {{instance}}, {{image}})",
            )
        glob_parts.append("*")
        rx_parts.append(f"(?P={name})" if name in seen else f"(?P<{name}>[^/]+)")
        seen.add(name)
    if "image" not in seen:
        raise InputError(None, f"{key}: pattern {pattern!r} needs the {{image}} placeholder")
    return "".join(glob_parts), re.compile("".join(rx_parts))


def _match_files(root: Path, pattern: str, key: str) -> dict[str, tuple[dict[str, str], str]]:
    """image id -> (placeholder values, relative path) for files matching `pattern`."""
    glob, rx = compile_pattern(pattern, key)
    found: dict[str, tuple[dict[str, str], str]] = {}
    for p in sorted(root.glob(glob)):
        rel = p.relative_to(root).as_posix()
        if any(part.startswith(".") for part in rel.split("/")):
            continue  # hidden files, e.g. macOS "._x.png" resource forks
        m = rx.fullmatch(rel)
        if m is None or not p.is_file():
            continue
        values = m.groupdict()
        image = values["image"]
        if image in found:
            raise InputError(
                root / rel, f"image id {image!r} also names {root / found[image][1]}; image ids must be unique"
            )
        found[image] = (values, rel)
    return found


def discover_images(
    root: str | Path,
    rgb_pattern: str,
    depth_pattern: str | None,
    instance_regex: re.Pattern,
) -> pd.DataFrame:
    """One row per RGB file: image_id, instance_id, image_class (None without
    ``{class}``), rgb_path, depth_path (None without a depth pattern).

    Paths are ``root/<relative path>`` as given (not resolved), so with a relative
    root they stay relative to the working directory.
    """
    root = Path(root)
    if not root.is_dir():
        raise InputError(root, "image root folder does not exist")
    rgb = _match_files(root, rgb_pattern, "images.rgb_pattern")
    if not rgb:
        raise InputError(root, f"no file under this folder matches images.rgb_pattern {rgb_pattern!r}")
    rows = []
    for image, (values, rel) in rgb.items():
        check_item_id(image, root / rel, None, "image id")
        cls = values.get("class")
        if cls is not None:
            check_class_name(cls, root / rel, None)
        instance = values.get("instance") or captured(instance_regex, image, "instance")
        if instance is None:
            raise InputError(
                root / rel,
                f"cannot get an instance id from image id {image!r} with instance_regex {instance_regex.pattern!r}",
            )
        check_item_id(instance, root / rel, None, "instance id")
        depth = (root / depth_pattern.format(**values)).as_posix() if depth_pattern else None
        rows.append((image, instance, cls, (root / rel).as_posix(), depth))
    out = pd.DataFrame(rows, columns=IMAGE_COLUMNS)
    if depth_pattern:
        _check_depth_pairs(root, out, depth_pattern)
    return out


def _check_depth_pairs(root: Path, images: pd.DataFrame, depth_pattern: str) -> None:
    """Every RGB file has its depth file, and every depth file its RGB file."""
    missing = [(i, d) for i, d in zip(images["image_id"], images["depth_path"]) if not Path(d).is_file()]
    if missing:
        image, depth = missing[0]
        raise InputError(
            depth,
            f"depth file of image {image!r} is missing ({len(missing)} of {len(images)} images "
            f"have no depth file, e.g. {', '.join(i for i, _ in missing[:5])})",
        )
    depth_only = sorted(set(_match_files(root, depth_pattern, "images.depth_pattern")) - set(images["image_id"]))
    if depth_only:
        raise InputError(
            root,
            f"{len(depth_only)} depth file(s) have no RGB file matching images.rgb_pattern, "
            f"e.g. {', '.join(depth_only[:5])}",
        )


def verify_readable(images: pd.DataFrame, allow_blank_depth: bool = False) -> dict[str, int]:
    """Decode every RGB and depth file; the first one OpenCV cannot read is an
    error, and so is a depth file that is not 16-bit, one-channel and the size of
    its RGB view (`check_depth`), or all zeros (unless `allow_blank_depth`).
    A depth map whose measured values barely vary is a warning.
    Returns the counts of grey RGB files, (allowed) blank and flat depth maps."""
    grey, blank, flat = [], [], []
    for rgb_path, depth_path in zip(images["rgb_path"], images["depth_path"]):
        rgb = _decode(rgb_path)
        if rgb.ndim == 2 or rgb.shape[2] < 3:
            grey.append(rgb_path)
        if isinstance(depth_path, str):
            depth = _decode(depth_path)
            channels = 1 if depth.ndim == 2 else depth.shape[2]
            check_depth(depth_path, rgb_path, depth.shape[:2], rgb.shape[:2], channels, depth.dtype.itemsize * 8)
            if not depth.any():
                if not allow_blank_depth:
                    raise InputError(
                        depth_path,
                        "depth map is all zeros (no depth measured): its shape features would be artefacts; "
                        "fix or remove the view, or set images.allow_blank_depth: true to keep it",
                    )
                blank.append(depth_path)
            elif depth_span(depth) < MIN_DEPTH_SPAN_MM:
                flat.append(depth_path)
    _warn_files(grey, "RGB image(s) have one grey channel, not three colours: their colour features are grey")
    _warn_files(blank, "depth map(s) are all zeros, kept as images.allow_blank_depth is true")
    _warn_files(
        flat,
        f"depth map(s) vary by less than {MIN_DEPTH_SPAN_MM} mm over their measured pixels (depth in metres, "
        "saturated at 65535, or one constant value?): their shape features are as degenerate as a blank map's; "
        "depth must be 16-bit millimetres",
    )
    return {"grey_rgb_images": len(grey), "blank_depth_maps": len(blank), "flat_depth_maps": len(flat)}


# a real object's depth varies by centimetres; metres (0-2) or a saturated 65535 by nothing
MIN_DEPTH_SPAN_MM = 5


def depth_span(depth) -> int:
    """The range of a depth map's measured (non-zero) values, in its units."""
    measured = depth[depth > 0]
    return int(measured.max()) - int(measured.min()) if measured.size else 0


def verify_depth_headers(images: pd.DataFrame) -> dict[str, int]:
    """`check_depth` without decoding (``verify: exists``), from the PNG headers:
    sizes, channels and bit depth. Files without a PNG header are not checked
    here (feature extraction still rejects a depth image with several channels).
    Returns the count of grey RGB files (a blank depth map needs decoding)."""
    grey = []
    for rgb_path, depth_path in zip(images["rgb_path"], images["depth_path"]):
        rgb = png_header(rgb_path)
        if rgb is not None and rgb[1] < 3:
            grey.append(rgb_path)
        if not isinstance(depth_path, str):
            continue
        depth = png_header(depth_path)
        if depth is not None:
            check_depth(depth_path, rgb_path, depth[0], depth[0] if rgb is None else rgb[0], depth[1], depth[2])
    _warn_files(grey, "RGB image(s) have one grey channel, not three colours: their colour features are grey")
    return {"grey_rgb_images": len(grey)}


def _warn_files(paths: list, problem: str, shown: int = 10) -> None:
    """One warning naming the first `shown` files (a folder of thousands would flood the log)."""
    if paths:
        listed = ", ".join(str(p) for p in paths[:shown]) + (
            f", ... ({len(paths) - shown} more)" if len(paths) > shown else ""
        )
        log.warning("%d %s: %s", len(paths), problem, listed)


def check_depth(depth_path, rgb_path, size: tuple, rgb_size: tuple, channels: int, bits: int) -> None:
    """A depth image must be one channel of 16-bit millimetres, the size of its RGB view."""
    if channels != 1:
        raise InputError(
            depth_path,
            f"depth image has {channels} channels; depth must be one channel of 16-bit integers in millimetres",
        )
    if bits != 16:
        unit = "8-bit (values 0-255, which would be read as 0-255 mm)" if bits == 8 else f"{bits}-bit"
        raise InputError(
            depth_path, f"depth image is {unit}; depth must be a 16-bit PNG in millimetres (as Kinect / UW RGB-D)"
        )
    if tuple(size) != tuple(rgb_size):
        (h, w), (rh, rw) = size, rgb_size
        raise InputError(
            depth_path,
            f"depth image is {w}x{h} pixels but its RGB view {rgb_path} is {rw}x{rh}; the two must have the "
            "same size (the features would stretch one onto the other)",
        )


def _decode(path) -> np.ndarray:
    try:
        img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    except cv2.error:
        img = None
    if img is None or not isinstance(img, np.ndarray) or img.size == 0:
        raise InputError(path, "image file cannot be read (not a valid image, or truncated)")
    return img


PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
# PNG colour type -> channels (greyscale, RGB, palette, greyscale + alpha, RGBA)
PNG_CHANNELS = {0: 1, 2: 3, 3: 3, 4: 2, 6: 4}


def png_header(path) -> tuple[tuple[int, int], int, int] | None:
    """((height, width), channels, bits per channel) from a PNG's IHDR chunk, or
    None when the file is not a PNG."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(26)
    except OSError as exc:
        raise InputError(path, f"cannot read file ({exc.strerror or exc})") from None
    if len(head) < 26 or not head.startswith(PNG_SIGNATURE) or head[12:16] != b"IHDR":
        return None
    width, height, bits, colour = struct.unpack(">IIBB", head[16:26])
    channels = PNG_CHANNELS.get(colour)
    if channels is None:
        raise InputError(path, f"PNG header has an unknown colour type {colour}")
    return (height, width), channels, (8 if colour == 3 else bits)


def assign_views(images: pd.DataFrame) -> pd.DataFrame:
    """view = 0.. within each instance, in sorted image_id order."""
    out = images.sort_values("image_id", kind="mergesort").reset_index(drop=True)
    out["view"] = out.groupby("instance_id", sort=False).cumcount().astype("int64")
    return out
