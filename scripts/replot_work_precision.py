"""Redraw the work-precision diagrams of docs/benchmarks.md (docs/images/work-precision/*.png)
from the report's own tables (work_precision.csv, work_precision_orders.csv,
references.json) without running the benchmark again: a change of the figures' style
only.  The numbers are those of the last ``cradle bench --work-precision`` run.

    .venv/bin/python scripts/replot_work_precision.py [FOLDER]
"""
from __future__ import annotations

import sys
from pathlib import Path

from stokes_cradle.runners.bench.wp_report import replot

FOLDER = Path(__file__).resolve().parent.parent / "docs" / "images" / "work-precision"

if __name__ == "__main__":
    for path in replot(Path(sys.argv[1]) if len(sys.argv) > 1 else FOLDER):
        print(path)
