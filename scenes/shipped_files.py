"""The scene files that ship inside the package (``scenes/files``, package data).

``scenes/files/<scene>.toml`` holds a built-in scene at its defaults,
``scenes/files/<scene>/<preset>.toml`` each of its presets, and ``scenes/files/index.toml``
the order the catalog lists the presets in.  The catalog reads its presets from these
files (:func:`shipped_presets`): they are the one source of the presets' values.  Values
are written with :func:`repr` (exact round trip), so a preset read from its file is the
same double, bit for bit, as the number it was transcribed as.
"""
from __future__ import annotations

from pathlib import Path
import os
from collections.abc import Mapping
from typing import Any, Iterable, Iterator

from stokes_cradle.scenes.toml_files import SceneFileError, read_toml

#: the folder of the shipped scene files
FILES = Path(__file__).resolve().parent / "files"
INDEX = FILES / "index.toml"


def shipped_file(scene: str, preset: str | None = None) -> Path:
    """The shipped file of a built-in scene (at its defaults) or of one of its presets."""
    return FILES / f"{scene}.toml" if preset is None else FILES / scene / f"{preset}.toml"


def shipped_files() -> list[Path]:
    """Every shipped scene file (scenes at their defaults, then the presets)."""
    return sorted(FILES.glob("*.toml")) + sorted(FILES.glob("*/*.toml"))


def shipped_presets(scene: str, names: Iterable[str]) -> tuple[dict[str, dict[str, Any]], dict[str, str]]:
    """The presets of a built-in scene from its files, all read now: ({preset: {parameter:
    value}}, {preset: doc}) in the order of ``index.toml`` (the catalog reads them lazily,
    :class:`ShippedPresets`)."""
    shelf = PresetShelf(scene, names)
    return dict(shelf.values.items()), dict(shelf.docs.items())


_index_tree: list = []  # index.toml's table, read once per process


def _index() -> dict[str, Any]:
    if not _index_tree:
        _index_tree.append(read_toml(INDEX)[1])
    return _index_tree[0]


class PresetShelf:
    """A built-in scene's shipped presets, read when first asked for (a run of one preset
    reads index.toml and that preset's file, not the 27 files of every scene: ~5 ms of a
    fresh ``cradle run``).  ``values`` and ``docs`` are its two read-only mappings, in the
    order of ``index.toml``; ``names``: the scene's parameter names (a shipped file
    setting anything else is a packaging error, raised when that file is read, as is a
    folder that does not hold the files index.toml lists)."""

    def __init__(self, scene: str, names: Iterable[str]):
        self.scene = scene
        self.names = frozenset(names)
        self._order: tuple[str, ...] | None = None
        self._read: dict[str, tuple[dict[str, Any], str]] = {}
        self.values = ShippedPresets(self, 0)
        self.docs = ShippedPresets(self, 1)

    def order(self) -> tuple[str, ...]:
        """The preset names, as index.toml lists them (checked against the folder once)."""
        if self._order is None:
            order = list(_index().get(self.scene, []))
            folder = FILES / self.scene
            # (os.listdir, not Path.glob: the glob compiles a pattern, ~1 ms of a start)
            on_disk = sorted(n[:-5] for n in os.listdir(folder) if n.endswith(".toml")) if folder.is_dir() else []
            if sorted(order) != on_disk:
                raise SceneFileError(f"scene file {INDEX}: lists {sorted(order)} for {self.scene}, the folder "
                                     f"holds {on_disk}")
            self._order = tuple(order)
        return self._order

    def entry(self, name: str) -> tuple[dict[str, Any], str]:
        """(values, doc) of preset ``name`` (KeyError if the scene has no such preset)."""
        got = self._read.get(name)
        if got is None:
            if name not in self.order():
                raise KeyError(name)
            path = FILES / self.scene / f"{name}.toml"
            _, tree = read_toml(path)
            values = dict(tree.get("parameters", {}))
            unknown = sorted(set(values) - self.names)
            if tree.get("scene") != self.scene or tree.get("preset") != name or unknown:
                raise SceneFileError(f"scene file {path}: a shipped preset file of {self.scene} must say scene = "
                                     f"{self.scene!r}, preset = {name!r} and set only the scene's parameters"
                                     + (f" (unknown: {', '.join(unknown)})" if unknown else ""))
            got = self._read[name] = (values, str(tree.get("doc", "")))
        return got


class ShippedPresets(Mapping):
    """One read-only view of a :class:`PresetShelf`: preset name -> its values (``part``
    0) or its doc (``part`` 1)."""

    def __init__(self, shelf: PresetShelf, part: int):
        self.shelf = shelf
        self.part = part

    def __getitem__(self, name: str) -> Any:
        if not isinstance(name, str):
            raise KeyError(name)
        return self.shelf.entry(name)[self.part]

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and name in self.shelf.order()

    def __iter__(self) -> Iterator[str]:
        return iter(self.shelf.order())

    def __len__(self) -> int:
        return len(self.shelf.order())

    def __repr__(self) -> str:
        return f"ShippedPresets({self.shelf.scene!r}, {list(self.shelf.order())})"
