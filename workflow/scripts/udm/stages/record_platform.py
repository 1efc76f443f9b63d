"""Rule record_platform: the run's numeric platform (udm.core.platform) and the
numeric fingerprints of its stages (udm.numerics.fingerprint) as JSON, Markdown
and an HTML page, beside the dataset's tables (committed with them)."""

from __future__ import annotations

import json

from udm.core.artifacts import write_text_atomic


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.core.platform import platform_record
    from udm.numerics.fingerprint import fingerprints
    from udm.report.platform import platform_html, platform_markdown

    record = platform_record(params["numerics"]["portable"], params["threads"], fingerprints())
    write_text_atomic(json.dumps(record, indent=2, sort_keys=True) + "\n", outputs["json"])
    write_text_atomic(platform_markdown(record), outputs["md"])
    write_text_atomic(platform_html(record), outputs["html"])
