"""Measure the pipeline on this machine and print the figures (asserts nothing).

    python perf/run.py                  # everything below
    python perf/run.py --skip-scaling   # only the default run and the solvers
    python perf/run.py --solvers-only . # only the solvers, on this checkout's results
    python perf/run.py --solvers-only DIR --configfile .test/config/config.yaml --dataset tiny \
        --solver-threads 1 --solver-repeats 1   # the smallest case: a finished run of the test config
    python perf/run.py --real-shape-only # only the UW-300-shaped case (6.)
    python perf/run.py --skip-scaling --repeat 3  # cold, no-op and real-shape runs 3 times each

`--repeat N` runs cases 1, 2 and 6 N times (new working directories) and
prints min / median / max. The solver's compile is cached user-wide
(udm.models.solvers.solver_cache), so only a machine's first run compiles it;
`--fresh-solver-cache` makes every cold run compile it, as that first run.

1. The cold default run (every experiment of config/config.yaml) in a fresh
   working directory: wall time, the time of each stage summed over its jobs
   (Snakemake `benchmark:` records), and how much of it is orchestration (job
   start-up and imports, DAG building) rather than the library's work (the
   work_seconds of the timings record every job writes beside its log).
2. The no-op rerun's wall time.
3. Classifiers on one fold's real workload (from the cold run's artifacts): the
   batched Newton solver against scikit-learn, in the same process.
4. VAE: seconds per model from the cold run's jobs.
5. Scaling: the synthetic dataset at 1x, 4x and 16x the default number of
   instances (English, kernel features, full training data, lr and UDM-50):
   time per stage, its growth per step of the scale, and each stage's peak
   memory against its rule's declared mem_mb.
6. The real-data path: a dataset with the public 300-object set's shape
   (perf/uw300_shape.py: 51 classes, 5 of 3 instances, 5 images each, a
   51-value feature table, 6-34 descriptions per instance) run through
   config/examples/uw300.yaml unchanged: wall time and stage sums.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd
import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "workflow" / "scripts"))
sys.path.insert(0, str(REPO / "perf"))

from udm.core.rulelog import timings_path  # noqa: E402

# Arguments every measured run passes on to Snakemake, e.g. --set-threads.
SNAKEMAKE_EXTRA: list[str] = []


def run_snakemake(workdir: Path, *args: str, env: dict[str, str] | None = None) -> float:
    cmd = [
        sys.executable,
        "-m",
        "snakemake",
        "--cores",
        "2",
        "--snakefile",
        str(REPO / "Snakefile"),
        "--directory",
        str(workdir),
        *SNAKEMAKE_EXTRA,
        *args,
    ]
    start = time.perf_counter()
    result = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, **(env or {})})
    wall = time.perf_counter() - start
    if result.returncode != 0:
        sys.exit(f"snakemake failed in {workdir}:\n{result.stderr[-3000:]}")
    return wall


def job_records(workdir: Path) -> pd.DataFrame:
    """One row per job: rule, wall seconds and peak RSS (benchmark file), and the
    seconds the library worked (its timings record, `<log>.timings.json`)."""
    rows = []
    # records: logs/<dataset>/benchmarks/<rule>[/<job>].tsv; logs: logs/<dataset>/<rule>[/<job>].log
    for tsv in sorted((workdir / "logs").glob("*/benchmarks/**/*.tsv")):
        rel = tsv.relative_to(workdir / "logs")
        dataset, job = rel.parts[0], Path(*rel.parts[2:])
        rule = job.parts[0].removesuffix(".tsv")
        bench = pd.read_csv(tsv, sep="\t")
        record = timings(workdir / "logs" / dataset / job.with_suffix(".log"))
        work = record.get("work_seconds")
        rows.append(
            {
                "rule": rule,
                "job": str(rel),
                "seconds": float(bench["s"].iloc[-1]),
                "max_rss_mb": float(bench["max_rss"].iloc[-1]),
                "work_seconds": work,
            }
        )
    return pd.DataFrame(rows)


def print_stages(jobs: pd.DataFrame, wall: float) -> None:
    stages = jobs.groupby("rule").agg(
        jobs=("job", "count"),
        seconds=("seconds", "sum"),
        work=("work_seconds", "sum"),
        peak_rss_mb=("max_rss_mb", "max"),
    )
    stages = stages.sort_values("seconds", ascending=False)
    print(stages.round(1).to_string())
    job_s, work_s = jobs["seconds"].sum(), jobs["work_seconds"].fillna(0).sum()
    startup = job_s - work_s
    print(
        f"\njobs: {len(jobs)}; summed job time {job_s:.1f} s, library work {work_s:.1f} s, "
        f"job start-up and imports {startup:.1f} s ({startup / job_s:.0%} of job time)"
    )
    # Two cores: a perfectly packed run would take job_s / 2. What is left of the
    # wall time is Snakemake's own work (DAG, scheduling) and cores idling while
    # the DAG's dependencies leave only one job runnable.
    idle_or_snakemake = max(0.0, wall - job_s / 2)
    print(f"wall {wall:.1f} s on 2 cores; packed job time {job_s / 2:.1f} s")
    print(
        f"orchestration (job start-up and imports, over 2 cores) {startup / 2:.1f} s = {startup / 2 / wall:.0%} of wall; "
        f"Snakemake's own time and idle cores {idle_or_snakemake:.1f} s = {idle_or_snakemake / wall:.0%} of wall"
    )


def classifier_figures(
    workdir: Path,
    threads: int = 1,
    repeats: int = 3,
    configfiles: tuple[Path, ...] = (),
    dataset: str = "synthetic",
) -> None:
    """Both solvers on fold 0 of a finished run in `workdir` (of config/config.yaml
    with `configfiles` merged over it, as Snakemake merges them), in this process,
    with the same threads, on two workloads: table1 alone (full data, pvdm
    negatives, lr, predefined, UDM-12/50/100; the default config's `synthetic`
    dataset only), and everything the kernel classifier job trains for that fold
    (every training fraction and negative strategy as well).

    The machine's timing noise is +-15 %, so each solver runs `repeats` times
    (alternating) and the fastest run counts.  "fits" is the time inside the
    solver calls alone (same inputs for both, as the fold driver times them);
    "stage" adds the data preparation and prediction the driver does around them."""
    from udm.core.artifacts import embedding_file, frame_of, read_feature_tables, read_table
    from udm.core.config import validated
    from udm.core.plan import ALL_TRAINING, Plan
    from udm.core.vocab import TrainingFraction
    from udm.data.subsets import at_fraction, training_images
    from udm.features.combine import combine_feature_tables
    from udm.models.training.driver import TrainingRequest
    from udm.models.training.driver import train as train_folds
    from udm.models.training.folds import cross_validation_folds

    d = workdir / "results" / dataset
    features, groups = combine_feature_tables(read_feature_tables([d / "features" / "kernel.parquet"]))
    images = read_table(d / "dataset" / "images.parquet", "images")
    folds = read_table(d / "dataset" / "folds.parquet", "folds")
    categories = read_table(d / "dataset" / "concept_categories.parquet", "concept_categories")
    all_labels = read_table(d / "labels" / "en.parquet", "labels")
    all_negatives = read_table(d / "negatives" / "en.parquet", "negatives")
    config = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    for extra in configfiles:  # Snakemake's --configfile: nested keys merged over the default
        config = merged(config, yaml.safe_load(Path(extra).read_text()))
    config = validated(config)
    table1 = [
        {
            "pct": "p100",
            "vae_subset": ALL_TRAINING,
            "settings": [
                {
                    "language": "en",
                    "negatives": "pvdm",
                    "methods": ["lr", "predefined", "udm"],
                    "latent_dims": [12, 50, 100],
                }
            ],
        }
    ]
    job = [
        {**r, "settings": [s for s in r["settings"] if s["language"] == "en"]}
        for r in Plan(config).classifier_runs(dataset, "kernel")
    ]
    workloads = (
        (("table1", table1), ("kernel job", job))
        if dataset == "synthetic" and not configfiles
        else (("kernel job", job),)
    )
    params = {**config["classifier"], "C": 1.0, "class_weight": "balanced"}

    seconds = {"fits": 0.0}  # the solver calls' time, as the fold driver returns it

    def inputs_of(runs):
        """The fold driver's request per run but its classifier settings, read once (outside the timing)."""
        out = []
        for run in runs:
            fraction = TrainingFraction.parse(run["pct"]).value
            latents = sorted({L for s in run["settings"] for L in s["latent_dims"]})
            out.append(
                dict(
                    features=features,
                    groups=groups,
                    images=images,
                    categories=categories,
                    embeddings={
                        L: read_table(embedding_file(d / "embeddings" / "kernel", run["vae_subset"], L), "embeddings")
                        for L in latents
                    },
                    labels={"en": at_fraction(all_labels, fraction)},
                    negatives={"en": at_fraction(all_negatives, fraction)},
                    folds=cross_validation_folds(
                        images, folds, {0: training_images(images, folds, 0, fraction, config["seed"])}
                    ),
                    settings=run["settings"],
                    feature_set="kernel",
                    fraction=fraction,
                    threads=threads,
                )
            )
        return out

    def train(inputs, solver, **settings):
        outputs = []
        for kw in inputs:
            result = train_folds(TrainingRequest(**kw, params={**params, "solver": solver, **settings}))
            seconds["fits"] += result.solver_seconds
            outputs.append(frame_of(result.predictions))
        return pd.concat(outputs, ignore_index=True)

    for name, runs in workloads:
        inputs = inputs_of(runs)
        best = {s: {"stage": float("inf"), "fits": float("inf")} for s in ("batched", "sklearn")}
        outputs = {}
        for _ in range(repeats):
            for solver in ("batched", "sklearn"):
                seconds["fits"] = 0.0
                start = time.perf_counter()
                outputs[solver] = train(inputs, solver)
                best[solver]["stage"] = min(best[solver]["stage"], time.perf_counter() - start)
                if seconds["fits"] == 0.0:
                    raise RuntimeError(
                        f"the {solver} solver's fits were not timed: the fold driver returned no solver time"
                    )
                best[solver]["fits"] = min(best[solver]["fits"], seconds["fits"])
        keys = ["fraction", "language", "negatives", "concept", "method", "latent_dim", "image_id"]
        n_models = outputs["batched"][keys[:-1]].drop_duplicates().shape[0]
        a = outputs["batched"].sort_values(keys)["probability"].to_numpy(float)
        b = outputs["sklearn"].sort_values(keys)["probability"].to_numpy(float)
        print(
            f"fold 0, {name} ({len(runs)} training fraction(s)): {n_models} classifiers, {len(a)} test "
            f"probabilities; fastest of {repeats} runs, {threads} thread(s)"
        )
        for part in ("fits", "stage"):
            bt, st = best["batched"][part], best["sklearn"][part]
            print(f"  {part:5s}: batched Newton {bt:.2f} s, scikit-learn {st:.2f} s: {st / bt:.1f}x")
        print(f"  max |p_batched - p_sklearn| = {abs(a - b).max():.2e}")
        if name == "table1" and threads == 1:
            reference_tolerances(inputs, train, seconds, a, keys)


def merged(base: dict, extra: dict) -> dict:
    out = dict(base)
    for key, value in extra.items():
        out[key] = merged(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def reference_tolerances(inputs, train, seconds, batched, keys, tolerances=(1e-4, 1e-6, 1e-7, 1e-8)) -> None:
    """Is the reference as fast as it may be?  scikit-learn's lbfgs at looser
    tolerances is faster, but the agreement the tests demand (1e-4) needs one
    that gets close to the optimum; one run each (the time is indicative)."""
    import warnings

    print("  scikit-learn reference at other tolerances (one run each; the default is 1e-4):")
    for tol in tolerances:
        seconds["fits"] = 0.0
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # lbfgs warns where it stops at max_iter
            probabilities = train(inputs, "sklearn", tol=tol).sort_values(keys)["probability"].to_numpy(float)
        print(
            f"    tol {tol:g}: fits {seconds['fits']:.2f} s, max |p_sklearn - p_batched| = "
            f"{abs(probabilities - batched).max():.1e}"
        )


def vae_figures(jobs: pd.DataFrame, workdir: Path) -> None:
    vae = jobs[jobs["rule"] == "pretrain_vae"]
    n_models = 0
    for loss in (workdir / "results").glob("*/embeddings/*/*/latent*_loss.parquet"):
        # one VAE per (fold, seed) in each latent size's loss file
        n_models += len(pd.read_parquet(loss, columns=["fold", "vae_seed"]).drop_duplicates())
    print(
        f"{n_models} VAEs in {len(vae)} jobs: {vae['work_seconds'].sum() / max(n_models, 1):.2f} s of training per VAE "
        f"(job wall incl. start-up {vae['seconds'].sum() / max(n_models, 1):.2f} s per VAE)"
    )


def scaling_config(scale: int) -> dict:
    name = f"scale{scale}"
    return {
        "seed": 20240521,
        "datasets": {
            name: {
                "source": "synthetic",
                "languages": ["en"],
                "synthetic": {"preset": "default", "n_instances": 72 * scale},
            }
        },
        "experiments": {
            f"{name}_run": {
                "dataset": name,
                "languages": ["en"],
                "features": ["kernel"],
                "negatives": ["pvdm"],
                "fractions": [1.0],
                "latent_dims": [50],
                "methods": ["lr", "udm"],
            }
        },
        "run_experiments": [f"{name}_run"],
    }


def declared_mem_mb() -> dict[str, int]:
    """Each rule's declared `resources: mem_mb` (read from the rule files)."""
    out = {}
    for smk in sorted((REPO / "workflow" / "rules").glob("*.smk")):
        for rule, body in re.findall(r"^rule (\w+):\n(.*?)(?=^rule |\Z)", smk.read_text(), re.S | re.M):
            m = re.search(r"mem_mb=(\d+)", body)
            if m:
                out[rule] = int(m.group(1))
    return out


def scaling(scales: list[int], base: Path) -> None:
    print("\n== scaling (English, kernel, full data, lr + UDM-50) ==", flush=True)
    rows = []
    for scale in scales:
        work = base / f"scale{scale}"
        work.mkdir()
        cfg = work / "config.yaml"
        cfg.write_text(yaml.safe_dump(scaling_config(scale)))
        wall = run_snakemake(work, "--configfile", str(cfg))
        per = job_records(work).groupby("rule").agg(seconds=("seconds", "sum"), rss=("max_rss_mb", "max"))
        for rule, r in per.iterrows():
            rows.append({"scale": scale, "stage": rule, "seconds": r["seconds"], "peak_rss_mb": r["rss"]})
        rows.append({"scale": scale, "stage": "WALL", "seconds": wall, "peak_rss_mb": float("nan")})
        print(f"-- {scale}x ({72 * scale} instances): wall {wall:.1f} s", flush=True)
        print_solver_shares(work, f"   {scale}x")
    table = pd.DataFrame(rows)
    seconds = table.pivot_table(index="stage", columns="scale", values="seconds")
    # growth per step of the scale (4x data per step with the default scales)
    for lo, hi in zip(scales, scales[1:]):
        seconds[f"x{hi // lo} growth {lo}->{hi}"] = seconds[hi] / seconds[lo]
    seconds.columns = [f"{c}x s" if isinstance(c, int) else c for c in seconds.columns]
    print(seconds.round(2).to_string())
    peak = table[table["stage"] != "WALL"].pivot_table(index="stage", columns="scale", values="peak_rss_mb")
    peak.columns = [f"{c}x MB" for c in peak.columns]
    declared = declared_mem_mb()
    peak["declared mem_mb"] = [declared.get(rule) for rule in peak.index]
    print("\npeak memory per job (max over the stage's jobs) against the rule's declared mem_mb:")
    print(peak.round(0).to_string())


def real_shape(base: Path, repeat: int = 1) -> None:
    """Case 6: the UW-300-shaped files through the example config."""
    from uw300_shape import write_uw300_shape

    print("== UW-300-shaped files through config/examples/uw300.yaml ==", flush=True)
    walls, runs = [], {}
    for i in range(1, repeat + 1):
        work = base / f"uw300_{i}"
        work.mkdir()
        write_uw300_shape(work)
        walls.append(run_snakemake(work, "--configfile", str(REPO / "config" / "examples" / "uw300.yaml")))
        runs[f"run {i}"] = job_records(work)
        print(f"run {i}: wall {walls[-1]:.1f} s; {compile_note(work)}", flush=True)
    print(f"real-data-shaped run wall time: {spread(walls)}")
    print_stage_runs(runs, walls)
    print_solver_shares(base / "uw300_1", "\nrun 1")


def spread(walls: list[float]) -> str:
    """'251.3 s' or 'min 250.1 / median 251.3 / max 260.0 s over 3 runs'."""
    if len(walls) == 1:
        return f"{walls[0]:.1f} s"
    s = pd.Series(walls)
    return f"min {s.min():.1f} / median {s.median():.1f} / max {s.max():.1f} s over {len(walls)} runs"


def compile_note(workdir: Path) -> str:
    """What the run's compile_solver job logged: compiled, or loaded from the cache."""
    log = workdir / "logs" / "compile_solver.log"
    if not log.exists():
        return "no compile_solver job"
    text = log.read_text()
    m = re.search(r"classifier solver (?:ready|compiled|loaded from the cache) in ([0-9.]+) s", text)
    compiled = "compiling the classifier solver" in text
    took = f"{m.group(1)} s" if m else "?"
    return f"solver {'compiled' if compiled else 'loaded from the cache'} in {took} (compile_solver job)"


def timings(log: Path) -> dict:
    """A job's timings record (udm.core.rulelog.write_timings), or {} where it has none."""
    path = timings_path(log)
    return json.loads(path.read_text()) if path.exists() else {}


def solver_shares(workdir: Path) -> pd.DataFrame:
    """Each train_classifiers job's timings record: seconds in the solver calls
    and around them (reading, training sets, prediction frames, writing)."""
    rows = []
    for log in sorted((workdir / "logs").glob("*/train_classifiers/*.log")):
        record = timings(log)
        if "solver_seconds" in record:
            solver, around = record["solver_seconds"], record["around_solver_seconds"]
            job = f"{log.parent.parent.name}/{log.stem}"
            rows.append(
                {"job": job, "solver s": solver, "around s": around, "around share": around / (solver + around)}
            )
    return pd.DataFrame(rows)


def print_solver_shares(workdir: Path, title: str) -> None:
    shares = solver_shares(workdir)
    if shares.empty:
        return
    total = shares[["solver s", "around s"]].sum()
    print(
        f"{title}: the classifier jobs' work around the solver is {total['around s'] / total.sum():.0%} of their "
        f"time ({total['around s']:.1f} of {total.sum():.1f} s)"
    )
    print(shares.round({"solver s": 2, "around s": 2, "around share": 2}).to_string(index=False))


def print_stage_runs(runs: dict[str, pd.DataFrame], walls: list[float]) -> None:
    """Stage sums of every run side by side; the first run's full breakdown."""
    if len(runs) > 1:
        side = pd.DataFrame({name: jobs.groupby("rule")["seconds"].sum() for name, jobs in runs.items()})
        print("stage seconds summed over jobs, per run:")
        print(side.sort_values(side.columns[0], ascending=False).round(1).to_string())
    first = next(iter(runs))
    print(f"\n{first} in full:")
    print_stages(runs[first], walls[0])


def cold_runs(base: Path, repeat: int, fresh_solver_cache: bool) -> Path:
    """Case 1 and 2, `repeat` times, each in a new working directory; returns the first."""
    default = str(REPO / "config" / "config.yaml")
    walls, noops, runs = [], [], {}
    for i in range(1, repeat + 1):
        cold = base / f"cold{i}"
        cold.mkdir()
        env = {"UDM_CACHE_DIR": str(base / f"solver_cache{i}")} if fresh_solver_cache else {}
        walls.append(run_snakemake(cold, "--configfile", default, env=env))
        noops.append(run_snakemake(cold, "--configfile", default, env=env))
        runs[f"run {i}"] = job_records(cold)
        print(f"run {i}: cold {walls[-1]:.1f} s, no-op {noops[-1]:.1f} s; {compile_note(cold)}", flush=True)
    print(f"cold run wall time: {spread(walls)}")
    print(f"no-op rerun wall time: {spread(noops)}")
    print_stage_runs(runs, walls)
    print_solver_shares(base / "cold1", "\nrun 1")
    return base / "cold1"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-scaling", action="store_true")
    ap.add_argument("--scaling-only", action="store_true", help="only the scaling rows")
    ap.add_argument("--scales", type=int, nargs="+", default=[1, 4, 16])
    ap.add_argument("--keep", action="store_true", help="keep the working directories")
    ap.add_argument("--skip-real-shape", action="store_true", help="leave out the UW-300-shaped case")
    ap.add_argument("--real-shape-only", action="store_true", help="only the UW-300-shaped case")
    ap.add_argument("--repeat", type=int, default=1, help="cold, no-op and real-shape runs, for their spread")
    ap.add_argument(
        "--fresh-solver-cache",
        action="store_true",
        help="compile the solver in every cold run (a new UDM_CACHE_DIR), as on a machine that never ran it",
    )
    ap.add_argument(
        "--solvers-only",
        metavar="WORKDIR",
        type=Path,
        help="only the solver comparison, on the artifacts of a finished default run in WORKDIR",
    )
    ap.add_argument(
        "--configfile",
        nargs="+",
        type=Path,
        default=[],
        help="with --solvers-only: the config files the run in WORKDIR was made with (over config/config.yaml)",
    )
    ap.add_argument("--dataset", default="synthetic", help="with --solvers-only: the dataset whose fold 0 is timed")
    ap.add_argument("--solver-threads", type=int, nargs="+", default=[1, 2], help="BLAS threads of the comparison")
    ap.add_argument("--solver-repeats", type=int, default=3, help="runs of each solver; the fastest counts")
    ap.add_argument(
        "--skip-solver-comparison",
        action="store_true",
        help="leave out the batched-solver against scikit-learn timings (several minutes)",
    )
    ap.add_argument(
        "--set-threads",
        nargs="+",
        default=[],
        metavar="RULE=N",
        help="passed on to every Snakemake run, to compare a rule's thread count",
    )
    args = ap.parse_args()
    if args.set_threads:
        SNAKEMAKE_EXTRA.extend(["--set-threads", *args.set_threads])
    if args.solvers_only:
        for threads in args.solver_threads:
            classifier_figures(args.solvers_only, threads, args.solver_repeats, tuple(args.configfile), args.dataset)
        return
    base = Path(tempfile.mkdtemp(prefix="udm-bench-"))
    if args.real_shape_only:
        real_shape(base, args.repeat)
        return

    if not args.scaling_only:
        print("== cold default run (every experiment) and no-op rerun ==", flush=True)
        cold = cold_runs(base, args.repeat, args.fresh_solver_cache)
        if not args.skip_solver_comparison:
            print("\n== classifiers: batched solver vs scikit-learn, same process ==")
            for threads in args.solver_threads:
                classifier_figures(cold, threads, args.solver_repeats)
        print("\n== VAE ==")
        vae_figures(job_records(cold), cold)
    if not args.scaling_only and not args.skip_real_shape:
        real_shape(base, args.repeat)
    if not args.skip_scaling:
        scaling(args.scales, base)
    if args.keep:
        print(f"\nworking directories kept under {base}")
    else:
        import shutil

        shutil.rmtree(base, ignore_errors=True)


if __name__ == "__main__":
    main()
