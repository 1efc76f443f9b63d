"""The workflow on a real SLURM cluster: a one-node cluster on localhost that
.ci/slurm.sh installs (Debian's munge, slurmctld, slurmd) and starts for this
module, the tiny .test config run through `--executor slurm --workflow-profile
profiles/slurm`, and the same config run locally; every table must be the same.

Slow (a few minutes) and needs root and apt-get: marked `slurm`, a tier of its
own that a plain `pytest` leaves out (pyproject.toml); CI runs it with `-m slurm`. Where SLURM cannot
be set up (not root, no apt-get, the packages cannot be had, a slurm.conf of the
machine's own) it is skipped with the reason; any other failure to bring the
cluster up is an error."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

pytestmark = pytest.mark.slurm

REPO = Path(__file__).resolve().parents[1]
SNAKEFILE = REPO / "Snakefile"
PROFILE = REPO / "profiles" / "slurm"
TEST_CONFIG = REPO / ".test" / "config" / "config.yaml"
# a job per (feature set, fold) for the VAE and classifier stages, as a cluster
# runs them; the local run trains every fold in one job per feature set
FOLD_JOBS = REPO / "config" / "examples" / "cluster.yaml"
# the tiny config keeps the default config's folds
N_FOLDS = yaml.safe_load((REPO / "config" / "config.yaml").read_text())["cv"]["n_folds"]
SLURM_SH = REPO / ".ci" / "slurm.sh"
# .ci/slurm.sh's exit code for "SLURM cannot be set up on this machine"
CANNOT_INSTALL = 77

CLUSTER_SMK = REPO / "workflow" / "rules" / "cluster.smk"
# the rules that cluster.smk keeps out of the queue: the names after `localrules:`
LOCAL_RULES = set(re.findall(r"^\s+(\w+),", CLUSTER_SMK.read_text().split("localrules:")[1], flags=re.M))
# the tiny config's heavy stages, each at least one cluster job; "group:text" is each
# language's tokenize_descriptions + select_negatives as one job (the profile's groups)
HEAVY = {
    "prepare_dataset",
    "extract_features",
    "group:text",
    "pretrain_vae",
    "train_classifiers",
    "evaluate_predictions",
}
# status checks every few seconds instead of the profile's 40 s: the tiny jobs take
# seconds, and the test would otherwise mostly wait
FAST_STATUS = ["--slurm-init-seconds-before-status-checks", "5"]


@pytest.fixture(scope="module")
def slurm_env(tmp_path_factory):
    """A running one-node cluster for this module; the environment to reach it."""
    log = tmp_path_factory.mktemp("slurm_daemons") / "slurm.sh.log"
    with open(log, "w") as err:
        proc = subprocess.Popen(
            ["bash", str(SLURM_SH), "serve"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=err, text=True
        )
    conf = None
    for line in proc.stdout:  # up to READY, or to EOF if the script gives up
        if line.startswith("SLURM_CONF="):
            conf = line.strip().split("=", 1)[1]
        if line.strip() == "READY":
            break
    else:
        rc = proc.wait()
        tail = log.read_text()[-3000:]
        if rc == CANNOT_INSTALL:
            reason = [ln for ln in tail.splitlines() if "cannot be set up" in ln]
            pytest.skip(reason[-1] if reason else f"SLURM cannot be set up here:\n{tail}")
        pytest.fail(f".ci/slurm.sh could not start the cluster (exit {rc}):\n{tail}")
    try:
        assert conf, "slurm.sh printed READY without SLURM_CONF"
        yield {**os.environ, "SLURM_CONF": conf}
    finally:
        # closing its stdin makes slurm.sh stop the daemons it started and clean up
        proc.stdin.close()
        try:
            rc = proc.wait(timeout=120)
        except subprocess.TimeoutExpired:
            proc.terminate()
            rc = proc.wait(timeout=60)
        assert rc == 0, f".ci/slurm.sh exited {rc} on shutdown:\n{log.read_text()[-3000:]}"


def snakemake(workdir: Path, *args: str, env=None, snakefile: Path = SNAKEFILE) -> float:
    """Run Snakemake in workdir; the wall time in seconds."""
    workdir.mkdir(parents=True, exist_ok=True)
    cmd = [sys.executable, "-m", "snakemake", *args, "--snakefile", str(snakefile), "--directory", str(workdir)]
    start = time.perf_counter()
    result = subprocess.run(cmd, capture_output=True, text=True, cwd=workdir, env=env)
    wall = time.perf_counter() - start
    (workdir / "snakemake.out").write_text(result.stdout + result.stderr)
    if result.returncode != 0:
        logs = "\n".join(
            f"--- {p}\n{p.read_text()[-2000:]}" for p in sorted(workdir.glob(".snakemake/slurm_logs/**/*.log"))
        )
        raise AssertionError(f"{' '.join(cmd)} failed:\n{result.stdout[-4000:]}\n{result.stderr[-6000:]}\n{logs}")
    return wall


def cluster_jobs(env) -> list[dict]:
    """Every job the cluster knows (finished ones stay MinJobAge = 3600 s, .ci/slurm.sh)."""
    out = subprocess.run(
        ["squeue", "--states=all", "--noheader", "--format=%i|%k|%m|%l|%T"],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    ).stdout
    jobs = []
    for line in out.splitlines():
        jobid, comment, mem, limit, state = line.strip().split("|")
        jobs.append({"id": int(jobid), "comment": comment, "mem_mb": to_mb(mem), "limit": limit, "state": state})
    return sorted(jobs, key=lambda j: j["id"])


def to_mb(mem: str) -> int:
    m = re.fullmatch(r"([0-9.]+)([KMGT]?)", mem)
    assert m, mem
    return int(float(m.group(1)) * {"K": 1 / 1024, "": 1, "M": 1, "G": 1024, "T": 1024**2}[m.group(2)])


def job_name(comment: str) -> str:
    """The plugin comments a job rule_<rule>[_wildcards_<values>]; a group job
    rule_<group>_<its rules>."""
    return comment.removeprefix("rule_").split("_wildcards_")[0]


def profile() -> dict:
    return yaml.safe_load((PROFILE / "config.yaml").read_text())


def profile_resource(rule: str, name: str, attempt: int) -> int:
    """A rule's resource in profiles/slurm at an attempt, evaluated as Snakemake does."""
    return int(eval(str(profile()["set-resources"][rule][name]), {"attempt": attempt}))


def test_tiny_config_through_slurm_equals_local(slurm_env, tmp_path):
    before = {j["id"] for j in cluster_jobs(slurm_env)}

    local = tmp_path / "local"
    local_wall = snakemake(local, "--cores", "2", "--configfile", str(TEST_CONFIG))
    remote = tmp_path / "slurm"
    slurm_wall = snakemake(
        remote,
        "--executor",
        "slurm",
        "--workflow-profile",
        str(PROFILE),
        "--configfile",
        str(TEST_CONFIG),
        str(FOLD_JOBS),
        *FAST_STATUS,
        env=slurm_env,
    )
    print(f"\nlocal run {local_wall:.0f} s, SLURM run {slurm_wall:.0f} s")

    # every table the local run wrote, the SLURM run's fold jobs wrote identically
    tables = sorted(p.relative_to(local) for p in local.glob("results/*/tables/*.csv"))
    assert len(tables) >= 8, tables
    assert sorted(p.relative_to(remote) for p in remote.glob("results/*/tables/*.csv")) == tables
    for rel in tables:
        assert (remote / rel).read_text() == (local / rel).read_text(), f"{rel} differs from the local run"
    figures = sorted(p.relative_to(local) for p in local.glob("results/*/figures/*.png"))
    assert figures and all((remote / f).exists() for f in figures)

    # what went to the queue: the heavy rules only, each job with the profile's
    # mem_mb for attempt 1, each completed on its first attempt
    jobs = [j for j in cluster_jobs(slurm_env) if j["id"] not in before]
    set_resources, groups = profile()["set-resources"], profile()["groups"]
    text_members = sorted(r for r, g in groups.items() if g == "text")
    submitted = set()
    for j in jobs:
        name = job_name(j["comment"])
        assert name not in LOCAL_RULES, f"local rule {name} was submitted: {j}"
        assert name not in text_members, f"{name} was submitted alone, not in its group: {j}"
        assert j["state"] == "COMPLETED", j
        if name.startswith("text_"):
            # tokenize_descriptions, then select_negatives: the group asks for the larger memory
            assert name == "text_" + "_".join(text_members), j
            name = "group:text"
            expected_mem = max(profile_resource(r, "mem_mb", 1) for r in text_members)
        else:
            assert name in set_resources, f"rule {name} went to the queue without mem_mb/runtime in profiles/slurm"
            expected_mem = profile_resource(name, "mem_mb", 1)
        assert j["mem_mb"] == expected_mem, j
        submitted.add(name)
    assert len({j["comment"] for j in jobs}) == len(jobs), f"a job was retried: {jobs}"
    assert HEAVY <= submitted, jobs
    # the VAE and classifier stages: a job per fold (the tiny config's one feature set)
    for rule in ("pretrain_vae", "train_classifiers"):
        assert sum(job_name(j["comment"]) == rule for j in jobs) == N_FOLDS, (rule, jobs)
    assert sum(job_name(j["comment"]).startswith("text_") for j in jobs) == 1, "one group job per language"


RETRY_SNAKEFILE = """
# A stand-in rule named like a real one, so that profiles/slurm's set-resources
# entry for that rule applies: it holds more memory than attempt 1 grants, so the
# cluster kills it, and Snakemake's retry asks for attempt 2's larger mem_mb.
rule tokenize_descriptions:
    output:
        "done.txt",
    params:
        hold_mb={hold_mb},
    shell:
        "{python} {hold} {{params.hold_mb}} && echo {{resources.mem_mb}} > {{output}}"
"""

HOLD_PY = """import sys, time
x = b"x" * (int(sys.argv[1]) * 2**20)  # written, so resident
time.sleep(8)
"""


def test_memory_grows_with_attempt_on_a_kill(slurm_env, tmp_path):
    mem1 = profile_resource("tokenize_descriptions", "mem_mb", 1)
    mem2 = profile_resource("tokenize_descriptions", "mem_mb", 2)
    hold = int(mem1 * 1.25)  # over attempt 1's limit, well under attempt 2's
    assert hold + 400 < mem2, (mem1, mem2)
    (tmp_path / "hold.py").write_text(HOLD_PY)
    snakefile = tmp_path / "Snakefile"
    snakefile.write_text(RETRY_SNAKEFILE.format(hold_mb=hold, python=sys.executable, hold=tmp_path / "hold.py"))
    work = tmp_path / "work"
    before = {j["id"] for j in cluster_jobs(slurm_env)}
    snakemake(
        work,
        "--executor",
        "slurm",
        "--workflow-profile",
        str(PROFILE),
        *FAST_STATUS,
        env=slurm_env,
        snakefile=snakefile,
    )

    # attempt 1 killed by SLURM for memory, attempt 2 asked for more and completed
    jobs = [j for j in cluster_jobs(slurm_env) if j["id"] not in before]
    assert [(j["mem_mb"], j["state"]) for j in jobs] == [(mem1, "FAILED"), (mem2, "COMPLETED")], jobs
    # the plugin keeps a failed job's SLURM log
    (failed_log,) = (work / ".snakemake" / "slurm_logs").rglob(f"{jobs[0]['id']}.log")
    assert "Exceeded job memory limit" in failed_log.read_text()
    assert (work / "done.txt").read_text().strip() == str(mem2)
