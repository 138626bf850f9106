"""The extremes grid under several solver settings, side by side.

    python -m energymin.verify.extremes --markdown default.md
    python -m energymin.verify.extremes --set solver.method=newton --markdown newton.md
    python -m energymin.verify.extremes --set solver.precondition=hessian --markdown hessian.md
    python benchmarks/extremes_settings.py default=default.md newton=newton.md hessian=hessian.md [--markdown FILE.md]

Reads the reports that ``python -m energymin.verify.extremes --markdown``
writes (one per setting, the first the baseline) and prints:

* the count per status and setting, and the summed time and iterations;
* the rows whose status differs from the baseline's, with each reason;
* rows that converge under two settings with pole heights more than
  :data:`POLE_RTOL` apart (another minimum, not the same one);
* the whole grid, status / iterations / time per setting on one line.
"""

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from measurement import finish, markdown_table  # noqa: E402

#: Relative difference of the pole heights of two converged rows beyond which they are reported.
POLE_RTOL = 1e-4


def read_report(path):
    """The rows of one extremes report: case name -> dict of the table's cells (str)."""
    rows, head = {}, None
    for line in Path(path).read_text().splitlines():
        if not line.startswith("| "):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if head is None:
            head = cells
            continue
        rows[cells[0]] = dict(zip(head, cells))
    if head is None:
        raise ValueError(f"{path}: no extremes table in it")
    return rows


def _cell(row):
    return f"{row['status']} / {row['iterations']} / {row['time (s)']}" if row else "-"


def compare(reports):
    """Markdown: summary, differing rows, differing minima and the whole grid.

    Parameters
    ----------
    reports : list of (label, rows)
        ``rows`` from :func:`read_report`; the first is the baseline.
    """
    labels = [label for label, _ in reports]
    names = list(reports[0][1])
    for _, rows in reports[1:]:
        names += [n for n in rows if n not in names]
    statuses = sorted({r["status"] for _, rows in reports for r in rows.values()})
    summary = []
    for label, rows in reports:
        counts = [sum(r["status"] == s for r in rows.values()) for s in statuses]
        time_s = sum(float(r["time (s)"]) for r in rows.values())
        iters = sum(int(r["iterations"]) for r in rows.values() if r["iterations"].isdigit())
        summary.append([label, *map(str, counts), f"{time_s:.0f}", str(iters)])
    out = ["Summary (cases per status; summed time and iterations over the grid):", "",
           markdown_table(["setting", *statuses, "time (s)", "iterations"], summary)]

    base = reports[0][1]
    differ = []
    for n in names:
        cells = [reports[i][1].get(n) for i in range(len(reports))]
        if len({c["status"] if c else None for c in cells}) > 1:
            differ.append([n, *(_cell(c) for c in cells),
                           "; ".join(f"{labels[i]}: {c['reason']}" for i, c in enumerate(cells) if c and c["reason"])])
    out += [f"Rows whose status differs ({len(differ)}; status / iterations / time s):", "",
            markdown_table(["case", *labels, "reasons"], differ) if differ else "none\n"]

    minima = []
    for n in names:
        b = base.get(n)
        if not b or b["status"] != "converged":
            continue
        for label, rows in reports[1:]:
            r = rows.get(n)
            if r and r["status"] == "converged":
                hb, hr = float(b["pole height (nm)"]), float(r["pole height (nm)"])
                if abs(hr - hb) > POLE_RTOL * max(abs(hb), 1e-12):
                    minima.append([n, label, b["pole height (nm)"], r["pole height (nm)"]])
    out += [f"Rows converged under both with pole heights more than {POLE_RTOL:g} apart ({len(minima)}):", "",
            markdown_table(["case", "setting", f"{labels[0]} pole (nm)", "its pole (nm)"], minima)
            if minima else "none\n"]

    grid = [[n, base[n]["nodes"] if n in base else "", *(_cell(rows.get(n)) for _, rows in reports)] for n in names]
    out += ["The whole grid (status / iterations / time s):", "", markdown_table(["case", "nodes", *labels], grid)]
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("reports", nargs="+", metavar="LABEL=FILE.md",
                    help="an extremes report and its label; the first is the baseline")
    ap.add_argument("--markdown", help="write the comparison here (default: stdout only)")
    args = ap.parse_args(argv)
    reports = []
    for item in args.reports:
        label, sep, path = item.partition("=")
        if not sep:
            ap.error(f"LABEL=FILE.md (got {item!r})")
        reports.append((label, read_report(path)))
    return finish(compare(reports), args.markdown)


if __name__ == "__main__":
    sys.exit(main())
