"""What happened in a run, in plain words, for the Rerun view: the event log's lines and
the "what happened" table at the top of the result tab, so that someone who has never
read the source can say from the view which pair rebounded first and whether the liquid
bridge ruptured.

- :func:`event_sentence`: one event as a sentence that leads with the pair and what it did
  ("pair 23 rebounds (glass transition reached)", "pair 12: the liquid bridge ruptures, the
  pair separates"); the engine's own detail (film end x, v_n, the rebound criterion)
  follows it in the log line.
- :func:`story_markdown`: the first rebound (which pair, when after first contact), each
  pair's bridge at the end (ruptured, held, intact) and the events in order, times
  counted from the first contact (the ``since_contact`` timeline of the view).

The event kinds are those of the run loop (runners/rig/film.py, runners/rig/run_loop.py):
approach (film contact: the liquid bridge forms), contact (dry touch), rebound,
agglomerated (held by the bridge), separated (the bridge ruptures at the film end x_f),
outcome, unstable, incomplete.
"""
from __future__ import annotations

from typing import Sequence

#: event kind -> (verb phrase after "pair NN", phrase of the pair's bridge state it leaves)
_PHRASES = {
    "approach": ("touches the liquid film: the bridge forms", "intact"),
    "contact": ("touches (dry contact)", None),
    "agglomerated": ("is held together by the bridge (agglomerated)", "held (agglomerated)"),
    "separated": ("separates: the liquid bridge RUPTURES", "ruptured"),
}
#: what the outcome words of the scenes mean (runners/rig/outcomes.py, scenes/outcome_words.py)
OUTCOME_MEANING = {
    "FA": "all pairs held together (agglomerated)", "FS": "all pairs separated (every bridge ruptured)",
    "NC": "pair 12 held, pair 23 separated", "RNC": "pair 12 separated, pair 23 held",
    "stick": "the pair stays together", "bounce": "the pair separates",
    "S": "the pair sticks", "SRS": "stick, rotate, separate (no rebound)", "B": "bounce: rebound, then separation",
    "striker_reverses": "the striker bounces back", "striker_stops": "the striker stops",
    "striker_follows": "the striker follows on",
}


def event_sentence(kind: str, pair: str, detail: str = "", dry: bool = False) -> str:
    """One event in plain words (module docstring); ``detail`` is the run loop's detail
    text (a rebound's criterion, an outcome word); ``dry``: a pair with no liquid (Newton's
    cradle), whose separation ends a dry contact, not a bridge."""
    if dry and kind == "separated" and pair:
        return f"pair {pair} parts: the dry contact ends"
    if kind == "rebound":
        why = "glass transition reached" if "glass" in (detail or "") else (
            "hard-sphere collision" if "hard-sphere" in (detail or "") else "rebound criterion met")
        return f"pair {pair} REBOUNDS ({why})"
    if kind == "outcome":
        word = (detail or "").strip()
        meaning = OUTCOME_MEANING.get(word)
        return f"outcome {word}" + (f": {meaning}" if meaning else "")
    phrase = _PHRASES.get(kind)
    if kind == "approach" and (detail or "").startswith("re-approach") and pair:
        return f"pair {pair} closes in again on its film (re-approach)"
    if phrase and pair:
        return f"pair {pair} {phrase[0]}"
    return f"{kind}{' pair ' + pair if pair else ''}"


def _since(t: float, t0: float, span: float) -> str:
    """A time after the first contact, in ms or us by the collision's span (s)."""
    dt = t - t0
    if span >= 1e-3:
        return f"{dt * 1e3:.3f} ms"
    return f"{dt * 1e6:.2f} µs"


def dry_pairs(events: Sequence[tuple]) -> set[str]:
    """The pairs that touched dry and never met a film (a ``contact`` event, no ``approach``)."""
    touched = {e[1] for e in events if e[2] == "contact" and e[1]}
    return touched - {e[1] for e in events if e[2] == "approach"}


def bridge_states(events: Sequence[tuple]) -> dict[str, tuple[str, float]]:
    """pair -> (its bridge's last state, the time it got there) from the events
    (t, pair, kind, ...): intact, held (agglomerated) or ruptured; a rebound keeps it
    intact (the bridge stretches until it ruptures at x_f or holds)."""
    states: dict[str, tuple[str, float]] = {}
    for e in events:
        t, pair, kind = e[0], e[1], e[2]
        phrase = _PHRASES.get(kind)
        if pair and phrase and phrase[1]:
            states[pair] = (phrase[1], t)
    return states


def story_markdown(events: Sequence[tuple], t_contact: float | None) -> str:
    """The run's story as markdown (module docstring) from its events (t s, pair, kind,
    detail); times since ``t_contact`` (s), the first contact; '' when nothing met."""
    events = sorted((e for e in events if e[0] is not None), key=lambda e: e[0])
    if t_contact is None or not events:
        return ""
    span = max(e[0] for e in events) - t_contact
    rebounds = [e for e in events if e[2] == "rebound" and e[1]]
    lines = ["### What happened (times after the first contact)", ""]
    if rebounds:
        groups: list[tuple[float, list[str]]] = []  # rebounds at one logged time (one step) together
        for e in rebounds:
            if groups and e[0] == groups[-1][0]:
                if e[1] not in groups[-1][1]:
                    groups[-1][1].append(e[1])
            elif not any(e[1] in g[1] for g in groups):
                groups.append((e[0], [e[1]]))
        t_first, first = groups[0]
        who = " and ".join(f"pair {p}" for p in first)
        lines.append(f"- **First rebound: {who}**" + (" together (in the same step)" if len(first) > 1 else "")
                     + f", {_since(t_first, t_contact, span)} after first contact.")
        if len(groups) > 1:
            lines.append("- Rebound order: " + ", then ".join(" and ".join(f"pair {p}" for p in g) for _, g in groups)
                         + ".")
    elif any(e[2] == "approach" for e in events):
        lines.append("- **No pair rebounded.**")
    dry = dry_pairs(events)
    bridges = {p: v for p, v in bridge_states(events).items() if p not in dry}
    parted = [(e[1], e[0]) for e in events if e[2] == "separated" and e[1] in dry]
    if dry:
        lines.append("- **Dry contact (no liquid)**: " + ("; ".join(
            f"pair {p} parts at {_since(t, t_contact, span)}" for p, t in parted) or "the pairs stay in contact") + ".")
    if bridges:
        ruptured = [p for p, (s, _) in bridges.items() if s == "ruptured"]
        parts = [f"pair {p} {s}" + (f" at {_since(t, t_contact, span)}" if s == "ruptured" else "")
                 for p, (s, t) in sorted(bridges.items())]
        head = "ruptured" if ruptured and len(ruptured) == len(bridges) else (
            "not ruptured" if not ruptured else "ruptured for " + ", ".join(f"pair {p}" for p in sorted(ruptured)))
        lines.append(f"- **Liquid bridge: {head}** ({'; '.join(parts)}).")
    lines += ["", "| after first contact | event |", "|---|---|"]
    for e in events:
        detail = e[3] if len(e) > 3 else ""
        lines.append(f"| {_since(e[0], t_contact, span)} | {event_sentence(e[2], e[1], detail, e[1] in dry)} |")
    return "\n".join(lines) + "\n"
