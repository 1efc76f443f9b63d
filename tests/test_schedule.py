"""perf/schedule.py: list schedules with known answers, and reading real records."""

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("schedule_cli", ROOT / "perf" / "schedule.py")
schedule = importlib.util.module_from_spec(spec)
sys.modules[spec.name] = schedule  # dataclasses look their module up there
spec.loader.exec_module(schedule)


def dag(seconds, edges, threads=None, rules=None):
    """Jobs 1..n with the given seconds; edges (a, b): b depends on a."""
    jobs = {
        j: schedule.Job(
            jobid=j,
            rule=(rules or {}).get(j, f"r{j}"),
            threads=(threads or {}).get(j, 1),
            seconds=s,
        )
        for j, s in seconds.items()
    }
    deps = {j: set() for j in jobs}
    for a, b in edges:
        deps[b].add(a)
    return jobs, deps


def wall(jobs, deps, nodes, latency=0.0, cores=None, local=(), local_cores=1):
    machine = schedule.Machine(
        nodes=nodes,
        cores=cores,
        latency=latency,
        local_rules=frozenset(local),
        local_cores=local_cores,
    )
    return schedule.simulate(jobs, deps, machine)


def test_chain_is_the_sum_whatever_the_nodes_and_pays_latency_per_job():
    jobs, deps = dag({1: 10, 2: 20, 3: 30}, [(1, 2), (2, 3)])
    assert wall(jobs, deps, 1) == 60
    assert wall(jobs, deps, 64) == 60
    assert wall(jobs, deps, 4, latency=5) == 75
    assert schedule.critical_path(jobs, deps, lambda j: j.seconds) == [1, 2, 3]


def test_fan_out_spreads_over_nodes_and_local_rules_skip_latency():
    seconds = {1: 10, 2: 20, 3: 20, 4: 20, 5: 20, 6: 1}
    edges = [(1, k) for k in (2, 3, 4, 5)] + [(k, 6) for k in (2, 3, 4, 5)]
    jobs, deps = dag(seconds, edges, rules={6: "gather"})
    assert wall(jobs, deps, 1) == 91
    assert wall(jobs, deps, 2) == 51
    assert wall(jobs, deps, 4) == 31
    assert wall(jobs, deps, 4, latency=5) == 15 + 25 + 6
    assert wall(jobs, deps, 4, latency=5, local=["gather"]) == 15 + 25 + 1


def test_longest_remaining_path_goes_first():
    # job 3 heads a chain 3 -> 4; run by jobid, 1 and 2 would go first (30 s)
    jobs, deps = dag({1: 10, 2: 10, 3: 10, 4: 10}, [(3, 4)])
    assert wall(jobs, deps, 2) == 20
    jobs[1].priority = jobs[2].priority = 10  # a rule's priority: comes before the path
    assert wall(jobs, deps, 2) == 30


def test_cores_per_node_packs_jobs_by_threads():
    jobs, deps = dag({1: 10, 2: 10, 3: 10}, [], threads={1: 2, 2: 1, 3: 1})
    assert wall(jobs, deps, 1, cores=2) == 20  # the 2-thread job alone, then 2 and 3
    assert wall(jobs, deps, 1, cores=1) == 30  # threads capped at the node's cores
    assert wall(jobs, deps, 3) == 10  # one job a node


def test_parse_a_snakemake_log_with_benchmarks_and_log_times(tmp_path):
    log = """\
Job stats:
job        count
[Fri Dec 25 04:18:02 2026]
localrule prepare_dataset:
    output: results/d/dataset/images.parquet, results/d/dataset/folds.parquet
    log: logs/d/prepare_dataset.log
    jobid: 2
    benchmark: logs/d/benchmarks/prepare_dataset.tsv
    reason: Missing output files: results/d/dataset/folds.parquet
    wildcards: dataset=d
    resources: tmpdir=/tmp, runtime=10, mem_mb=2000, mem=2 GB, mem_mib=1908
Shell command: None
[Fri Dec 25 04:18:03 2026]
localrule record_platform:
    output: results/d/tables/platform.json
    jobid: 5
    reason: Missing output files: results/d/tables/platform.json
Shell command: None
Select jobs to execute...
[Fri Dec 25 04:18:23 2026]
Finished jobid: 5 (Rule: record_platform)
[Fri Dec 25 04:18:30 2026]
Finished jobid: 2 (Rule: prepare_dataset)
Execute 1 jobs...
[Fri Dec 25 04:18:30 2026]
localrule train_classifiers:
    input: results/d/dataset/folds.parquet, results/d/embeddings/kernel.parquet
    output: results/d/predictions/kernel.parquet
    jobid: 7
    benchmark: logs/d/benchmarks/train_classifiers/kernel.tsv
    wildcards: dataset=d, fs=kernel
    threads: 2
Shell command: None
"""
    bench = tmp_path / "logs/d/benchmarks"
    bench.mkdir(parents=True)
    (bench / "prepare_dataset.tsv").write_text(
        "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"
        "28.05\t0:00:28\t160.40\t635.66\t82.16\t98.84\t0.07\t11.70\t25.27\t7.32\n"
        "30.05\t0:00:30\t160.40\t635.66\t82.16\t98.84\t0.07\t11.70\t25.27\t9.32\n"
    )
    jobs = schedule.parse_jobs(log)
    assert sorted(jobs) == [2, 5, 7]
    assert jobs[2].outputs == ("results/d/dataset/images.parquet", "results/d/dataset/folds.parquet")
    assert jobs[7].threads == 2 and jobs[7].wildcards == "dataset=d, fs=kernel"
    assert jobs[7].label == "train_classifiers[dataset=d, fs=kernel]"
    assert schedule.dependencies(jobs) == {2: set(), 5: set(), 7: {2}}

    schedule.assign_durations(jobs, tmp_path, default_seconds=3.0)
    assert (jobs[2].seconds, jobs[2].source) == (29.05, "benchmark")  # mean of 2 rows
    assert (jobs[5].seconds, jobs[5].source) == (20.0, "log")
    assert (jobs[7].seconds, jobs[7].source) == (3.0, "default")  # no file, never finished
    schedule.assign_durations(jobs, tmp_path, default_seconds=3.0, column="cpu_time")
    assert jobs[2].seconds == pytest.approx(8.32)


def test_group_members_and_checkpoints_are_jobs_too():
    listing = (
        "group job text (jobs in lexicogr. order):\n"
        "    localrule tokenize_descriptions:\n        output: t\n        jobid: 3\n"
        "    rule select_negatives:\n        input: t\n        output: n\n        jobid: 4\n"
        "checkpoint split:\n    input: n\n    output: s\n    jobid: 5\n"
    )
    jobs = schedule.parse_jobs(listing)
    assert [jobs[j].rule for j in (3, 4, 5)] == ["tokenize_descriptions", "select_negatives", "split"]
    assert schedule.dependencies(jobs) == {3: set(), 4: {3}, 5: {4}}


def test_local_rules_are_read_from_the_workflow():
    local = schedule.read_local_rules(ROOT / "workflow" / "rules" / "cluster.smk")
    assert {"all", "plot_figure", "make_tables"} <= local
    assert not local & {"pretrain_vae", "train_classifiers", "extract_features"}


def test_command_line_prints_the_table_and_the_critical_path(tmp_path, capsys):
    listing = tmp_path / "dry_run.txt"
    listing.write_text("rule a:\n    output: x\n    jobid: 1\n\nrule b:\n    input: x\n    output: y\n    jobid: 2\n\n")
    schedule.main(
        [str(listing), "--run-dir", str(tmp_path), "--nodes", "1", "2", "--default-seconds", "10", "--local-rules"]
    )
    out = capsys.readouterr().out
    assert "2 jobs, 20.0 s of job time" in out
    assert "     2 |     30.0 s (0 min 30.0 s)" in out  # 2 x (5 s latency + 10 s)
    assert out.rstrip().endswith("total 30.0 s (0 min 30.0 s)")


def test_recorded_wall_reads_the_elapsed_time_and_the_job_span():
    log = (
        "[Fri Dec 25 05:51:20 2026]\nlocalrule a:\n    output: x\n    jobid: 1\n"
        "Shell command: None\n[Fri Dec 25 05:53:56 2026]\nFinished jobid: 1 (Rule: a)\n"
        "Elapsed time: 0:02:47.764963\n"
    )
    jobs = schedule.parse_jobs(log)
    assert schedule.recorded_wall(log, jobs) == (
        "recorded run: elapsed 167.8 s (Snakemake's, DAG building included), first job start to last job end 156 s"
    )
