"""The toolkit's version (one place: ``pyproject.toml`` reads it, :mod:`stokes_cradle`
hands it on as ``stokes_cradle.__version__``, the JSON records, sweep tables and Rerun
logs stamp it).  It sits at the bottom of ``runners/`` and imports nothing at import, so any module
can read it without importing the public package above it."""

__version__ = "0.2.0"


def installed_versions(distributions) -> list[str]:
    """``'name version'`` (or ``'name missing'``) of each installed distribution named, for
    the version line of ``cradle --version`` and the machine line of ``cradle bench``
    (importlib.metadata is imported only when asked)."""
    from importlib import metadata

    found = []
    for name in distributions:
        try:
            found.append(f"{name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            found.append(f"{name} missing")
    return found
