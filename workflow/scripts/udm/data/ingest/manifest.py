"""Which user files a files-source dataset is read from, so that editing,
adding or deleting one reruns the dataset stage and what depends on it.

Description, feature and category files are the dataset rule's inputs (their
modification times count). An image folder can hold many thousands of files, so
it enters as one manifest digest instead: a hash of every file's relative path,
size and modification time, which changes exactly when a file is edited, added
or removed. Light on purpose: the workflow computes both at DAG parse time.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping


def source_files(spec: Mapping) -> list[str]:
    """The description, feature-table and category files a dataset names."""
    if spec["source"] != "files":
        return []
    files = [entry["path"] for entry in spec.get("descriptions", {}).values()]
    if spec.get("features"):
        files.append(spec["features"]["path"])
    files += [entry["path"] for entry in spec.get("categories", {}).values()]
    return sorted(set(files))


def folder_manifest(root: str | os.PathLike) -> list[tuple[str, int, int]]:
    """(relative path, size, mtime in ns) of every file under `root`, sorted;
    empty when `root` does not exist (ingestion reports that, naming the path)."""
    out = []
    for directory, _, files in os.walk(root):
        for name in files:
            path = os.path.join(directory, name)
            st = os.stat(path)
            out.append((os.path.relpath(path, root), st.st_size, st.st_mtime_ns))
    return sorted(out)


def image_manifest_digest(spec: Mapping) -> str:
    """Digest of the image folder's manifest ("" without images)."""
    images = spec.get("images") if spec["source"] == "files" else None
    if not images:
        return ""
    digest = hashlib.sha256()
    for rel, size, mtime in folder_manifest(images["root"]):
        digest.update(f"{rel}\0{size}\0{mtime}\n".encode())
    return digest.hexdigest()
