"""A reader of OpenSim storage (.sto) and motion (.mot) files, written to OpenSim's format description
("Storage (.sto) Files", "Motion (.mot) Files"): a header of a name line and key=value lines (version, nRows,
nColumns - the time column included -, inDegrees) closed by `endheader`; then one row of tab-separated column
labels, the first `time`; then nRows rows of nColumns tab-separated numbers.

It also applies the checks of OpenSim 4's own parser (OpenSim/Common/DelimFileAdapter.h, `extendRead`, and the
TimeSeriesTable it fills): the header ends at a line that is `endheader` up to spaces and tabs; a header line that
looks like a row of numbers means a missing `endheader`; a `DataType` key, when present, must be `double`; the
labels are the next non-empty line; every row has as many numbers as there are labels; time increases strictly."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass


@dataclass
class Storage:
    name: str
    header: dict[str, str]
    labels: list[str]
    rows: list[list[float]]

    def column(self, label: str) -> list[float]:
        k = self.labels.index(label)
        return [row[k] for row in self.rows]


def read_storage(text: str) -> Storage:
    lines = text.splitlines()
    end_re = re.compile(r"[ \t]*endheader[ \t]*")
    data_re = re.compile(r"[0-9][0-9.\t -]+")  # DelimFileAdapter's "data line" pattern
    end = next((i for i, ln in enumerate(lines) if end_re.fullmatch(ln)), None)
    assert end is not None, "no endheader line"
    head = lines[:end]
    for line in head:
        assert not data_re.fullmatch(line), f"header line {line!r} looks like data: missing end of header block"
    assert head and "=" not in head[0], "the first header line is the name"
    header: dict[str, str] = {}
    for line in head[1:]:
        assert "=" in line, f"header line {line!r} is not key=value"
        key, value = line.split("=", 1)
        header[key.strip()] = value.strip()
    for key in ("version", "nRows", "nColumns", "inDegrees"):
        assert key in header, f"header lacks {key}"
    assert header["version"] == "1"
    assert header.get("DataType", "double") == "double", header["DataType"]
    assert header["inDegrees"] in ("yes", "no")
    labels = lines[end + 1].split("\t")
    assert labels[0] == "time", f"the first label must be time, got {labels[0]!r}"
    assert len(set(labels)) == len(labels), "duplicate column labels"
    assert all(lb and not any(c.isspace() for c in lb) for lb in labels)
    data = [ln for ln in lines[end + 2 :] if ln.strip()]
    rows = []
    for ln in data:
        cells = ln.split("\t")
        assert len(cells) == len(labels), f"row has {len(cells)} cells, {len(labels)} labels"
        row = [float(c) for c in cells]
        assert all(math.isfinite(v) for v in row)
        rows.append(row)
    assert int(header["nRows"]) == len(rows), (header["nRows"], len(rows))
    assert int(header["nColumns"]) == len(labels), (header["nColumns"], len(labels))
    times = [r[0] for r in rows]
    assert all(b > a for a, b in zip(times, times[1:], strict=False)), "time must increase strictly"
    return Storage(head[0], header, labels, rows)
