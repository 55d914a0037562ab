"""What a study script keeps from the tables it wrote before (results/fixed/), for a checkout
that lacks some of the runs: the runs are git-ignored and a fresh clone has none of them, while
the tables they gave are committed. A script computes what its runs on this checkout give and
takes, for every key the runs do not cover, the row it wrote before, so that adding a placement
on a fresh checkout does not drop the placements run earlier.

* ``merge(new, old, keys)``: new's rows, and old's rows whose keys are not in new;
* ``md_table(path, heading, nth=0)``: the nth Markdown table under the line of a results .md
  that starts with ``heading`` (analyse.markdown's format), before the next heading, as a polars
  frame (numbers as Float64, ``true``/``false`` as Boolean, the rest as text); an empty frame if
  the file, the heading or the table is not there.
"""

from __future__ import annotations

from pathlib import Path

import polars as pl


def merge(new: pl.DataFrame, old: pl.DataFrame | None, keys: list[str]) -> pl.DataFrame:
    if old is None or old.is_empty():
        return new
    if new.is_empty():
        return old
    cast = {k: new.schema[k] for k in keys}
    old = old.with_columns(*[pl.col(k).cast(t) for k, t in cast.items()])
    rest = old.join(new.select(keys).unique(), on=keys, how="anti")
    return pl.concat([new, rest.select([c for c in new.columns if c in rest.columns])],
                     how="diagonal_relaxed")


def _value(s: str) -> object:
    s = s.strip()
    if s == "null":
        return None
    if s in ("true", "false"):
        return s == "true"
    try:
        return float(s)
    except ValueError:
        return s


def md_table(path: Path, heading: str, nth: int = 0) -> pl.DataFrame:
    if not path.is_file():
        return pl.DataFrame()
    if path.stat().st_size == 0:  # `script.py > that.md` empties it before the script reads it
        raise SystemExit(f"{path} is empty: write the new tables elsewhere and move them, "
                         f"e.g. > /tmp/new.md && mv /tmp/new.md {path}")
    lines = path.read_text().splitlines()
    start = next((i for i, ln in enumerate(lines) if ln.startswith(heading)), None)
    if start is None:
        return pl.DataFrame()
    tables: list[list[list[str]]] = []
    prev = False
    for ln in lines[start + 1:]:
        if ln.startswith("#"):
            break
        row = ln.startswith("|")
        if row:
            if not prev:
                tables.append([])
            elif ln.startswith("|-") and len(tables[-1]) > 2:
                tables.append([tables[-1].pop()])  # two tables printed with no line between
            tables[-1].append([c.strip() for c in ln.strip().strip("|").split("|")])
        prev = row
    if len(tables) <= nth or len(tables[nth]) < 3:
        return pl.DataFrame()
    rows = tables[nth]
    head, body = rows[0], rows[2:]  # rows[1]: the |---| rule
    cols = {h: [_value(r[i]) for r in body] for i, h in enumerate(head)}
    return pl.DataFrame({h: pl.Series(h, v, strict=False) for h, v in cols.items()})
