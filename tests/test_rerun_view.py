"""The Rerun view opens on the collision (runners/record/view.py): the blueprint stored in
a real run's file is read back and checked against the run's own events; orientation
integration against its closed form; every logged state has its own time stamp."""
from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
import rerun.blueprint.components as rrbc

import stokes_cradle as sc
from stokes_cradle.runners.record.inspect import _flat, final_blueprint
from stokes_cradle.runners.record.view import integrate_orientation, rotate


def _blueprint(path, final=True):
    """{component: value} of the file's final blueprint store (views, time panel; sent at
    the end), or of the one sent at the start."""
    reader = rr.chunk.RrdReader(path)
    out: dict[str, list] = {}
    chosen = final_blueprint(reader)
    for store in chosen if final else [b for b in reader.blueprints() if b not in chosen]:
        for chunk in reader.stream(store=store):
            batch = chunk.to_record_batch()
            for name in batch.schema.names:
                if ":" in name:
                    out.setdefault(name, []).append(batch.column(name).to_pylist()[0])
    return reader, out


def test_a_release_run_opens_on_its_collision(tmp_path):
    """Newton's cradle on MuJoCo: a 0.5 s swing, then a 0.14 ms dry collision.  Every
    time-series view's x range and the time selection are the collision window (first
    touch to the outcome, 15 % margin), the loop plays it in 10 s, the contact camera looks
    at the chain's middle at first touch from 9 radii (6.5 for a pair); the app id names the scene; the parameters and the
    result are recording properties."""
    path = tmp_path / "nc.rrd"
    r = sc.run("newtons-cradle", engine="mujoco", log=path)
    t0 = next(e["t"] for e in r.events if e["event"] == "contact")
    t1 = r.sim_time  # the outcome is logged when the run settles, at its last state
    margin = 0.15 * (t1 - t0)
    reader, bp = _blueprint(path)
    assert reader.recordings()[0].application_id == "stokes-cradle-newtons-cradle"
    # the viewer applies a blueprint to the recordings of its application id only: the
    # file's blueprint store must carry the recording's id, and ask to be active and default
    assert [b.application_id for b in reader.blueprints()] == ["stokes-cradle-newtons-cradle"] * 2
    # two layouts: one before any data (a viewer still loading the file, or watching it
    # live, shows our views, not its own heuristic ones), the final one at the end
    _, early = _blueprint(path, final=False)
    assert early["TimePanelBlueprint:timeline"][0][0] == "sim_time" and "TimeAxis:view_range" not in early
    early_views = {v[0] for v in early["ViewBlueprint:display_name"]}
    assert {"events", "gap, log10(h / 1 µm)", "sphere velocity v_x (m/s)"} <= early_views, early_views
    # and Rerun's own reader of the file sees the activation the viewer acts on
    printed = subprocess.run([str(Path(sys.executable).with_name("rerun")), "rrd", "print", "-vv", str(path)],
                             capture_output=True, text=True, timeout=60).stdout
    activations = re.findall(r'BlueprintActivationCommand\(StoreId\(Blueprint, "stokes-cradle-newtons-cradle", '
                             r'"[^"]+"\), make_active: true, make_default: true\)', printed)
    assert len(activations) == 2, printed[-2000:]
    # the first layout comes before the data (the first step's series)
    assert printed.index("BlueprintActivationCommand") < printed.index("/spheres/sphere_1/v_x")
    assert bp["TimePanelBlueprint:play_state"][0][0] == rrbc.PlayState.Paused.value  # the cursor stays at first contact
    # on the since_contact timeline (time from the first touch, where the cursor opens):
    # the window from the contact (the timeline starts there) to the outcome + 15 %
    window = [0, round((min(t1 + margin, r.sim_time) - t0) * 1e9)]
    ranges = bp["TimeAxis:view_range"]
    near = lambda a, b: abs(a - b) <= 2  # noqa: E731  (ns; the two sides round seconds to ns)
    assert len(ranges) >= 3 and all(near(v[0]["start"], window[0]) and near(v[0]["end"], window[1]) for v in ranges)
    sel = bp["TimePanelBlueprint:time_selection"][0][0]
    assert near(sel["min"], window[0]) and near(sel["max"], window[1]) and (t1 - t0) < 1e-3 < r.sim_time / 100
    assert bp["TimePanelBlueprint:playback_speed"][0][0] == pytest.approx((window[1] - window[0]) * 1e-9 / 10.0, rel=1e-5)
    assert bp["TimePanelBlueprint:timeline"][0][0] == "since_contact"
    target = np.array(bp["EyeControls3D:look_target"][0][0])
    eye = np.array(bp["EyeControls3D:position"][0][0])
    R = r.params["radius"]
    assert np.linalg.norm(eye - target) == pytest.approx(6.5 * 1.4 * R)  # 6.5 R, x1.4 to hold three spheres
    assert abs(target[2]) < 0.01 * R  # the contact is at the bottom of the swing (z = 0)
    names = {str(c.entity_path) for c in reader.stream(store=reader.recordings()[0])}
    assert {"/__properties/params", "/__properties/result", "/__properties/run"} <= names
    assert {"/rig/marks/sphere_1", "/rig/marks/sphere_1/rings", "/rig/marks/sphere_3/tick"} <= names


def test_theory_cradle_log_has_distinct_time_stamps(tmp_path):
    """The theory's Stokes's cradle lays its binary collisions end to end and logs each
    rebound as the states before and after its impulse: two states at one time.  On the
    viewer's sim_time timeline every state has its own stamp now (strictly increasing ns),
    each within tens of ns of its exact float64 time (run/t)."""
    path = tmp_path / "st.rrd"
    sc.run("stokes-cradle", preset="hmu_cs_tk", v_imp=1.6, log=path)
    reader = rr.chunk.RrdReader(path)
    t_exact, t_ns = [], []
    for chunk in reader.stream(store=reader.recordings()[0]):
        if chunk.entity_path == "/run/t" and not chunk.is_static:
            b = chunk.to_record_batch()
            t_exact.append(_flat(b.column("Scalars:scalars")))
            t_ns.append(b.column("sim_time").cast("int64").to_numpy())
    t_exact, t_ns = np.concatenate(t_exact), np.concatenate(t_ns)
    order = np.argsort(t_ns)
    assert np.all(np.diff(t_ns[order]) >= 1)                       # distinct
    assert np.sum(np.diff(t_exact) == 0.0) >= 1                     # there were repeated times to separate
    # moved by tens of ns at most: near a rebound the solver's samples crowd closer than 1 ns,
    # and each that would share a stamp moves 1 ns on (the run spans 7 ms)
    assert np.max(np.abs(t_ns * 1e-9 - t_exact)) < 100e-9


def test_orientation_integration_against_its_closed_form():
    """A constant spin w about a fixed axis for time T turns the body by w T about that
    axis (exact for the exponential map used, to round-off over 2,000 uneven steps)."""
    rng = np.random.default_rng(7)
    t = np.cumsum(rng.uniform(1e-6, 3e-6, 2000))
    axis = np.array([0.3, -0.4, 0.866])
    axis /= np.linalg.norm(axis)
    w = 120.0  # rad/s
    spins = np.broadcast_to(w * axis, (len(t), 1, 3))
    q = integrate_orientation(np.array([[0.0, 0.0, 0.0, 1.0]]), t, spins)[-1, 0]
    angle = w * (t[-1] - t[0])
    expected = np.concatenate((axis * math.sin(angle / 2), [math.cos(angle / 2)]))
    assert np.allclose(q, expected, atol=1e-12)
    x = rotate(q, np.array([1.0, 0.0, 0.0]))  # and it rotates vectors by that angle
    assert np.dot(x, axis) == pytest.approx(axis[0])


def test_the_view_shows_the_film_the_spheres_and_one_colour_per_pair(tmp_path):
    """Stokes's cradle on MuJoCo (hmu_cs_tk, 1.38 m/s, FS): the film of each pair is drawn
    (a cylinder per 3-D frame) with its state over time -- intact from film contact, the
    glass transition at the rebound, ruptured when the pair separates; each sphere has its
    velocity and spin series; the pairs' series have distinct colours, the same for the
    pair in every panel; the result is a markdown table; event texts are rounded to the
    run's step; the plotted gap is log10(h / 1 um) of the logged gap."""
    from stokes_cradle.runners.record.inspect import inspect_rrd

    path = tmp_path / "sc.rrd"
    r = sc.run("stokes-cradle", engine="mujoco", preset="hmu_cs_tk", v_imp=1.38, log=path)
    assert r.outcome == "FS"
    reader = rr.chunk.RrdReader(path)
    chunks = list(reader.stream(store=reader.recordings()[0]))
    names = {str(c.entity_path) for c in chunks}
    assert {"/rig/film/12", "/rig/film/23", "/spheres/sphere_1/v_x", "/spheres/sphere_3/v_x",
            "/spheres/sphere_2/spin", "/run/summary", "/run/parameters"} <= names
    labels, colors = set(), {}
    for c in chunks:
        b = c.to_record_batch()
        if str(c.entity_path) == "/rig/film/23" and "Cylinders3D:labels" in b.schema.names:
            labels |= {x for row in b.column("Cylinders3D:labels").to_pylist() if row for x in row}
        if str(c.entity_path).startswith("/pairs/") and c.is_static and "SeriesLines:colors" in b.schema.names:
            pair, q = str(c.entity_path).split("/")[2:4]
            colors.setdefault(pair, set()).add((q, b.column("SeriesLines:colors").to_pylist()[0][0]))
        if str(c.entity_path) == "/run/summary":
            summary = b.column("TextDocument:text").to_pylist()[0][0]
        if str(c.entity_path) == "/events" and "TextLog:text" in b.schema.names:
            texts = [row[0] for row in b.column("TextLog:text").to_pylist()]
    assert {"23 film: film intact", "23 film: glass transition reached", "23 film: ruptured"} <= labels, labels
    # the state in words beside the gap (below it, off the spheres), RUPTURED once separated
    tags = {x for c in chunks if str(c.entity_path) == "/rig/film_state/23"
            for row in c.to_record_batch().column("Points3D:labels").to_pylist() if row for x in row}
    assert {"23 bridge intact", "23 bridge RUPTURED"} <= tags, tags
    # what happened, in words, against the run's own event list (the result, not the log):
    # the first rebound's pair(s) and the bridges that ruptured
    rebounds = [e for e in r.events if e["event"] == "rebound"]
    first = sorted({e["pair"] for e in rebounds if e["t"] == rebounds[0]["t"]})
    assert f"**First rebound: {' and '.join('pair ' + p for p in first)}**" in summary, summary
    assert {e["pair"] for e in r.events if e["event"] == "separated"} == {"12", "23"}
    assert "**Liquid bridge: ruptured**" in summary
    assert any(t.startswith("pair 23 separates: the liquid bridge RUPTURES at t = ") for t in texts), texts
    gap12 = {col for q, col in colors["12"] if q == "gap"}
    gap23 = {col for q, col in colors["23"] if q == "gap"}
    assert gap12 and gap23 and gap12 != gap23  # one colour per pair
    assert {col for q, col in colors["12"] if q in ("gap", "v_n", "pressure", "F_n")} == gap12  # kept across panels
    assert summary.startswith("## stokes-cradle on mujoco: **FS**") and "| pair | e_w |" in summary
    assert all(len(t.split(" at t = ")[1].split(" s")[0]) <= 12 for t in texts if " at t = " in t)
    info = inspect_rrd(path)
    assert info["pairs"]["12"]["gap_min"] == r.extra["pairs"]["12"]["x_min"]  # the raw float64 series is kept


def test_the_story_names_the_first_rebound_and_the_bridges():
    """The plain-words account (view_story) from a hand-made event list: the first rebound
    by time (a tie in one step named as such), the rebound order, which bridges ruptured
    and which held; times counted from the first contact."""
    from stokes_cradle.runners.record.view_story import event_sentence, story_markdown

    events = [(1.000, "12", "approach", "film contact"), (1.001, "23", "approach", "film contact"),
              (1.002, "23", "rebound", "glass_transition at x=1e-5 m"), (1.003, "12", "rebound", "glass_transition"),
              (1.005, "12", "agglomerated", "approach arrested"), (1.006, "23", "separated", "at x=1e-3 m"),
              (1.006, "", "outcome", "NC")]
    text = story_markdown(events, 1.0)
    assert "**First rebound: pair 23**, 2.000 ms after first contact." in text
    assert "Rebound order: pair 23, then pair 12." in text
    assert "**Liquid bridge: ruptured for pair 23** (pair 12 held (agglomerated); pair 23 ruptured at 6.000 ms)" in text
    tie = story_markdown([(0.0, "12", "rebound", "glass"), (0.0, "23", "rebound", "glass")], 0.0)
    assert "First rebound: pair 12 and pair 23** together (in the same step)" in tie and "order" not in tie
    assert "No pair rebounded" in story_markdown([(0.0, "12", "approach", ""), (1.0, "12", "separated", "")], 0.0)
    assert event_sentence("outcome", "", "NC") == "outcome NC: pair 12 held, pair 23 separated"
    assert story_markdown(events, None) == ""  # nothing met: no story
    # a dry pair (Newton's cradle) has no bridge: its separation ends a dry contact
    dry = story_markdown([(0.0, "12", "contact", ""), (1e-4, "12", "separated", "at separation")], 0.0)
    assert "**Dry contact (no liquid)**: pair 12 parts at 100.00 µs." in dry and "bridge" not in dry
