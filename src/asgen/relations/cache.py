"""A cache of computed relations, keyed by the loaded geometry, the settings and asgen's version.

Computing relations (contacts, free directions, insertions, support) is the geometric stage;
re-planning the same model with other GA options needs none of it again. The key is a
SHA-256 over:

- asgen's version (``asgen.__version__``) and this module's entry format (``FORMAT``);
- the ``RelationOptions`` (every field, by ``repr``);
- the loaded assembly: per part its name, kind, kind source, source file, end pieces,
  sub-assembly path, members and the exact bytes (dtype and shape included) of its vertices
  and faces; the units, split, native up, gravity settings, settings (``Assembly.config``),
  source and loading warnings of the whole (the up axis and tolerances of ``asgen.toml``
  reach the relations through ``Assembly.config``: ``options.options_of``);
- the text of the model's ``asgen.toml`` where it has one (any edit misses).

An entry is one file ``<key>.relations`` in the cache folder: a header line (magic, format,
key, the SHA-256 of the payload) and the pickled ``Entry``: the ``Relations``, and the
assembly with its sub-assemblies merged where ``merge_components`` merged any. Pickle keeps
the floats exact, so a hit gives the relations a miss computes, bit for bit. An entry that
cannot be read, whose checksum or key does not match, or that does not unpickle to an
``Entry`` is a miss (and is replaced when the relations are stored again), never an error.
Entries are read only from the user's own cache folder: unpickling runs code, so never point
the cache at a folder others can write.

The folder is ``$ASGEN_CACHE_DIR`` when set, else ``$XDG_CACHE_HOME/asgen/relations`` or
``~/.cache/asgen/relations``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import os
import pickle
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import asgen
from asgen.model.assembly import Assembly
from asgen.relations.options import RelationOptions
from asgen.relations.values import Relations

FORMAT = 2
"""Entry format: a change of what an entry holds or of the key's contents bumps it."""

MAGIC = b"asgen-relations-cache"
SUFFIX = ".relations"
ENV_VAR = "ASGEN_CACHE_DIR"

Progress = Callable[[str, int, int], None]


def default_cache_folder() -> Path:
    """Return ``$ASGEN_CACHE_DIR``, else ``$XDG_CACHE_HOME/asgen/relations`` (``~/.cache``)."""
    given = os.environ.get(ENV_VAR)
    if given:
        return Path(given).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "asgen" / "relations"


def cache_key(
    assembly: Assembly, options: RelationOptions, config_text: bytes | None = None
) -> str:
    """Return the hex SHA-256 key of the relations of ``assembly`` under ``options``.

    Parameters
    ----------
    assembly : Assembly
        The loaded model (before sub-assemblies are merged: that is part of the stage).
    options : RelationOptions
        The relation options.
    config_text : bytes or None
        The model's ``asgen.toml`` as read, or None without one.
    """
    digest = hashlib.sha256()

    def add(*items: object) -> None:
        for item in items:
            data = item if isinstance(item, bytes) else repr(item).encode()
            digest.update(len(data).to_bytes(8, "little"))
            digest.update(data)

    add(MAGIC, FORMAT, asgen.__version__, options, config_text)
    add(
        assembly.n,
        assembly.units,
        assembly.source,
        assembly.warnings,
        assembly.split,
        assembly.native_up,
        assembly.gravity,
        assembly.config,
    )
    for part in assembly.parts:
        add(part.name, part.kind, part.kind_source, part.source)
        add(part.end_pieces, part.path, part.members)
        for array in (part.mesh.vertices, part.mesh.faces):
            a = np.ascontiguousarray(array)
            add(a.dtype.str, a.shape, a.tobytes())
    return digest.hexdigest()


@dataclass(frozen=True, slots=True)
class RelationsCache:
    """The relations cache in one folder (created when the first entry is stored).

    Parameters
    ----------
    folder : Path
        Where the entries are.
    """

    folder: Path

    def path(self, key: str) -> Path:
        """Return the file of the entry ``key``."""
        return self.folder / f"{key}{SUFFIX}"

    def get(self, key: str) -> Entry | None:
        """Return the entry stored under ``key``, or None (absent, unreadable, corrupt)."""
        try:
            data = self.path(key).read_bytes()
        except OSError:
            return None
        head, newline, payload = data.partition(b"\n")
        expected = b" ".join([MAGIC, str(FORMAT).encode(), key.encode()])
        parts = head.rsplit(b" ", 1)
        if not newline or len(parts) != 2 or parts[0] != expected:
            return None
        if hashlib.sha256(payload).hexdigest().encode() != parts[1]:
            return None
        try:
            value = pickle.loads(payload)
        except Exception:  # a damaged entry is a miss, whatever unpickling raises
            return None
        if not isinstance(value, Entry) or not isinstance(value.relations, Relations):
            return None
        _read_only(value)
        return value

    def put(self, key: str, entry: Entry) -> None:
        """Store ``entry`` under ``key`` (atomically: a reader sees all of it or none).

        A folder that cannot be written leaves the cache as it was (nothing is stored;
        computing again is the cost).
        """
        payload = pickle.dumps(entry, protocol=pickle.HIGHEST_PROTOCOL)
        digest = hashlib.sha256(payload).hexdigest().encode()
        head = b" ".join([MAGIC, str(FORMAT).encode(), key.encode(), digest])
        temporary = None
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            handle, temporary = tempfile.mkstemp(prefix=".tmp-", suffix=SUFFIX, dir=self.folder)
            with os.fdopen(handle, "wb") as stream:
                stream.write(head + b"\n" + payload)
            os.replace(temporary, self.path(key))
        except OSError:
            if temporary is not None:
                with contextlib.suppress(OSError):
                    os.unlink(temporary)

    def entries(self) -> list[Path]:
        """Return the entry files, sorted."""
        if not self.folder.is_dir():
            return []
        return sorted(self.folder.glob(f"*{SUFFIX}"))

    def clear(self) -> int:
        """Remove every entry (and left-over temporary files); return how many entries."""
        if not self.folder.is_dir():
            return 0
        removed = 0
        for path in self.folder.iterdir():
            if path.name.endswith(SUFFIX):
                with contextlib.suppress(OSError):
                    path.unlink()
                    removed += not path.name.startswith(".tmp-")
        return removed


@dataclass(frozen=True, slots=True)
class Entry:
    """What one cache entry holds.

    Parameters
    ----------
    relations : Relations
        The relations as computed.
    merged : Assembly or None
        The assembly after ``merge_components`` when it merged sub-assemblies (its parts
        are what the relations are of); None when it left the loaded assembly as it was.
    """

    relations: Relations
    merged: Assembly | None


def cached_relations(
    assembly: Assembly,
    options: RelationOptions,
    cache: RelationsCache | None,
    config_text: bytes | None = None,
    progress: Progress | None = None,
) -> tuple[Relations, Assembly, bool]:
    """Return the relations of a loaded model from ``cache``, or compute and store them.

    Computing is ``components.merge_components`` then ``compute.compute_relations``.

    Parameters
    ----------
    assembly : Assembly
        The loaded model.
    options : RelationOptions
        The relation options.
    cache : RelationsCache or None
        None computes without a cache.
    config_text : bytes or None
        The model's ``asgen.toml`` as read (part of the key), or None.
    progress : callable or None
        Passed to the geometry stages.

    Returns
    -------
    (Relations, Assembly, bool)
        The relations; the assembly they are of (sub-assemblies merged); whether they came
        from the cache. A hit's ``timings`` are one stage, ``("cache", seconds)``.
    """
    from asgen.relations.components import merge_components
    from asgen.relations.compute import compute_relations

    key = cache_key(assembly, options, config_text) if cache is not None else ""
    if cache is not None:
        start = time.perf_counter()
        entry = cache.get(key)
        if entry is not None:
            rel = dataclasses.replace(
                entry.relations, timings=(("cache", time.perf_counter() - start),)
            )
            return rel, assembly if entry.merged is None else entry.merged, True
    merged = merge_components(assembly, options, progress=progress)
    rel = compute_relations(merged, options, progress=progress)
    if cache is not None:
        cache.put(key, Entry(rel, None if merged is assembly else merged))
    return rel, merged, False


def _read_only(value: Any, seen: set[int] | None = None) -> None:
    """Make every numpy array inside ``value`` read-only again (pickle does not keep it)."""
    seen = set() if seen is None else seen
    if id(value) in seen:
        return
    seen.add(id(value))
    if isinstance(value, np.ndarray):
        value.flags.writeable = False
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        for f in dataclasses.fields(value):
            _read_only(getattr(value, f.name), seen)
    elif isinstance(value, tuple | list):
        for item in value:
            _read_only(item, seen)
    elif isinstance(value, dict):
        for item in value.values():
            _read_only(item, seen)
