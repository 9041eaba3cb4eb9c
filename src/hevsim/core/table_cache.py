"""An on-disk cache of built strategy tables, so a new process (a sweep's worker, a second
``hevsim run``) loads them instead of building them again (issue "Speed", item 7).

Building the paper's hybrid's ECMS tables and its optimal operating line takes about 0.6 s,
as long as a warm FTP-75 run; every worker of a sweep built them once more, and a sweep whose
variants change the battery's price built them for every variant in every worker. A builder
decorated with :func:`disk_cached` stores what it returns under :func:`table_cache_dir`, keyed
by its arguments' content, by the hash of the kernel packages' sources (where every table
builder lives) and by the package's data files (the ISA's source map, the battery module's
tables), so an edited builder or data file never reads a stale table.

``$HEVSIM_TABLE_CACHE`` names the folder (``off`` turns the cache off); otherwise it is
``hevsim-tables`` under ``$XDG_CACHE_HOME`` or ``~/.cache``. A file that cannot be read is
built again and rewritten; a folder that cannot be written leaves the build in memory only.
Files are written whole and then renamed, so a reader never sees half of one.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import os
import pickle
import sys
import tempfile
from pathlib import Path

import numpy as np

from .jit import _core_source_hash

#: the package's data files that table builders read (``hevsim/data``)
DATA_DIR = Path(__file__).resolve().parents[1] / "data"


@functools.lru_cache(maxsize=1)
def _sources_hash() -> str:
    """The kernel sources' hash, with the data files' content (read once per process)."""
    digest = hashlib.sha256(_core_source_hash().encode())
    for path in sorted(DATA_DIR.glob("*.csv")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


#: ``$HEVSIM_TABLE_CACHE`` values that turn the cache off
OFF_VALUES = ("off", "0", "none", "false")


def table_cache_dir() -> Path | None:
    """The folder of this hevsim's cached tables, one per hash of the kernel sources; None when
    ``$HEVSIM_TABLE_CACHE`` turns the cache off."""
    explicit = os.environ.get("HEVSIM_TABLE_CACHE")
    if explicit is not None and explicit.strip().lower() in OFF_VALUES:
        return None
    if explicit:
        root = Path(explicit)
    else:
        base = os.environ.get("XDG_CACHE_HOME")
        root = (Path(base) if base else Path.home() / ".cache") / "hevsim-tables"
    return root / _sources_hash()


def _feed(digest, value) -> None:
    """Add ``value`` to ``digest`` by its content; TypeError for a value that has no stable
    content (the call is then built, not cached)."""
    if value is None or isinstance(value, (bool, int, str)):
        digest.update(f"{type(value).__name__}:{value!r};".encode())
    elif isinstance(value, float):
        digest.update(f"float:{value.hex()};".encode())
    elif isinstance(value, np.ndarray):
        digest.update(f"ndarray:{value.dtype.str}:{value.shape};".encode())
        digest.update(np.ascontiguousarray(value).tobytes())
    elif hasattr(value, "model_dump_json"):  # a validated parameter set (pydantic)
        digest.update(f"{type(value).__qualname__}:{value.model_dump_json()};".encode())
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        digest.update(f"{type(value).__qualname__}(".encode())
        for field in dataclasses.fields(value):
            digest.update(f"{field.name}=".encode())
            _feed(digest, getattr(value, field.name))
        digest.update(b")")
    elif isinstance(value, (tuple, list)):  # a NamedTuple too (its type named)
        digest.update(f"{type(value).__qualname__}[".encode())
        for item in value:
            _feed(digest, item)
        digest.update(b"]")
    else:
        raise TypeError(f"no stable content for a {type(value).__qualname__}")


def content_key(name: str, args: tuple, kwargs: dict) -> str:
    """The cache key of a call: the builder's name, its arguments' content, and the Python and
    numpy that will read the pickle."""
    digest = hashlib.sha256(f"{name};{sys.version_info[:2]};numpy {np.__version__};".encode())
    _feed(digest, tuple(args))
    _feed(digest, tuple(sorted(kwargs.items())))
    return digest.hexdigest()[:32]


def _freeze(value):
    """Make the arrays of a loaded value read-only again, as the builders leave them."""
    if isinstance(value, np.ndarray):
        value.flags.writeable = False
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        for field in dataclasses.fields(value):
            _freeze(getattr(value, field.name))
    elif isinstance(value, (tuple, list)):
        for item in value:
            _freeze(item)
    return value


def _write_whole(path: Path, value) -> None:
    """Write ``value`` to ``path`` through a temporary file in the same folder and a rename;
    nothing when the folder cannot be written."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", dir=path.parent)
    except OSError:
        return
    try:
        with os.fdopen(handle, "wb") as file:
            pickle.dump(value, file, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, path)
    except OSError:
        Path(tmp).unlink(missing_ok=True)


def disk_cached(name: str):
    """Decorate a table builder so that its result is kept on disk (see the module).

    The key is the arguments and the sources, not the process's state: code that swaps a
    builder's helpers at run time (a test building coarse tables) turns the cache off
    meanwhile (``$HEVSIM_TABLE_CACHE=off``), or its tables would be read back as real ones."""

    def decorate(build):
        @functools.wraps(build)
        def cached(*args, **kwargs):
            folder = table_cache_dir()
            if folder is None:
                return build(*args, **kwargs)
            try:
                key = content_key(name, args, kwargs)
            except TypeError:
                return build(*args, **kwargs)
            path = folder / name / f"{key}.pickle"
            try:
                with path.open("rb") as file:
                    return _freeze(pickle.load(file))
            except Exception:  # noqa: BLE001 (missing, truncated or foreign: built again)
                pass
            value = build(*args, **kwargs)
            _write_whole(path, value)
            return value

        cached.uncached = build
        return cached

    return decorate
