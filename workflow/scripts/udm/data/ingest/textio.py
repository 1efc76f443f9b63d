"""Reading user text files strictly: UTF-8 with line numbers, CSV/TSV with quoting.

Every problem becomes one `InputError` naming the file and the line, so a user
can open the file at the right place.  A UTF-8 byte-order mark at the start of a
file is stripped (spreadsheet exports add it), not an error.  Lines end in LF,
CRLF or a lone CR (old Mac exports); line numbers count every kind.
"""

from __future__ import annotations

import csv
import io
import os
import re
from pathlib import Path

from udm.core.errors import InputError

BOM = b"\xef\xbb\xbf"
LINE_BREAK = re.compile(r"\r\n|\r|\n")
LINE_BREAK_BYTES = re.compile(rb"\r\n|\r|\n")


def read_text(path: str | os.PathLike) -> str:
    """The whole file as text; invalid UTF-8 is an error naming its line."""
    if Path(path).is_dir():
        raise InputError(path, "is a folder, not a file: the config key naming it must name a file")
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise InputError(path, f"cannot read file ({exc.strerror or exc})") from None
    if data.startswith(BOM):
        data = data[len(BOM) :]
    utf16 = utf16_guess(data)
    if utf16:
        raise InputError(path, f"file is not UTF-8 (looks like {utf16}); save the file as UTF-8")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        breaks = list(LINE_BREAK_BYTES.finditer(data, 0, exc.start))
        line = len(breaks) + 1
        column = exc.start - (breaks[-1].end() if breaks else 0) + 1
        bad = data[exc.start : exc.start + 4]
        raise InputError(
            path, f"invalid UTF-8 at byte {column} of the line ({bad!r}); save the file as UTF-8", line
        ) from None
    stray = text.find("\ufeff")
    if stray >= 0:  # files joined with `cat`, each with its own byte-order mark
        line = len(LINE_BREAK_BYTES.findall(data, 0, len(text[:stray].encode()))) + 1
        raise InputError(
            path,
            "a byte-order mark (U+FEFF) in the middle of the file, as where files that each began with one were "
            "joined; remove it (only the file's first bytes may hold one)",
            line,
        )
    return text


def utf16_guess(data: bytes) -> str | None:
    """ "UTF-16 LE"/"UTF-16 BE" when the bytes look like UTF-16 text, else None.

    BOM-less UTF-16 of ASCII text is valid UTF-8 (every other byte a NUL), so
    decoding alone would pass it on as words full of NULs: NULs at most of the
    odd (LE) or even (BE) positions and almost none at the others give it away."""
    if data.startswith(b"\xff\xfe"):
        return "UTF-16 LE, with a byte-order mark"
    if data.startswith(b"\xfe\xff"):
        return "UTF-16 BE, with a byte-order mark"
    sample = data[:4096]
    half = len(sample) // 2
    if half < 2 or b"\x00" not in sample:
        return None
    odd, even = sample[1::2].count(0), sample[0::2].count(0)
    if odd >= 0.3 * half and even <= 0.05 * half:
        return "UTF-16 LE"
    if even >= 0.3 * half and odd <= 0.05 * half:
        return "UTF-16 BE"
    return None


def read_lines(path: str | os.PathLike) -> list[tuple[int, str]]:
    """(line number from 1, line without its line ending) for every line."""
    lines = LINE_BREAK.split(read_text(path))
    if lines and lines[-1] == "":
        lines.pop()
    return list(enumerate(lines, start=1))


def parse_delimiter(delimiter: str | None, path: str | os.PathLike) -> str:
    """The configured delimiter, or one guessed from the extension (.tsv/.tab: tab)."""
    if delimiter is None:
        return "\t" if Path(path).suffix.lower() in (".tsv", ".tab") else ","
    if delimiter in ("\\t", "tab", "TAB"):
        return "\t"
    if len(delimiter) != 1:
        raise InputError(path, f"delimiter must be one character (or 'tab'), got {delimiter!r}")
    return delimiter


def read_table_rows(
    path: str | os.PathLike,
    required: list[str],
    delimiter: str | None = None,
) -> tuple[list[str], list[tuple[int, dict[str, str]]]]:
    """A delimited text table with a header row.

    Returns the header and, per data row, (line number where the row starts, row
    as {column: value}).  Quoted fields may hold delimiters, quotes ("") and line
    breaks.  Missing required columns, rows with the wrong number of fields and
    broken quoting are errors.
    """
    delim = parse_delimiter(delimiter, path)
    text = read_text(path)
    reader = csv.reader(io.StringIO(text, newline=""), delimiter=delim, strict=True)
    rows: list[tuple[int, dict[str, str]]] = []
    header: list[str] | None = None
    start = 1
    try:
        for fields in reader:
            line, start = start, reader.line_num + 1
            if not fields or fields == [""]:
                continue  # blank line
            if header is None:
                header = [f.strip() for f in fields]
                dupes = sorted({h for h in header if header.count(h) > 1})
                if dupes:
                    raise InputError(path, f"duplicate column names in header: {dupes}", line)
                missing = [c for c in required if c not in header]
                if missing:
                    name = "delimiter tab" if delim == "\t" else f"delimiter {delim!r}"
                    raise InputError(
                        path,
                        f"column {missing[0]!r} named in config is not in the header "
                        f"(header has {header}; read with {name})",
                        line,
                    )
                continue
            if len(fields) != len(header):
                raise InputError(path, f"row has {len(fields)} fields, the header has {len(header)}", line)
            rows.append((line, dict(zip(header, fields))))
    except csv.Error as exc:
        raise InputError(path, f"cannot parse row: {exc}", start) from None
    if header is None:
        raise InputError(path, "file is empty (no header row)")
    return header, rows
