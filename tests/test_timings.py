"""Jobs write their timings as a record beside the log (udm.core.rulelog), and
perf/run.py reads those records rather than log lines."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

from udm.core.rulelog import timings_path, write_timings

ROOT = Path(__file__).resolve().parents[1]


def perf_run():
    spec = importlib.util.spec_from_file_location("perf_run", ROOT / "perf" / "run.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_stage_s_timings_land_beside_its_log(tmp_path):
    log = tmp_path / "kernel.log"
    write_timings(log, "train_classifiers", 3.5, {"solver_seconds": 1.25, "around_solver_seconds": 2.0})
    record = json.loads(timings_path(log).read_text())
    assert timings_path(log) == tmp_path / "kernel.log.timings.json"
    assert record == {
        "rule": "train_classifiers",
        "work_seconds": 3.5,
        "solver_seconds": 1.25,
        "around_solver_seconds": 2.0,
    }
    write_timings(log, "plot_figure", 0.5)  # a stage that returns nothing: the work seconds alone
    assert json.loads(timings_path(log).read_text()) == {"rule": "plot_figure", "work_seconds": 0.5}


def test_perf_reads_the_records(tmp_path):
    run = perf_run()
    logs = tmp_path / "logs" / "tiny"
    (logs / "train_classifiers").mkdir(parents=True)
    (logs / "benchmarks" / "train_classifiers").mkdir(parents=True)
    log = logs / "train_classifiers" / "kernel.log"
    log.write_text("no line here is parsed\n")
    write_timings(log, "train_classifiers", 4.0, {"solver_seconds": 1.0, "around_solver_seconds": 3.0})
    (logs / "benchmarks" / "train_classifiers" / "kernel.tsv").write_text("s\tmax_rss\n5.0\t100.0\n")
    shares = run.solver_shares(tmp_path)
    assert shares.to_dict("records") == [{"job": "tiny/kernel", "solver s": 1.0, "around s": 3.0, "around share": 0.75}]
    jobs = run.job_records(tmp_path)
    assert jobs["work_seconds"].tolist() == [4.0] and jobs["seconds"].tolist() == [5.0]
