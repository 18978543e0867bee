"""The command line's CSV writer (runners/sweep/csv_rows.py) against pandas' own: the same
bytes as ``to_frame(rows).to_csv(index=False)`` (the independent reference: pandas), on
made-up columns of every kind pandas treats apart and on real sweeps' rows."""
import subprocess
import sys

import numpy as np
import pytest

from stokes_cradle.runners.api import sweep_plan
from stokes_cradle.runners.sweep.csv_rows import outcome_counts, write_csv
from stokes_cradle.runners.sweep.run import run_sweep
from stokes_cradle.runners.sweep.table import to_frame


def _pandas_bytes(rows, inputs, engines, tmp_path):
    ref = tmp_path / "pandas.csv"
    to_frame(rows, inputs, engines).to_csv(ref, index=False)
    return ref.read_bytes()


def test_every_column_kind_written_as_pandas_writes_it(tmp_path):
    rows = [
        {"point": 1, "engine": "mujoco", "ints": 3, "int_gap": 1, "mixed": 1, "floats": 0.1, "bools": True,
         "bool_gap": True, "text": 'a,"b"\nc', "none": None, "nan": float("nan"), "np_int_gap": np.int64(7),
         "np_float": np.float64(1e-5), "big": 2 ** 60 + 0.0, "inf": float("inf"), "words": "FS"},
        {"point": 0, "engine": "theory", "ints": -2, "int_gap": None, "mixed": 2.5, "floats": 1 / 3, "bools": False,
         "bool_gap": None, "text": "plain", "none": None, "nan": 4.0, "np_int_gap": None,
         "np_float": np.float64(3.0), "big": 1e300, "inf": -float("inf"), "late": "only here", "words": True},
        {"point": 0, "engine": "mujoco", "ints": 0, "int_gap": 5, "mixed": 3, "floats": -0.0, "bools": True,
         "bool_gap": False, "text": "", "none": None, "nan": float("nan"), "np_int_gap": np.int64(-1),
         "np_float": np.float64(2.5e-300), "big": 5e-324, "inf": 1.0, "words": 2},
    ]
    inputs, engines = ("ints",), ("theory", "mujoco")
    out = tmp_path / "ours.csv"
    write_csv(rows, out, inputs, engines)
    assert out.read_bytes() == _pandas_bytes(rows, inputs, engines, tmp_path)
    assert not (tmp_path / "ours.csv.part").exists()


@pytest.mark.parametrize("scene, vary, engine, preset, verify", [
    ("wet-pair", {"St": "0.5:30:7", "x0": [100e-6, 800e-6]}, "theory", "fig6.2", True),
    ("stokes-cradle", {"v_imp": [0.4, 1.3], "mu": [5.0, 30.0]}, "mujoco", "hmu_cs_tk", True),
    ("stokes-cradle", {"v_imp": [0.4, 1.3]}, "theory,mujoco", "hmu_cs_tk", False),
])
def test_a_real_sweeps_csv_is_pandas_bytes(tmp_path, scene, vary, engine, preset, verify):
    grid, settings, options = sweep_plan(scene, vary, engine, preset, verify=verify)
    out = tmp_path / "sweep.csv"
    rows, report = run_sweep(grid, out, workers=1, settings=settings, run_options=options, progress=False,
                             frame=False)
    inputs = grid.names + tuple(k for k in grid.fixed if k not in grid.names)
    assert len(rows) == grid.n_rows == report.rows_computed
    assert out.read_bytes() == _pandas_bytes(rows, inputs, grid.engines, tmp_path)
    df = to_frame(rows, inputs, grid.engines)
    assert outcome_counts(rows) == {str(k): int(v) for k, v in df["outcome"].value_counts().items()}
    assert report.status == {str(k): int(v) for k, v in df["status"].value_counts().items()}


def test_the_command_line_sweep_imports_no_pandas(tmp_path):
    # the point of the writer: a CSV sweep from the command line never pays pandas' import
    code = ("import sys; from stokes_cradle.runners.cli import main; "
            f"rc = main(['sweep', 'wet-pair', '--vary', 'St=0.5:30:5', '--out', r'{tmp_path / 's.csv'}', '--quiet']); "
            "print('pandas' in sys.modules, rc)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.stdout.split()[-2:] == ["False", "0"], done.stdout + done.stderr
