"""The image stages' time and peak memory against the number of images, from
finished runs' benchmark files, as a table and a log-log figure.

Each RUN is a workflow directory (`snakemake --directory RUN`) that made a
dataset's tables and feature sets. Per run and stage it reads
`logs/<dataset>/benchmarks/...`: `prepare_dataset.tsv`, and every shard of
`extract_features/<base>/` (or a run from before the shards:
`extract_features/<base>.tsv`). A stage's time is the sum of its jobs' `s`
(wall seconds, the mean of repeats), so that it compares across shard sizes,
and its CPU time the sum of their `cpu_time` (less swayed by other jobs on a
shared machine, but sampled: Snakemake reads it every 30 s after a job's first
30 s, so it can miss up to a sampling interval at a job's end);
its longest job and its jobs' largest `max_rss` (MB) are the figures a cluster
job must fit. The images are a shard's (from its name) or `n_images` of
`results/<dataset>/dataset/summary.json`, so a run stopped before every
shard finished counts the images its finished shards hold.

    python perf/scaling.py RUN300 RUN3000 --dataset synthetic_large \\
        --figure docs/images/scaling.png

The last two runs' ratio (time and images) is printed under the table: for
linear growth the time ratio is the images ratio.
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import statistics
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Stage:
    """One stage of one run: its jobs' wall seconds and peak memory (MB)."""

    name: str
    images: int
    seconds: tuple[float, ...]
    cpu: tuple[float, ...]
    max_rss: tuple[float, ...]

    @property
    def total(self) -> float:
        return sum(self.seconds)


def benchmark(path: Path) -> tuple[float, float, float]:
    """(mean wall seconds, mean CPU seconds, largest max_rss) of a Snakemake
    benchmark file."""
    with path.open() as fh:
        rows = list(csv.DictReader(fh, delimiter="\t"))
    if not rows:
        raise ValueError(f"{path}: an empty benchmark file")
    rss = [float(r["max_rss"]) for r in rows if r["max_rss"] not in ("", "NA", "-")]
    cpu = statistics.fmean(float(r["cpu_time"]) for r in rows)
    return statistics.fmean(float(r["s"]) for r in rows), cpu, max(rss, default=float("nan"))


def stage_files(bench: Path) -> dict[str, list[Path]]:
    """Stage name -> its benchmark files under a dataset's benchmarks folder."""
    stages = {}
    if (bench / "prepare_dataset.tsv").is_file():
        stages["prepare_dataset"] = [bench / "prepare_dataset.tsv"]
    features = bench / "extract_features"
    for base in ("kernel", "cnn", "external"):
        files = sorted((features / base).glob("*.tsv")) or [p for p in [features / f"{base}.tsv"] if p.is_file()]
        if files:
            stages[f"extract_features ({base})"] = files
    return stages


def shard_images(path: Path, n_images: int) -> int:
    """The images of a job's benchmark file: a shard's from its name
    (``<start>-<stop>``, ``<start>-end``), else every image of the dataset."""
    m = re.fullmatch(r"([0-9]+)-([0-9]+|end)", path.stem)
    if m is None:
        return n_images
    stop = n_images if m[2] == "end" else min(int(m[2]), n_images)
    return max(stop - int(m[1]), 0)


def read_run(run: Path, dataset: str) -> list[Stage]:
    summary = run / "results" / dataset / "dataset" / "summary.json"
    n_images = int(json.loads(summary.read_text())["n_images"])
    out = []
    for name, files in stage_files(run / "logs" / dataset / "benchmarks").items():
        records = [benchmark(f) for f in files]
        # an unfinished run's stage: the images of the jobs that finished
        images = sum(shard_images(f, n_images) for f in files)
        out.append(Stage(name, images, *(tuple(r[i] for r in records) for i in range(3))))
    if not out:
        raise SystemExit(f"{run}: no benchmark file of {dataset}'s image stages under logs/{dataset}/benchmarks")
    return out


def table(stages: list[Stage]) -> str:
    lines = [
        "| stage | images | jobs | time (s, all jobs) | CPU (s, all jobs) | longest job (s) | peak memory (MB) |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for s in sorted(stages, key=lambda s: (s.name, s.images)):
        lines.append(
            f"| {s.name} | {s.images:,} | {len(s.seconds)} | {s.total:.1f} | {sum(s.cpu):.1f} | {max(s.seconds):.1f} "
            f"| {max(s.max_rss):.0f} |"
        )
    return "\n".join(lines)


def ratios(stages: list[Stage]) -> list[str]:
    """Per stage, the largest run against the one before it."""
    lines = []
    for name in sorted({s.name for s in stages}):
        runs = sorted((s for s in stages if s.name == name), key=lambda s: s.images)
        if len(runs) >= 2 and runs[-2].total > 0:
            a, b = runs[-2], runs[-1]
            lines.append(
                f"{name}: {b.images / a.images:.1f}x the images, {b.total / a.total:.2f}x the time, "
                f"{sum(b.cpu) / max(sum(a.cpu), 1e-9):.2f}x the CPU time, "
                f"{max(b.max_rss) / max(a.max_rss):.2f}x the peak memory"
            )
    return lines


def figure(stages: list[Stage], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    for name in sorted({s.name for s in stages}):
        runs = sorted((s for s in stages if s.name == name), key=lambda s: s.images)
        ax.plot([s.images for s in runs], [s.total for s in runs], marker="o", label=name)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("images")
    ax.set_ylabel("time, all jobs (s)")
    ax.set_title("Image stages against the number of images")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", type=Path, help="finished workflow directories, smallest first")
    ap.add_argument("--dataset", default="synthetic_large", help="the dataset measured (default synthetic_large)")
    ap.add_argument("--figure", type=Path, help="write the log-log figure here (e.g. docs/images/scaling.png)")
    args = ap.parse_args()
    stages = [s for run in args.runs for s in read_run(run, args.dataset)]
    print(table(stages))
    for line in ratios(stages):
        print(line)
    if args.figure:
        figure(stages, args.figure)
        print(f"figure: {args.figure}")


if __name__ == "__main__":
    main()
