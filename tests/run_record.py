"""What two runs of the same point that take the same steps must share, to the bit: the
record the loop-equality tests compare with ``==`` (Python against compiled loop, logged
against unlogged).  Used by tests/test_native_loop.py, tests/test_native_locate.py,
tests/test_fixed_coast.py and tests/test_through_film_trial.py."""
from __future__ import annotations


def run_record(r) -> tuple:
    """Outcome, steps, simulated time, velocities, restitution, numbers, every event (time,
    pair, kind, text), the per-pair records, the dry contacts, the cost of locating events
    and a time-limited run's provisional outcome: everything but the wall time and the
    kernel's own counters."""
    return (r.outcome, r.steps, r.sim_time, r.velocities, r.restitution, r.numbers,
            [(e["t"], e["pair"], e["event"], e["detail"]) for e in r.events], r.extra["pairs"],
            r.extra.get("contacts"), r.extra.get("event_trials"), r.extra.get("events_located"),
            r.extra.get("events_unlocated"), r.extra.get("provisional_outcome"))
