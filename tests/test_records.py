"""``@frozen_record`` (scenes/records.py) behaves as ``@dataclass(frozen=True)``: the same
repr, equality, hash and frozenness, checked against the standard library's own
generated methods on twin classes (the reference is the stdlib, not our code)."""
from __future__ import annotations

import dataclasses
import pickle
from dataclasses import dataclass, field

import pytest

from stokes_cradle.scenes.records import frozen_record


def _twins():
    """The same class body made by the stdlib and by frozen_record."""

    def body():
        ns = {"__annotations__": {"name": "str", "radius": "float", "tags": "tuple", "note": "str",
                                  "cached": "object", "key": "int"},
              "__doc__": "a test record",
              "tags": (), "note": field(default="", repr=False), "cached": field(default=None, compare=False),
              "key": field(default=0, hash=False)}
        return ns

    ref = dataclass(frozen=True)(type("Rec", (), body()))
    ours = frozen_record(type("Rec", (), body()))
    return ref, ours


VALUES = [dict(name="a", radius=0.5), dict(name="b", radius=1.0, tags=(1, 2.5, "x"), note="hidden", cached=[1],
                                          key=7),
          dict(name="a", radius=0.5, cached={"other": 1}), dict(name="a", radius=0.5, key=3)]


def test_repr_eq_hash_as_the_stdlib():
    ref, ours = _twins()
    for a in VALUES:
        r, o = ref(**a), ours(**a)
        assert repr(o) == repr(r)
        assert hash(o) == hash(r)  # the same number: sets and dicts of records iterate in the same order
        for b in VALUES:
            assert (ours(**a) == ours(**b)) == (ref(**a) == ref(**b))
            assert (ours(**a) != ours(**b)) == (ref(**a) != ref(**b))
    assert (ours(**VALUES[0]) == ref(**VALUES[0])) is False  # another class: NotImplemented both ways, then identity
    assert ours(**VALUES[0]).__eq__(object()) is NotImplemented


def test_frozen_fields_and_replace_as_the_stdlib():
    ref, ours = _twins()
    o = ours(name="a", radius=0.5)
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.radius = 2.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        del o.name
    assert [f.name for f in dataclasses.fields(o)] == [f.name for f in dataclasses.fields(ref)]
    assert dataclasses.replace(o, radius=2.0) == ours(name="a", radius=2.0)
    assert dataclasses.asdict(o) == dataclasses.asdict(ref(name="a", radius=0.5))
    assert ours.__match_args__ == ref.__match_args__


def test_recursive_repr_and_a_method_of_its_own():
    @frozen_record
    class Node:
        items: list

    n = Node([])
    n.items.append(n)
    assert repr(n) == "test_recursive_repr_and_a_method_of_its_own.<locals>.Node(items=[...])"

    @frozen_record
    class Named:
        name: str

        def __repr__(self):
            return f"<{self.name}>"

    assert repr(Named("x")) == "<x>"


def test_package_records_pickle_and_compare():
    """The run path's records (a scene spec's parameters, the numerical settings, a sphere)
    go through pickle (sweep workers) and back equal, with the same hash."""
    from stokes_cradle.runners.rig.settings import NumericalSettings
    from stokes_cradle.scenes.bodies import Sphere
    from stokes_cradle.scenes.catalog import SCENES

    for obj in (NumericalSettings(), Sphere("sphere_1", 0.0127), SCENES["wet-pair"].params[0]):
        back = pickle.loads(pickle.dumps(obj))
        assert back == obj and hash(back) == hash(obj) and repr(back) == repr(obj)
