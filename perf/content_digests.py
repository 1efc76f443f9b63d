"""Measure the content digests of user files (asserts nothing).

    python perf/content_digests.py [--images 3000] [--size 64]

A UW-300-sized folder of small PNGs (half RGB crops, half 16-bit depth maps;
the public 300-object subset has about 3,000 views in its feature table) in a
temporary directory, digested as the workflow does at DAG parse time
(`udm.data.ingest.manifest.image_manifest_digest`): cold (no cache: every file
read), warm (the cache: every file stat-ed, none read), after `touch` of every
file (every file read again, the same digest), and the old path/size/mtime
manifest for comparison. Prints the seconds of each and the CPU.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "workflow" / "scripts"))

from udm.data.ingest.manifest import DigestCache, folder_files, image_manifest_digest  # noqa: E402


def cpu_name() -> str:
    """Model name, family/model and vector extensions, from /proc/cpuinfo."""
    try:
        info = dict(line.split(":", 1) for line in Path("/proc/cpuinfo").read_text().splitlines()[:40] if ":" in line)
    except OSError:
        return platform.processor() or "unknown CPU"
    info = {k.strip(): v.strip() for k, v in info.items()}
    flags = set(info.get("flags", "").split())
    vector = "AVX-512" if "avx512f" in flags else "AVX2" if "avx2" in flags else "no AVX2"
    return (
        f"{info.get('model name', '?')} (family {info.get('cpu family', '?')} model {info.get('model', '?')}, {vector})"
    )


def stat_manifest(root: str) -> str:
    """The previous manifest: path, size and mtime of every file (no content)."""
    h = hashlib.sha256()
    for path in folder_files(root):
        st = os.stat(path)
        h.update(f"{os.path.relpath(path, root)}\0{st.st_size}\0{st.st_mtime_ns}\n".encode())
    return h.hexdigest()


def timed(fn):
    start = time.perf_counter()
    value = fn()
    return time.perf_counter() - start, value


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--images", type=int, default=3000)
    ap.add_argument("--size", type=int, default=64, help="pixels per side of each PNG")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "rgbd"
        n_views = args.images // 2
        for i in range(n_views):
            folder = root / f"class_{i // 60}" / f"class_{i // 60}_{i // 10}"
            folder.mkdir(parents=True, exist_ok=True)
            s = args.size
            cv2.imwrite(str(folder / f"v{i}_crop.png"), rng.integers(0, 255, (s, s, 3), dtype=np.uint8))
            cv2.imwrite(str(folder / f"v{i}_depthcrop.png"), rng.integers(500, 3000, (s, s), dtype=np.uint16))
        files = folder_files(root)
        mb = sum(os.path.getsize(f) for f in files) / 1e6
        spec = {"source": "files", "images": {"root": str(root)}}
        cache_path = Path(tmp) / "digests.json"
        cache = DigestCache(cache_path)
        cold, first = timed(lambda: image_manifest_digest(spec, cache))
        cache.save()
        load, cache = timed(lambda: DigestCache(cache_path))
        warm, again = timed(lambda: image_manifest_digest(spec, cache))
        for f in files:
            os.utime(f)
        touched_cache = DigestCache(cache_path)
        touched, after_touch = timed(lambda: image_manifest_digest(spec, touched_cache))
        old, _ = timed(lambda: stat_manifest(str(root)))
        assert first == again == after_touch
        print(f"CPU: {cpu_name()}; {len(files)} files, {mb:.1f} MB")
        print(f"cold (every file read, no cache):     {cold:.3f} s")
        print(f"cache file read:                      {load:.3f} s ({cache_path.stat().st_size / 1e6:.2f} MB)")
        print(f"warm (every file stat-ed, none read): {warm:.3f} s")
        print(f"after touch of every file (re-read):  {touched:.3f} s, digest unchanged")
        print(f"old path/size/mtime manifest:         {old:.3f} s")


if __name__ == "__main__":
    main()
