"""``cradle bench`` runs and prints every section (tiny sizes; no timing assertions)."""
from __future__ import annotations

import subprocess
import sys

from stokes_cradle.runners.bench import sections as bench


def test_bench_smoke_prints_every_section():
    lines = []
    assert bench.main(smoke=True, out=lines.append) == 0
    text = "\n".join(lines)
    for s in bench.SECTIONS:
        assert f"== {bench.TITLES[s]} ==" in text, f"section {s} header missing"
        assert f"(section {s}:" in text
    assert "bench done" in text
    # every section printed a table (a header rule) and no section crashed as a whole
    assert text.count("  --") >= len(bench.SECTIONS)
    assert not [ln for ln in lines if ln.startswith("  section ") and ": ERROR" in ln], "a section crashed"


def test_bench_failed_row_is_reported_and_bench_goes_on(monkeypatch):
    """A measurement that raises prints an error line for its row; later sections still run;
    the bench then exits 1 so a broken measurement cannot pass unnoticed."""
    import stokes_cradle.runners.theory.oblique_thresholds as to

    def boom(*a, **k):
        raise RuntimeError("injected failure")

    monkeypatch.setattr(to, "benchmark_collisions", boom)
    lines = []
    assert bench.main(smoke=True, sections="bc", out=lines.append) == 1
    text = "\n".join(lines)
    assert "ERROR" in text and "injected failure" in text and "measurement(s) failed" in text
    assert f"== {bench.TITLES['c']} ==" in text and "us/step" in text


def test_cli_bench_help():
    out = subprocess.run([sys.executable, "-m", "stokes_cradle.runners.cli", "bench", "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "--quick" in out.stdout
