"""The numeric fingerprints (udm.numerics.fingerprint, perf/fingerprints.py):
every stage's digest is there, the same on a rerun, and a differing part is named."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "workflow" / "scripts"))

import pytest  # noqa: E402

from udm.numerics.fingerprint import STAGES, differing_stages, digest  # noqa: E402

spec = importlib.util.spec_from_file_location("fingerprints_cli", ROOT / "perf" / "fingerprints.py")
cli = importlib.util.module_from_spec(spec)
spec.loader.exec_module(cli)


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(ROOT / "perf" / "fingerprints.py"), *args], capture_output=True, text=True, check=False
    )


@pytest.fixture(scope="module")
def printed() -> dict:
    done = run_cli("--json")
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_the_command_prints_every_stage(printed):
    assert tuple(printed["stages"]) == STAGES
    assert all(printed["parts"][s] for s in STAGES)
    assert {"matmul_k1280", "train_1280"} <= set(printed["parts"]["vae"])


@pytest.mark.slow
def test_the_command_agrees_with_itself_and_names_a_differing_part(printed, tmp_path):
    prints = json.loads(json.dumps(printed))
    # a record holding these fingerprints compares equal; one with a changed part is named
    record = tmp_path / "platform.json"
    record.write_text(json.dumps({"cpu": {"model": "here"}, "fingerprints": prints}))
    again = run_cli("--compare", str(record))
    assert again.returncode == 0 and "every stage's fingerprint is equal" in again.stdout, again.stdout + again.stderr
    prints["stages"]["cnn"] = "0" * 12
    prints["parts"]["cnn"]["network"] = "0" * 12
    record.write_text(json.dumps({"cpu": {"model": "there"}, "fingerprints": prints}))
    differs = run_cli("--compare", str(record))
    assert differs.returncode == 1 and "cnn: 000000000000 ->" in differs.stdout and "(parts: network)" in differs.stdout


def test_differing_stages_and_digest():
    a = {"stages": {"cnn": "x", "vae": "y"}}
    assert differing_stages(a, {"stages": {"cnn": "x", "vae": "z"}}) == {"vae"}
    assert differing_stages(a, None) is None and differing_stages({}, a) is None
    import numpy as np

    assert digest(np.zeros(3)) != digest(np.zeros(4)) and digest(np.zeros(3)) == digest(np.zeros(3))


def test_differences_names_the_parts():
    mine = {"stages": {"solver": "a"}, "parts": {"solver": {"dual": "1", "primal": "2"}}}
    theirs = {"stages": {"solver": "b"}, "parts": {"solver": {"dual": "1", "primal": "3"}}}
    assert cli.differences(mine, theirs) == ["solver: b -> a (parts: primal)"]
