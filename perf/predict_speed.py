"""Measure `predict` on new objects once the final models exist (asserts nothing).

    python perf/predict_speed.py [--images 100] [--features kernel cnn] [--keep DIR]

In a fresh working directory: the default config's `synthetic` dataset, final
models (`models`, English, the given feature sets), then 100 new RGB-D images
of the same classes drawn with another synthetic seed, and for each feature set
one `predict` run. Prints the models' time, and per feature set the predict
run's wall time (Snakemake included), the predict_words job's own time and its
split (models read, features, probabilities), the plot job's time, and the
top-5 rates of the colour and object words under the default ranking
(`predict.rank_by`) against the frequency-only ranking. Every ranking's
figures: perf/predict_ranking.py.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd
import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "workflow" / "scripts"))
DEFAULT = str(REPO / "config" / "config.yaml")


def snakemake(workdir: Path, *args: str) -> float:
    cores = os.environ.get("UDM_PERF_CORES", "2")  # a shared machine: UDM_PERF_CORES=1
    cmd = [sys.executable, "-m", "snakemake", *args, "--cores", cores, "--snakefile", str(REPO / "Snakefile")]
    # the working directory has no config/config.yaml: name it first, the overrides after it
    start = time.perf_counter()
    result = subprocess.run([*cmd, "--directory", str(workdir)], capture_output=True, text=True, cwd=workdir)
    if result.returncode != 0:
        sys.exit(f"snakemake failed:\n{result.stderr[-3000:]}")
    return time.perf_counter() - start


def new_objects(workdir: Path, n_images: int, seed: int, with_descriptions: bool = False, synthetic=None):
    """n_images new views of the default preset's classes (one or two per
    object), from another seed than the dataset's; returns the ground truth
    (and the new objects' simulated descriptions). `synthetic`: the training
    dataset's `synthetic` settings, when a run changes them (image size,
    descriptions), so the new objects are drawn alike."""
    from udm.data.synthetic.generate import generate_synthetic

    config = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    n = 72
    params = {**config["datasets"]["synthetic"]["synthetic"], **(synthetic or {}), "n_instances": n}
    params["views"] = {"min": 1, "mean": n_images / n, "max": 2}
    root = workdir / "new_objects"
    if root.exists():  # another draw's views would be predicted (and scored) with this one's
        shutil.rmtree(root)
    tables = generate_synthetic(params, ["en"], seed, root)
    assert len(tables["images"]) == n_images, len(tables["images"])
    if with_descriptions:
        return tables["ground_truth"], tables["descriptions"]
    return tables["ground_truth"]


def main() -> None:
    from udm.evaluation.ranking import top_k_rates

    parser = argparse.ArgumentParser()
    parser.add_argument("--images", type=int, default=100)
    parser.add_argument("--features", nargs="+", default=["kernel", "cnn"])
    parser.add_argument("--seed", type=int, default=777)
    parser.add_argument("--keep", type=Path, help="working directory to use and keep")
    args = parser.parse_args()
    workdir = args.keep or Path(tempfile.mkdtemp(prefix="udm-predict-"))
    workdir.mkdir(parents=True, exist_ok=True)
    truth = new_objects(workdir, args.images, args.seed)
    models = {"datasets": ["synthetic"], "languages": ["en"], "features": args.features}
    (workdir / "models.yaml").write_text(yaml.safe_dump({"models": models}))
    wall = snakemake(workdir, "models", "--configfile", DEFAULT, "models.yaml")
    print(f"models (dataset, features, labels, VAE, classifiers; {', '.join(args.features)}): {wall:.1f} s wall")
    layout = {
        "root": "new_objects",
        "rgb_pattern": "{class}/{instance}/{image}_rgb.png",
        "depth_pattern": "{class}/{instance}/{image}_depth.png",
    }
    for fs in args.features:
        name = f"new_{fs}"
        spec = {"name": name, "dataset": "synthetic", "images": layout, "feature_set": fs}
        (workdir / f"{name}.yaml").write_text(yaml.safe_dump({"predict": spec}))
        wall = snakemake(workdir, "predict", "--configfile", DEFAULT, "models.yaml", f"{name}.yaml")
        bench = {
            rule: pd.read_csv(workdir / "logs" / "synthetic" / "benchmarks" / rule / f"{name}.tsv", sep="\t")["s"].iloc[
                0
            ]
            for rule in ("predict_words", "plot_predictions")
        }
        log = (workdir / "logs" / "synthetic" / "predict_words" / f"{name}.log").read_text()
        split = re.search(r"(\d+) new images, (\d+) classifiers: (.*)", log)
        print(
            f"predict {fs}: {wall:.1f} s wall for {args.images} images; predict_words job {bench['predict_words']:.1f} s "
            f"({split.group(2)} classifiers; {split.group(3)}), plot_predictions {bench['plot_predictions']:.1f} s"
        )
        r = workdir / "results" / "synthetic"
        probabilities = pd.read_parquet(r / "predict" / f"{name}.parquet")
        summary = pd.read_parquet(r / "models" / "final" / fs / "summary.parquet")
        summary = summary[summary["language"] == "en"]
        rates = top_k_rates(probabilities[probabilities["language"] == "en"], summary, truth[truth["language"] == "en"])
        for method in ("lr", "udm"):
            for c in ("colour", "object"):
                print(
                    f"  top-5 {method} {c}: {rates[f'{method}_{c}']:.2f} of {rates[f'n_images_{c}']} images "
                    f"(frequency {rates[f'frequency_{c}']:.2f}); among the {c} words "
                    f"{rates[f'{method}_{c}_within']:.2f} (frequency {rates[f'frequency_{c}_within']:.2f})"
                )
    print(f"working directory: {workdir}")


if __name__ == "__main__":
    main()
