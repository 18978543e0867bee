"""``@frozen_record``: a frozen dataclass whose ``__repr__``, ``__eq__`` and ``__hash__`` are
written once here instead of compiled for every class at import.

``dataclasses.dataclass`` writes the source of each method it adds and compiles it with
``exec`` when the class is made: six functions for a frozen class (``__init__``,
``__repr__``, ``__eq__``, ``__hash__``, ``__setattr__``, ``__delattr__``), 0.5-1 ms a class
on the 2-core machine, ~20 ms for the 22 frozen classes a fresh ``cradle run`` on MuJoCo
imports (issue 22 item 5).  Three of the six are the same for every class but for the
field names, so they are closures over the names here: the dataclass machinery still makes
``__init__`` and the frozen ``__setattr__``/``__delattr__``, and ``dataclasses.fields``,
``replace`` and ``asdict`` work as on any dataclass.  The three behave as the generated
ones do: the repr ``Name(field=value!r, ...)`` of the fields with ``repr=True`` (``...``
for a recursive one), equality of the same class's ``compare`` fields in order (else
``NotImplemented``), the hash of the tuple of the fields that take part in the hash (the
same number as the generated method's).  A method the class defines itself is kept.
"""
from __future__ import annotations

import dataclasses
import reprlib


def frozen_record(cls=None, /, **options):
    """``@dataclass(frozen=True, **options)`` with the shared ``__repr__``, ``__eq__`` and
    ``__hash__`` of the module docstring; ``options``: any of dataclass's but ``frozen``,
    ``repr``, ``eq`` and ``unsafe_hash``."""

    def wrap(cls):
        cls = dataclasses.dataclass(cls, frozen=True, repr=False, eq=False, **options)
        for name, method in _methods(dataclasses.fields(cls)).items():
            if name not in cls.__dict__:
                method.__qualname__ = f"{cls.__qualname__}.{name}"
                setattr(cls, name, method)
        return cls

    return wrap if cls is None else wrap(cls)


def _methods(fields) -> dict:
    shown = tuple(f.name for f in fields if f.repr)
    compared = tuple(f.name for f in fields if f.compare)
    hashed = tuple(f.name for f in fields if (f.compare if f.hash is None else f.hash))

    @reprlib.recursive_repr()
    def __repr__(self):
        return f"{self.__class__.__qualname__}(" + ", ".join(f"{n}={getattr(self, n)!r}" for n in shown) + ")"

    def __eq__(self, other):
        if other.__class__ is self.__class__:
            return tuple([getattr(self, n) for n in compared]) == tuple([getattr(other, n) for n in compared])
        return NotImplemented

    def __hash__(self):
        return hash(tuple([getattr(self, n) for n in hashed]))

    return {"__repr__": __repr__, "__eq__": __eq__, "__hash__": __hash__}
