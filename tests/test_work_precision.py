"""``cradle bench --work-precision --quick`` (the CI smoke test of issue 14), in-process: it
runs every quick case on every engine, writes its tables and diagrams, and its numbers hold
the physics they claim.  No timing is asserted (the machine is shared: costs are measured,
never tested)."""
from __future__ import annotations

import io
import json
import math
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest

from stokes_cradle.runners.bench import work_precision as wp
from stokes_cradle.runners.bench.wp_cases import CASES, RIG_LADDERS
from stokes_cradle.runners.cli import main as cli_main

#: LAMMPS pair granular hertz, chrome, 0.6 m/s, touching targets, dt 1e-9 s (issue 9),
#: printed to 7 digits (so agreement is to about 1e-7 m/s)
LAMMPS_HERTZ = {"sphere_1": -0.0425714, "sphere_2": 0.0458418, "sphere_3": 0.5967296}


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("wp")
    lines: list[str] = []
    df = wp.run(quick=True, out=out, say=lines.append)
    return df, out, lines


def _line(df, case, engine, ladder):
    g = df[(df["case"] == case) & (df["engine"] == engine) & (df["ladder"] == ladder) & (df["status"] == "ok")]
    return g.sort_values("step", ascending=False)


def test_quick_runs_every_quick_case_on_every_engine_and_writes_its_files(quick):
    df, out, lines = quick
    cases = [c.name for c in CASES if c.quick]
    assert set(df["case"]) == set(cases)
    for case in cases:
        assert set(df.loc[df["case"] == case, "engine"]) == set(wp.ENGINES), case
        assert (out / f"{case}.png").stat().st_size > 10_000
    table = (out / "work_precision.csv").read_text().splitlines()
    assert len(table) == len(df) + 1 and "err_velocity" in table[0] and "cpu_s" in table[0]
    assert (out / "work_precision_orders.csv").exists() and (out / "defaults.png").exists()
    assert (df["status"] != "error").all(), df.loc[df["status"] == "error", "note"].tolist()
    # the default setting is marked on every line that has one (exactly one point)
    for (case, engine, kernel, ladder), g in df.groupby(["case", "engine", "kernel", "ladder"]):
        if ladder in RIG_LADDERS or ladder in ("native_dt", "ode_rtol", "chain_rtol", "ivp_rtol", "batch_eta"):
            assert g["is_default"].sum() == 1, (case, engine, ladder)
    # the estimate-vs-error diagram exists exactly when runs carry an accuracy record
    assert (out / "accuracy.png").exists() == wp.verify_supported()
    assert any("p = " in ln or "order v/e" in ln for ln in lines)


def test_dry_cradle_reference_is_lammps_and_the_rig_converges_at_second_order(quick):
    """The Hertz cradle's reference (the theory's three-body chain at rtol 1e-13) against
    LAMMPS (issue 9, printed to 7 digits: 1e-7 m/s is 1.7e-7 v_imp); the rig's dry contacts
    are velocity Verlet on the engines' staggered grid (docs/architecture.md, numerical
    design points), so its velocity error falls as contact_steps**-2: the observed order of
    the uniform ladder within 0.3 of 2 (measured 1.97 on both engines)."""
    df, _, _ = quick
    ref = df.attrs["references"]["dry-hertz"]["engines"]
    assert max(abs(ref["velocities"][k][0] - v) for k, v in LAMMPS_HERTZ.items()) / 0.6 < 3e-7
    for engine in ("mujoco", "pybullet"):
        g = _line(df, "dry-hertz", engine, "uniform")
        assert g["outcome_ok"].all()
        assert abs(g["order_velocity"].iloc[0] - 2.0) < 0.3 and abs(g["order_e"].iloc[0] - 2.0) < 0.3
        assert g["err_velocity"].iloc[-1] < g["err_velocity"].iloc[0] / 100  # h 2 -> 1/16: 32**2 ~ 1000x
    th = _line(df, "dry-hertz", "theory", "chain_rtol")
    assert th.loc[th["is_default"], "err_velocity"].iloc[0] < 1e-8  # rtol 1e-10 against 1e-13


def test_wet_pair_near_critical_converges_to_the_closed_form(quick):
    """The free wet pair at 1.01 St* against the closed form (docs/physics.md section 4;
    strings off, so the rig carries exactly the closed form's physics): the rig's e_w
    converges (first order: the event band and the landing on the rebound gap scale with
    h; measured order 0.9), to below 1e-5 at h = 1/16 (measured 2.6e-6; 3.8e-5 at the
    default), with the outcome word right at every point; the theory's ODE at its default rtol 1e-10 is within
    1e-7 of the closed form (its e_w is steep here: de_w/dSt ~ 3)."""
    df, _, _ = quick
    g = _line(df, "wet-pair-1.01St", "mujoco", "uniform")
    assert g["outcome_ok"].all() and (g["ref_outcome"] == "bounce").all()
    assert g["order_e"].iloc[0] > 0.6
    assert g["err_e"].iloc[-1] < 1e-5 and g["err_e"].iloc[-1] < g["err_e"].iloc[0] / 4
    ode = _line(df, "wet-pair-1.01St", "theory", "ode_rtol")
    assert ode.loc[ode["is_default"], "err_e"].iloc[0] < 1e-7


def test_turning_pair_converges_to_the_theory(quick):
    """The free SRS bead pair (fig6.3, St_n 0.1, 30 deg) turns 669 deg: the rig's theta_R
    converges to the tight theory (solve_ivp rtol 1e-12) at order >= 1.5 (the rotating
    frame step is second order, issue 9 item 2; measured 2.4) and is within 0.05 deg of it
    at the default (issue 9: within 1 % of theta_R, 6.7 deg; measured 0.011 deg)."""
    df, _, _ = quick
    g = _line(df, "srs-free-30", "mujoco", "uniform")
    assert g["outcome_ok"].all()
    assert g["order_theta_R"].iloc[0] > 1.5
    assert g.loc[g["is_default"], "err_theta_R"].iloc[0] < 0.05
    assert g["err_theta_R"].iloc[-1] < 1e-3


def test_cli_work_precision_json(tmp_path):
    """One JSON object on stdout (stokes-cradle/bench/1), the table in its one section."""
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = cli_main(["bench", "--work-precision", "--quick", "--scene", "dry-hertz", "--engine", "theory",
                         "--out", str(tmp_path), "--json"])
    assert code == 0
    record = json.loads(out.getvalue())
    assert record["schema"] == "stokes-cradle/bench/1" and record["status"] == "ok"
    table = record["sections"][0]["tables"][0]
    assert "err_velocity" in table["headers"] and len(table["rows"]) >= 3
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads((Path(__file__).parents[1] / "docs" / "cradle.schema.json").read_text())
    jsonschema.validate(record, {**schema, "$ref": "#/$defs/bench"})
    assert (tmp_path / "work_precision.csv").exists() and "work-precision done" in err.getvalue()


@pytest.mark.parametrize("argv, words", [
    (["bench", "--work-precision", "--scene", "nowhere"], "--scene='nowhere' is not allowed"),
    (["bench", "--work-precision", "--engine", "ode45"], "--engine='ode45' is not allowed"),
    (["bench", "--scene", "wet-pair"], "belong to --work-precision"),
])
def test_bad_options_are_one_line_errors(argv, words, capsys):
    assert cli_main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0]


def test_orders_are_slopes_of_log_error_against_log_step():
    """observed_orders on a made-up line error = 3 h**2 (with a wrong-outcome point and a
    point below the floor left out of the fit) returns 2."""
    import pandas as pd

    hs = [1.0, 0.5, 0.25, 0.125, 0.0625]
    rows = [{"case": "c", "engine": "mujoco", "kernel": "python", "ladder": "uniform", "status": "ok", "step": h,
             "outcome_ok": True, "err_velocity": 3 * h * h, "err_e": math.nan, "err_theta_R": None,
             "ref_unc_velocity": 1e-6} for h in hs]
    rows.append(dict(rows[0], step=2.0, err_velocity=5.0, outcome_ok=False))
    rows.append(dict(rows[0], step=0.03, err_velocity=2e-6))  # below 3x the reference uncertainty
    o = wp.observed_orders(pd.DataFrame(rows))
    v = o[o["kind"] == "velocity"].iloc[0]
    assert v["order"] == pytest.approx(2.0) and v["points"] == len(hs)


def test_the_committed_diagrams_redraw_from_their_tables(tmp_path):
    """scripts/replot_work_precision.py's replot: the committed report's tables (one case
    of them, to keep it quick) draw its diagrams again without running anything, at
    200 dpi, with the ladders' labels recovered for a table written without them; the
    axis labels are mathtext symbols with units."""
    import pandas as pd
    from PIL import Image

    from stokes_cradle.runners.bench import wp_plots
    from stokes_cradle.runners.bench.wp_report import replot

    src = Path(__file__).resolve().parent.parent / "docs" / "images" / "work-precision"
    table = pd.read_csv(src / "work_precision.csv")
    one = table[table["case"] == "dry-hertz"].drop(columns=["ladder_label"], errors="ignore")
    assert len(one) > 5
    one.to_csv(tmp_path / "work_precision.csv", index=False)
    orders = pd.read_csv(src / "work_precision_orders.csv")
    orders[orders["case"] == "dry-hertz"].to_csv(tmp_path / "work_precision_orders.csv", index=False)
    (tmp_path / "references.json").write_text((src / "references.json").read_text())
    paths = replot(tmp_path)
    assert tmp_path / "dry-hertz.png" in paths
    for path in paths:
        with Image.open(path) as im:
            assert round(im.info["dpi"][0]) == 200, path
    assert all("$" in label for label in wp_plots.KIND_LABELS.values())
