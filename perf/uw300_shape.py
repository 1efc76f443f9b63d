"""A dataset with the public 300-object UW RGB-D subset's shape, as files laid
out the way config/examples/uw300.yaml reads them, for timing the real-data
path (perf/run.py --real-shape). Asserts nothing; the values are synthetic.

Shape (shared/DATA-FACTS.md): 51 classes, about 300 instances (5 classes of
3, the others as the generator's "large" preset makes them), 5 images each, a 51-value feature table (one value per
class, like the public CNN class scores), 6-34 English descriptions per instance
(the embedded generator's "large" preset writes them).

    python perf/uw300_shape.py <directory>   # writes <directory>/data/uw300/...
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "workflow" / "scripts"))

N_CLASSES, N_SMALL, VIEWS = 51, 5, 5


def write_uw300_shape(root: Path, seed: int = 0) -> Path:
    """Write data/uw300/descriptions_en.txt and features.csv under `root`."""
    from udm.data.synthetic.generate import generate_synthetic

    g = np.random.default_rng(seed)
    tables = generate_synthetic({"preset": "large"}, ["en"], seed, str(root / "scratch_images"))
    instances = tables["instances"]
    classes = sorted(instances["class"].unique())[:N_CLASSES]
    kept = []
    for k, c in enumerate(classes):  # the first 5 classes keep 3 instances, the others all
        ids = sorted(instances.loc[instances["class"] == c, "instance_id"])
        kept += [(c, i) for i in (ids[:3] if k < N_SMALL else ids)]
    keep_ids = {i for _, i in kept}
    out = root / "data" / "uw300"
    out.mkdir(parents=True, exist_ok=True)
    desc = tables["descriptions"]
    desc = desc[desc["instance_id"].isin(keep_ids)]
    cls_of = dict(zip(instances["instance_id"], instances["class"]))
    lines = [f"{cls_of[i]}/{i},{t}" for i, t in zip(desc["instance_id"], desc["text"])]
    (out / "descriptions_en.txt").write_text("\n".join(lines) + "\n", encoding="utf-8")
    # one value per class: noisy, softmax-normalized class scores of each image
    rows = []
    index = {c: k for k, c in enumerate(classes)}
    for c, inst in kept:
        for view in range(1, VIEWS + 1):
            logits = g.normal(0.0, 1.0, N_CLASSES)
            logits[index[c]] += 3.0
            p = np.exp(logits - logits.max())
            rows.append([f"{inst}_1_{view}", *(p / p.sum()).round(6)])
    features = pd.DataFrame(rows, columns=["image_name", *[f"feature_{k}" for k in range(N_CLASSES)]])
    features.to_csv(out / "features.csv", index=False)
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directory", type=Path, help="writes <directory>/data/uw300/...")
    target = write_uw300_shape(parser.parse_args().directory)
    print(f"wrote {target}")
