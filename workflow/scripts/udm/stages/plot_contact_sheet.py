"""Rule plot_contact_sheet: one view per instance, RGB and depth side by side."""

from __future__ import annotations

from udm.core.artifacts import read_table


def main(*, inputs, outputs, params, wildcards, threads=1) -> None:
    from udm.report.contact_sheet import write_contact_sheet

    write_contact_sheet(
        read_table(inputs["images"], "images"), read_table(inputs["instances"], "instances"), outputs["sheet"]
    )
