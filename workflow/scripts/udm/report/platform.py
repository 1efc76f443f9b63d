"""The platform record (udm.core.platform) as a reader's page: Markdown beside
the tables, HTML for the report."""

from __future__ import annotations

import pandas as pd

from udm.report.tables import table_html

TITLE = "Numeric platform of this run"


def platform_rows(record: dict) -> pd.DataFrame:
    cpu, paths, num = record["cpu"], record["code_paths"], record["numerics"]
    rows = [
        ("CPU", f"{cpu['model']} ({cpu['vendor']})"),
        ("vector extensions", ", ".join(cpu["vector_extensions"]) or "unknown"),
        ("torch kernels", paths["torch_cpu_capability"]),
        ("MKL", f"{paths['mkl']['build']}; code path: {paths['mkl']['code_path']}"),
        ("oneDNN", f"{paths['onednn']['build']}; code path: {paths['onednn']['code_path']}"),
    ]
    rows += [("OpenBLAS", f"{b['library']} {b['version']}, kernels {b['kernels']}") for b in paths["openblas"]]
    numba = paths["numba"]
    rows.append(("numba target", f"{numba['target_cpu']} (features: {numba['target_features'] or 'the CPU name’s'})"))
    rows.append(("libraries", ", ".join(f"{k} {v}" for k, v in record["libraries"].items())))
    rows.append(("threads", ", ".join(f"{k}: {v}" for k, v in record["threads"].items())))
    pinned = "pinned" if num.get("pinned") else "not pinned"
    rows.append(("numerics.portable", f"{str(num['portable']).lower()} ({pinned})"))
    env = ", ".join(f"{k}={v!r}" for k, v in num["environment"].items()) or "none"
    rows.append(("numeric environment", env))
    fingerprints = record.get("fingerprints")
    if fingerprints:
        for stage, value in fingerprints["stages"].items():
            parts = ", ".join(f"{k} {v}" for k, v in fingerprints["parts"][stage].items())
            rows.append((f"fingerprint: {stage}", f"{value} ({parts})"))
    return pd.DataFrame(rows, columns=["what", "value"])


def platform_markdown(record: dict) -> str:
    rows = platform_rows(record)
    lines = [f"# {TITLE}", "", "| what | value |", "|---|---|"]
    lines += [f"| {w} | {str(v).replace('|', '/')} |" for w, v in zip(rows["what"], rows["value"])]
    return "\n".join(lines) + "\n"


def platform_html(record: dict) -> str:
    return table_html(platform_rows(record), TITLE)
