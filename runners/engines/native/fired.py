"""The events the compiled loop fired in C, replayed on the Python side (issue 22;
docs/compiled-loop.md, "events fired in C").

``cradle_fire.c`` takes the film events and rebound impulses of an unlogged run's wet
pairs as :meth:`stokes_cradle.runners.rig.film.FilmStates._wet` and
:mod:`stokes_cradle.runners.rig.impulses` do, and records each event as a row of doubles:
the state's time, the pair, a kind code (``CR_EV_*`` in cradle.h: one per detail text) and
the numbers the text needs.  :func:`replay` turns the rows into the run's event dicts,
with the detail texts the Python loop writes (formatted here, from the same doubles), and
sets the runtime fields that live only in Python (``PairRuntime.n_rebounds``, ``v_reb``,
the engagement and separation records, ``engaged`` / ``stuck`` / ``bounced``), so the run
ends exactly as if Python had fired them.
"""
from __future__ import annotations

from stokes_cradle.runners.engines.native.layout import CRITERIA, FILMS

#: kind code -> (event word, detail text of (x, v, x_reb, criterion, film)); cradle.h CR_EV_*
_TEXTS = {
    1: ("approach", "film contact at x={x:.6g} m, v_n={v:.6g} m/s"),
    2: ("agglomerated", "rebound reversed inside the rebound gap at x={x:.6g} m (x_reb={x_reb:.6g} m), "
                        "v_n={v:.6g} m/s: held together"),
    3: ("rebound", "{crit} at x={x:.6g} m (x_reb={x_reb:.6g} m), v_n={v:.6g} m/s (from {film})"),
    4: ("rebound", "{crit} at x={x:.6g} m (x_reb={x_reb:.6g} m), v_n={v:.6g} m/s"),
    5: ("agglomerated", "approach arrested at x={x:.6g} m, v_n={v:.6g} m/s"),
    6: ("separated", "at x={x:.6g} m, v_n={v:.6g} m/s"),
    7: ("agglomerated", "rebound stopped at x={x:.6g} m, v_n={v:.6g} m/s"),
    8: ("separated", "after sticking, at x={x:.6g} m, v_n={v:.6g} m/s"),
    9: ("approach", "re-approach at x={x:.6g} m, v_n={v:.6g} m/s"),
    10: ("approach", "fresh collision at x={x:.6g} m, v_n={v:.6g} m/s"),
    11: ("rebound", "{crit} at x={x:.6g} m (x_reb={x_reb:.6g} m), v_n={v:.6g} m/s after a neighbour's impulse"),
    12: ("rebound", "hard-sphere collision, v_n={v:.6g} m/s after a neighbour's impulse"),
}
#: the film states' words, by code (an enum's ``.value`` costs a descriptor call)
_FILM_WORDS = tuple(f.value for f in FILMS)
_ENGAGES = (1,)
_CHAIN = (11, 12)
_STICKS = (2, 5, 7)
_REBOUNDS = (3, 4, 11)
_SEPARATES = (6, 8)


def _engage(rt, t: float, v: float, row, at: int) -> None:
    """FilmStates._engage's record (n, u_j - u_i at row[at:at + 6])."""
    n = (row[at], row[at + 1], row[at + 2])
    rt.engaged = True
    rt.v_in = v
    rt.t_in = t
    rt.n_in = n
    rt.du_in = (row[at + 3], row[at + 4], row[at + 5])
    rt.n_prev = n


def replay(rows, phys, events: list) -> int:
    """Append the events of ``rows`` (one list of doubles per event, in order) to
    ``events`` as the Python loop's dicts and update ``phys.rt`` as its transitions would;
    returns how many."""
    models, rts = phys.models, phys.rt
    for row in rows:
        t, k, code = row[0], int(row[1]), int(row[2])
        x, v, x_reb = row[3], row[4], row[5]
        pm, rt = models[k], rts[k]
        word, text = _TEXTS[code]
        crit = CRITERIA[int(row[6])] if code in _REBOUNDS and row[6] >= 0 else ""
        film = _FILM_WORDS[int(row[7])] if code == 3 else ""
        if code in _ENGAGES:
            _engage(rt, t, v, row, 5)
        elif code in _CHAIN and row[7]:
            _engage(rt, t, v, row, 8)
        if code in _STICKS:
            rt.stuck = True
        elif code in _REBOUNDS or code == 12:
            rt.bounced = True
            rt.n_rebounds += 1
            if code != 12:
                rt.v_reb = v
        elif code in _SEPARATES:
            rt.du_out = (row[5], row[6], row[7])
            rt.n_out = (row[8], row[9], row[10])
            rt.t_out = t
        events.append({"t": t, "pair": pm.name, "event": word,
                       "detail": text.format(x=x, v=v, x_reb=x_reb, crit=crit, film=film)})
    return len(rows)
