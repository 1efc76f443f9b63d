"""udm.core.workers: a job's independent units in worker processes - in unit
order, one thread each, their log lines in the job's log, their bad-input errors
the same one clear line. (The VAE and PV-DM results through a pool:
tests/test_vae.py and tests/test_negatives.py.)"""

from __future__ import annotations

import logging
import os
import pickle
import subprocess
import sys
from functools import partial
from pathlib import Path

import pandas as pd
import pytest

from udm.core.errors import DiskFullError, InputError
from udm.core.workers import in_process, unit_map
from udm.text.pvdm import train_paragraph_vectors

SCRIPTS = Path(__file__).resolve().parents[1] / "workflow" / "scripts"


def process_id(_unit: object) -> int:
    return os.getpid()


def log_unit(unit: int) -> int:
    logging.getLogger("udm.test_unit").info("unit %d done", unit)
    return unit


@pytest.fixture(scope="module")
def pool():
    with unit_map(2) as map_units:
        yield map_units


def test_one_worker_runs_the_units_here():
    with unit_map(1) as map_units:
        assert map_units is in_process
        assert list(map_units(process_id, [0, 1])) == [os.getpid()] * 2


def test_two_workers_give_the_results_in_unit_order(pool):
    assert list(pool(abs, range(0, -40, -1))) == list(range(40))
    pids = set(pool(process_id, range(8)))
    assert os.getpid() not in pids and len(pids) <= 2


def test_each_worker_runs_on_one_thread(pool):
    # Snakemake sets these to the job's threads; numpy, OpenMP and torch read them when they load
    assert list(pool(os.getenv, ["OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"])) == ["1"] * 3


def test_worker_log_lines_reach_this_process_naming_the_worker(caplog):
    caplog.set_level(logging.INFO)
    with unit_map(2) as map_units:  # workers log at the level the job's logging had when they started
        list(map_units(log_unit, [1, 2, 3]))
    lines = [r.getMessage() for r in caplog.records if r.name == "udm.test_unit"]
    assert sorted(line.split(": ", 1)[1] for line in lines) == ["unit 1 done", "unit 2 done", "unit 3 done"]
    assert all(line.startswith(("worker 1: ", "worker 2: ")) for line in lines), lines


def test_errors_rebuild_from_their_parts_across_processes():
    err = pickle.loads(pickle.dumps(InputError("x.parquet", "bad row", where=3)))
    assert (type(err), str(err), err.path, err.problem, err.where) == (
        InputError,
        "x.parquet:3: bad row",
        "x.parquet",
        "bad row",
        3,
    )
    full = pickle.loads(pickle.dumps(DiskFullError("results/t.csv")))
    assert str(full) == str(DiskFullError("results/t.csv"))


def test_a_bad_input_error_in_a_worker_is_raised_here_as_is(pool):
    tokens = pd.DataFrame({"instance_id": ["a"], "description_id": ["d1"], "tokens": [["red"]]})
    with pytest.raises(InputError) as info:
        list(pool(partial(train_paragraph_vectors, tokens, seed=0), [["a"], ["missing"]]))
    assert str(info.value) == "<config>: no description for training instance 'missing'"


def test_a_rule_script_with_a_worker_error_stops_with_one_line_and_runs_once(tmp_path):
    """As Snakemake runs a rule's script: a file with no __main__ guard, which
    spawned workers must not run again; the worker's bad-input error is one
    line from the rule glue, no traceback."""
    script = tmp_path / "rule_script.py"
    script.write_text(
        f"""
import sys, types
from functools import partial
sys.path.insert(0, {str(SCRIPTS)!r})
import pandas as pd
from udm.core import rulelog
from udm.core.workers import unit_map
from udm.text.labels import build_fold_labels

print("script top level", flush=True)
smk = types.SimpleNamespace(log=[{str(tmp_path / "job.log")!r}], rule="select_negatives")
folds = pd.DataFrame({{"instance_id": ["a"], "fold": [0]}})
tokens = pd.DataFrame({{"instance_id": ["a"], "description_id": ["d1"], "tokens": [["red"]]}})

def main():
    with unit_map(2) as map_units:
        list(map_units(partial(build_fold_labels, tokens, folds, min_mentions=0, min_positive_instances=1), [0]))

rulelog.run(smk, main)
"""
    )
    result = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 1, result.stderr
    assert result.stdout.count("script top level") == 1
    assert "ERROR (rule select_negatives): <config>: labels.min_mentions must be at least 1" in result.stderr
    assert "Traceback" not in result.stderr
    assert "bad input: <config>: labels.min_mentions must be at least 1" in (tmp_path / "job.log").read_text()
