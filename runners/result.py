"""Result records: what every engine (the theory included) returns for a run.

Plain data, picklable, JSON-serialisable, so sweeps and the command line can put an
engine's result beside the theory's with no translation.  ``to_dict`` is the dataclass as
a dict; ``to_record`` / ``to_json`` the versioned ``--json`` object
(``stokes-cradle/run/1``, :mod:`stokes_cradle.runners.json_out`, docs/json-schema.md), in
which every engine fills the same fields with the same meaning.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from stokes_cradle.runners.json_clean import jsonable  # noqa: F401 - handed on (its old home)


@dataclass
class RunResult:
    """One run of one scene on one engine (the theory included); every engine fills the
    same fields with the same meaning, so results can be put side by side.

    scene: scene name (``cradle scenes``).
    engine: 'theory', 'mujoco', 'pybullet', 'mujoco-native' or 'pybullet-native'.
    outcome: the outcome word (README glossary): FA / NC / RNC / FS (Stokes's cradle),
      stick / bounce (wet pair), S / SRS / B (oblique scenes), a striker word for the dry
      Newton's cradle (e.g. 'striker_reverses'), 'undecided' when a rig run stopped at its
      time limit before the outcome settled (``extra['provisional_outcome']`` has the word
      the pair states read there, None if no pair met), 'unstable' on the partial result
      of an unstable run.
    params: every parameter value the run used (SI; angles in degrees).
    preset: the preset it started from, or None.
    numbers: dimensionless numbers (-): St, St_n, Ca, Re, Ce where they apply.
    velocities: per sphere ('sphere_1', ...) the lab-frame velocity [vx, vy, vz] (m/s)
      after the collision.
    restitution: per pair ('12', '23') the pair's coefficients (-): e_w (wet normal
      restitution normalised by the striker's impact speed), e_n (normal restitution with
      the rotated normal, eq. 5.15), theta_R_deg (rotation angle of the line of centres,
      deg), e / e_norm (dry pairs).
    events: film-state changes in time order, each {'t' (s), 'pair', 'event', 'detail'}.
    interactions: the physics the scene turns on.
    steps: engine steps (rig engines), or the theory's integrator steps / binary
      collisions (see ``extra``).
    sim_time: simulated time at the end of the run (s).
    wall_s: wall-clock time of the run (s).
    extra: engine-specific details (contact times, pair states, settled, ...); the
      ``--json`` record gives them one shape per scene (``to_record()['extra']``).
    accuracy: the error of this run's answer, a dict (or None when nobody set it, e.g. a
      direct call of the run loop): rig engines through :func:`stokes_cradle.run` /
      ``execute`` measure it by refined twin runs (keys in
      :data:`stokes_cradle.runners.rig.accuracy.RECORD_FIELDS`: method, estimated,
      converged, velocity_error (fraction of v_imp), restitution_error (-),
      theta_R_error_deg (deg), per_pair, outcome_stable, settled, tol, order, levels,
      reported_level, numerics, cost, diagnostic, note); the theory says 'closed form'
      (exact) or gives its ODE integrator's tolerance; native baselines say their error is
      that of the engine's contact model, not estimated.
    inputs: the inputs as the caller gave them (``cradle run``: the command line's strings;
      :func:`stokes_cradle.run`: its arguments), echoed in the JSON record.
    log: the path of the Rerun log the run was written to, or None.
    """

    scene: str
    engine: str
    outcome: str
    params: dict[str, Any] = field(default_factory=dict)
    preset: str | None = None
    numbers: dict[str, float] = field(default_factory=dict)
    velocities: dict[str, list[float]] = field(default_factory=dict)
    restitution: dict[str, dict[str, float]] = field(default_factory=dict)
    events: list[dict[str, Any]] = field(default_factory=list)
    interactions: list[str] = field(default_factory=list)
    steps: int = 0
    sim_time: float = 0.0
    wall_s: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)
    inputs: dict[str, Any] = field(default_factory=dict)
    log: str | None = None
    accuracy: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        """The fields as a JSON-safe dict (engine-specific ``extra`` as the engine gave it)."""
        return jsonable(asdict(self))

    def to_record(self, **kwargs) -> dict[str, Any]:
        """The versioned JSON record (``stokes-cradle/run/1``) that ``cradle run --json``
        prints; ``kwargs`` as :func:`stokes_cradle.runners.json_out.run_record`."""
        from stokes_cradle.runners.json_out import run_record

        return run_record(self, **kwargs)

    def to_json(self, **kwargs) -> str:
        """:meth:`to_record` as JSON text (``kwargs`` go to :func:`json.dumps`)."""
        import json  # only here: a plain run prints text (~2 ms of a start)

        return json.dumps(self.to_record(), **kwargs)
