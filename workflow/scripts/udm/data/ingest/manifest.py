"""Which user files a files-source dataset is read from, and digests of their
bytes, so that editing, adding or deleting one reruns exactly what depends on it
- whatever its timestamps say.

A copy made by ``cp -p``, ``rsync -a`` or ``tar x`` can change a file's bytes
and keep its modification time, which Snakemake's timestamps miss; a ``touch``
moves the time and changes nothing. So the workflow passes digests of the
files' bytes (BLAKE2b) as job params: a params change reruns the job, a
timestamp alone does not (the files enter as `ancient` inputs).

Hashing every image at each DAG parse would cost seconds on a big folder, so
the digests are kept in a cache (`CACHE`, in the working directory) keyed by
each file's size, mtime, ctime and inode: only a file whose stat moved is read
again. ctime is the cheap full check: no copy tool can set it, and any write or
mtime restore moves it, so a file rewritten with its old mtime is re-read.
Light on purpose: the workflow computes these at DAG parse time.
"""

from __future__ import annotations

import hashlib
import json
import os
import stat
from collections.abc import Iterable, Mapping
from pathlib import Path

from udm.core.json_cache import save_json

# the digest cache; beside Snakemake's own state, deleted with it
CACHE = Path(".snakemake") / "udm_file_digests.json"
_CACHE_VERSION = 1


def source_files(spec: Mapping) -> list[str]:
    """The description, feature-table and category files a dataset names."""
    if spec["source"] != "files":
        return []
    files = [entry["path"] for entry in spec.get("descriptions", {}).values()]
    if spec.get("features"):
        files.append(spec["features"]["path"])
    files += [entry["path"] for entry in spec.get("categories", {}).values()]
    return sorted(set(files))


def folder_files(root: str | os.PathLike) -> list[str]:
    """Every file under `root` (paths as `root` joined with the relative path),
    sorted; empty when `root` does not exist (ingestion reports that, naming it)."""
    out = []
    for directory, _, files in os.walk(root):
        out += [os.path.join(directory, name) for name in files]
    return sorted(out)


class DigestCache:
    """File -> BLAKE2b of its bytes, re-read only when the file's stat moved."""

    def __init__(self, path: str | os.PathLike = CACHE):
        self.path = Path(path)
        self.entries: dict[str, list] = {}
        self.changed = False
        try:
            raw = json.loads(self.path.read_text())
            if raw.get("version") == _CACHE_VERSION:
                self.entries = raw["files"]
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            pass  # no cache or a broken one: every file is read

    def digest(self, path: str) -> str:
        """The file's content digest ("missing" when it does not exist)."""
        try:
            st = os.stat(path)
        except OSError:
            return "missing"
        if not stat.S_ISREG(st.st_mode):  # a folder: the dataset stage says so, naming the key's file
            return "not a file"
        key = [st.st_size, st.st_mtime_ns, st.st_ctime_ns, st.st_ino]
        entry = self.entries.get(path)
        if entry is not None and entry[:4] == key:
            return entry[4]
        h = hashlib.blake2b(digest_size=16)
        with open(path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
        self.entries[path] = [*key, h.hexdigest()]
        self.changed = True
        return h.hexdigest()

    def save(self) -> None:
        """Write the cache back (atomically: parallel parses may race, either wins)."""
        if not self.changed:
            return
        if save_json(self.path, {"version": _CACHE_VERSION, "files": self.entries}, ".udm_digests."):
            self.changed = False  # else a read-only working directory: recomputed next time


_SHARED: dict[str, DigestCache] = {}


def shared_cache() -> DigestCache:
    """One cache per process and working directory (a DAG parse reads it once)."""
    key = os.getcwd()
    if key not in _SHARED:
        _SHARED[key] = DigestCache()
    return _SHARED[key]


def files_digest(paths: Iterable[str], cache: DigestCache | None = None, relative_to: str | None = None) -> str:
    """One digest of several files' names and bytes ("" for no files)."""
    own = cache is None
    cache = cache or shared_cache()
    h = hashlib.blake2b(digest_size=16)
    n = 0
    for path in paths:
        name = os.path.relpath(path, relative_to) if relative_to else path
        h.update(f"{name}\0{cache.digest(path)}\n".encode())
        n += 1
    if own:
        cache.save()
    return h.hexdigest() if n else ""


_FOLDERS: dict[tuple[str, str], str] = {}


def image_manifest_digest(spec: Mapping, cache: DigestCache | None = None) -> str:
    """Digest of the image folder: every file's relative path and bytes ("" without
    images). Once per folder and process: several rules' params ask for it while
    one DAG is built, and a folder of 3,000 files costs 0.1-0.3 s to stat."""
    images = spec.get("images") if spec["source"] == "files" else None
    if not images:
        return ""
    key = (os.getcwd(), str(images["root"]))
    if cache is not None or key not in _FOLDERS:
        _FOLDERS[key] = files_digest(folder_files(images["root"]), cache, relative_to=images["root"])
    return _FOLDERS[key]


def source_digest(spec: Mapping, cache: DigestCache | None = None) -> str:
    """Digest of the description, feature-table and category files' bytes."""
    return files_digest(source_files(spec), cache)


def visual_inputs_digest(spec: Mapping, seed: int, cache: DigestCache | None = None) -> str:
    """One digest of what a dataset's images and feature-table artifacts are
    made from: the image folder's and the feature table's bytes and the spec
    without its description and category files (whose edits change neither).
    A synthetic dataset's images come from its generator settings and the seed."""
    if spec["source"] == "synthetic":
        parts: dict = {"spec": spec, "seed": seed}
    else:
        table = [spec["features"]["path"]] if spec.get("features") else []
        parts = {
            "spec": {k: v for k, v in spec.items() if k not in ("descriptions", "categories", "languages")},
            "images": image_manifest_digest(spec, cache),
            "feature_table": files_digest(table, cache),
        }
    text = json.dumps(parts, sort_keys=True, default=str)
    return hashlib.blake2b(text.encode(), digest_size=16).hexdigest()


def classes_from_text(spec: Mapping) -> bool:
    """Whether description or annotation ids can decide an instance's class:
    not when a {class} image folder or `class_regex` states every instance's
    class (a text disagreeing with them is an error, udm.data.ingest.assemble)."""
    images = spec.get("images") or {}
    return not ("{class}" in str(images.get("rgb_pattern", "")) or spec.get("class_regex"))


def instance_inputs_digest(spec: Mapping, seed: int, cache: DigestCache | None = None) -> str:
    """One digest of what a dataset's instances (ids, classes) and images
    tables are made from: the visual inputs and, where they can state classes,
    the description and category files. The folds follow from these, the seed
    and `cv.n_folds`; a description edit that cannot move an instance to
    another class leaves this digest, and so the VAEs, alone."""
    parts = {"visual": visual_inputs_digest(spec, seed, cache)}
    if spec["source"] == "files" and classes_from_text(spec):
        parts["text"] = files_digest(source_files(spec), cache)
    text = json.dumps(parts, sort_keys=True)
    return hashlib.blake2b(text.encode(), digest_size=16).hexdigest()


def check_image_folder(images: Mapping, key: str) -> None:
    """An error naming `key` when no file under `images["root"]` matches its
    `rgb_pattern` (each {field} matching one path part or more): cheap, so a
    parse finds an empty or mistyped folder before any job runs."""
    import glob
    import re

    from udm.core.errors import InputError

    root, pattern = str(images["root"]), str(images["rgb_pattern"])
    if glob.glob(os.path.join(glob.escape(root), re.sub(r"\{[^{}]*\}", "*", pattern)), recursive=False):
        return
    where = "does not exist" if not os.path.isdir(root) else f"holds no file matching {key}.rgb_pattern {pattern!r}"
    raise InputError(root, f"{key}.root {where}: there are no new images to predict")


def image_count_bound(spec: Mapping) -> int:
    """At least as many images as the dataset stage will find, known at DAG
    parse time: the generator's objects x their most views, or the files under
    the image root matching `rgb_pattern` (0 without images). The shards are cut
    from it before the images table exists (udm.core.shards)."""
    import re

    if spec["source"] == "synthetic":
        from udm.data.synthetic.params import resolve_params, synthetic_instance_count

        p = resolve_params(spec.get("synthetic", {}))
        return synthetic_instance_count(p) * int(p["views"]["max"])
    images = spec.get("images")
    if not images:
        return 0
    # a placeholder is one path part, as the dataset stage's file search reads it
    parts = re.split(r"\{(?:class|instance|image)\}", str(images["rgb_pattern"]))
    rgb = re.compile("[^/]+".join(re.escape(p) for p in parts))
    root = str(images["root"])
    return sum(1 for path in folder_files(root) if rgb.fullmatch(os.path.relpath(path, root).replace(os.sep, "/")))
