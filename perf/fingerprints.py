"""Print the numeric fingerprints of this machine (udm.numerics.fingerprint): a
digest of small fixed computations of each numeric stage, with its parts, and
the seconds each took.  For a bug report, or to see which stage another machine
computes differently:

    python perf/fingerprints.py                    # the table, under numerics.portable's pins
    python perf/fingerprints.py --json             # the same as JSON
    python perf/fingerprints.py --compare results/synthetic/tables/platform.json
    python perf/fingerprints.py --unpinned         # each library's own code path

`--compare` names every stage and part whose digest differs from a platform
record's (the committed tables' record, or another machine's) and exits 1 if
any does.  The pins are set before any numeric library loads (the script runs
itself again in a child process with them), as the workflow sets them.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

SCRIPTS = Path(__file__).resolve().parents[1] / "workflow" / "scripts"
sys.path.insert(0, str(SCRIPTS))

from udm.core.platform import cpu_info, portable_env  # noqa: E402

CHILD = "UDM_FINGERPRINT_CHILD"


def differences(mine: dict, theirs: dict) -> list[str]:
    """One line per stage whose digest differs, naming its differing parts."""
    lines = []
    for stage, value in mine["stages"].items():
        other = theirs.get("stages", {}).get(stage)
        if other == value:
            continue
        parts = mine["parts"][stage]
        their_parts = theirs.get("parts", {}).get(stage, {})
        differing = [p for p in parts if their_parts.get(p) != parts[p]]
        lines.append(f"{stage}: {other} -> {value} (parts: {', '.join(differing) or 'unknown'})")
    return lines


def table(prints: dict) -> str:
    cpu = cpu_info()
    lines = [
        f"# numeric fingerprints, {cpu['model']} ({', '.join(cpu['vector_extensions'])})",
        f"{'stage':<11} {'digest':<13} {'seconds':>7}  parts",
    ]
    for stage, value in prints["stages"].items():
        parts = " ".join(f"{k}={v}" for k, v in prints["parts"][stage].items())
        lines.append(f"{stage:<11} {value:<13} {prints['seconds'][stage]:>7.2f}  {parts}")
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument("--compare", type=Path, help="a platform record (platform.json) to compare against")
    parser.add_argument("--unpinned", action="store_true", help="leave every library on its own code path")
    args = parser.parse_args(argv)
    if CHILD not in os.environ:  # the libraries read the pins when they load: set them first
        env = {**os.environ, CHILD: "1", "PYTHONHASHSEED": "0"}
        if not args.unpinned:
            env.update(portable_env(cpu_info()))
        return subprocess.run([sys.executable, __file__, *argv], env=env, check=False).returncode

    from udm.numerics.fingerprint import fingerprints

    prints = fingerprints()
    print(json.dumps(prints, indent=2) if args.json else table(prints))
    if args.compare:
        record = json.loads(args.compare.read_text(encoding="utf-8"))
        theirs = record.get("fingerprints")
        if not theirs:
            print(f"{args.compare}: no fingerprints in this record (made before they existed)")
            return 1
        lines = differences(prints, theirs)
        print(f"against {args.compare} ({record.get('cpu', {}).get('model', 'unknown CPU')}):")
        print("\n".join(lines) if lines else "every stage's fingerprint is equal")
        return 1 if lines else 0
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
