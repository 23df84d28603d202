"""``asgen.toml``: the optional settings file beside a model.

Where it is: for a folder of meshes, ``FOLDER/asgen.toml``; for a single file (STEP, GLB, ...),
``asgen.toml`` in the same folder as the file. Every key is optional; unknown keys, wrong types
and bad values are errors that name the file and the key.

Schema (every value shown is an example, not the default)::

    units = "mm"              # what the mesh numbers mean: "mm" (default), "cm", "m", "um",
                              # "inch" ("in" is the same), "ft". Meshes are NOT rescaled: the
                              # assembly keeps model units and reports them in
                              # Assembly.units. STEP/IGES and 3MF carry their own units:
                              # STEP/IGES are read in mm, 3MF in its declared unit, and
                              # `units` is then ignored with a warning if it disagrees.
    up = "+y"                 # "+x" "-x" "+y" "-y" "+z" "-z" (model axis pointing up), or
                              # "auto" (default): found from the stable pose.
    exclude = ["17_m4_screw", "m3_*"]   # parts to leave out, fnmatch patterns (* ? [seq]),
                              # case-sensitive, matched against part names and the names of
                              # the sub-assemblies they are in (STEP/IGES); a pattern that
                              # matches nothing is a warning.
    merge = ["SG90*"]         # sub-assemblies (STEP/IGES tree) to read as one part each,
                              # named after the sub-assembly: fnmatch patterns on their names
    split = ["gearbox*"]      # sub-assemblies never read as one part automatically;
                              # split = ["*"] switches the automatic merging off

    [merge]                   # or, instead of the list: named groups of parts, any format
    servo = ["servo_*", "horn"]   # one part "servo" of the parts whose name, or the name of
                              # a sub-assembly they are in, matches one of the patterns

    [tolerances]              # in model units, >= 0; default: chosen by the relations stage
    contact = 0.1             # surfaces closer than this touch
    penetration = 0.05        # overlap allowed before a motion counts as blocked
    clearance = 1.0           # a pin this loose in a hole still counts as inserted (0: off)

    density = 7.85e-6         # mass per model unit cubed of every part (default 1: masses
                              # are volumes); only ratios of masses matter, so give it in
                              # the unit of the masses below

    [support]                 # support under gravity (the planner's holds)
    friction = 0.3            # Coulomb coefficient at every contact, >= 0; default 0 (none:
                              # the conservative choice)
    margin = 0.01             # share of a part's size by which its centre of mass may move
                              # and it still rests (a pin on its tip does not), in [0, 0.5)

    [tessellation]            # STEP/IGES only
    linear_deflection = 0.05  # chord error in mm, > 0; default: 0.1 % of each part's
                              # bounding-box diagonal, at most 0.01 % of the assembly's
    angular_deflection = 0.2  # radians in (0, 1.5]; default 0.2 (about 32 segments a circle)

    [limits]                  # budgets against hostile or broken files (defaults shown)
    triangles = 10_000_000    # all parts together, after 3MF components and glTF instances
                              # are expanded: a file that would give more is refused
    unpacked_megabytes = 1024 # a 3MF (zip) member may unpack to at most this many MiB

    [parts.06_belt]           # one table per part, by exact part name (quote names with
    kind = "ring"             # dots or spaces: [parts."m6 nut"]); "rigid", "ring", "string",
                              # "manual" (a manual step after the parts it hooks into)
    [parts.motor_cable]
    kind = "string"
    end_pieces = ["shell:0", "shell:-1"]
    [parts.04_motor]
    mass = 0.35               # the part's mass (in the unit of density), or
    # density = 7.85e-6       # its own density; default: the top-level density

``end_pieces`` (string-like parts only) names the rigid end pieces (plugs, pins) of the part as
shells of its mesh: ``"shell:K"`` is the K-th connected piece of the part's mesh, counted from 0
in the order the pieces first appear in the file (their first triangle); negative K counts from
the end as in Python (``"shell:-1"`` is the last). ``asgen.model.part_shells`` lists the shells
in that order and ``asgen.model.end_piece_meshes`` resolves a part's end pieces. With no
``end_pieces`` the deformable stage decides on its own (e.g. the regions touching other parts).
Settings in the file override what the part name suggests (``Part.kind_source == "file"``).

``merge`` and ``split`` (the loader and ``asgen.relations.components`` apply them): a
sub-assembly whose parts cannot be taken apart from each other (a bought-in servo, motor or
bearing modelled as case, gears and screws that overlap or lock) is read as one rigid part
automatically; ``merge`` forces that, ``split`` forbids it. ``[parts.NAME]`` may name a
sub-assembly: it is then read as one part with those settings, as if listed in ``merge``.
A pattern that matches nothing is a warning; a sub-assembly both merged and split, or a part
in two merge groups, is an error.

Integers must fit in 64 bits and numbers must be finite; a tolerance above
``MAX_TOLERANCE_FRACTION`` (10 %) of the model's bounding-box diagonal is refused when the model
is loaded (such a tolerance makes every part touch every other).
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

from asgen.directions import DIRECTIONS, axis_label
from asgen.errors import ModelError, quoted, shortened
from asgen.model.settings import (
    INT64_LIMIT,
    MAX_TOLERANCE_FRACTION,
    UNITS,
    LoadLimits,
    ModelConfig,
    PartConfig,
)
from asgen.vocabulary import KINDS

__all__ = [
    "CONFIG_NAME",
    "MAX_TOLERANCE_FRACTION",
    "UNITS",
    "LoadLimits",
    "ModelConfig",
    "PartConfig",
    "find_config",
    "read_config",
]

CONFIG_NAME = "asgen.toml"
"""File name of the settings file."""

_TOP_KEYS = (
    "units",
    "up",
    "exclude",
    "merge",
    "split",
    "tolerances",
    "tessellation",
    "limits",
    "parts",
    "density",
    "support",
)


def find_config(model_path: str | Path) -> Path | None:
    """Return the ``asgen.toml`` that belongs to a model, or None if there is none.

    Parameters
    ----------
    model_path : str or Path
        A folder of meshes (the file is looked for inside it) or a model file (looked for
        beside it).
    """
    path = Path(model_path)
    folder = path if path.is_dir() else path.parent
    candidate = folder / CONFIG_NAME
    return candidate if candidate.is_file() else None


def read_config(path: str | Path) -> ModelConfig:
    """Read and validate an ``asgen.toml``.

    Parameters
    ----------
    path : str or Path
        The ``.toml`` file itself, or a model (folder or file) whose ``asgen.toml`` is read;
        a model without one gives the empty ``ModelConfig()``.

    Returns
    -------
    ModelConfig
        The validated settings; ``source`` is the file read.

    Raises
    ------
    ModelError
        The file is not valid TOML, has an unknown key, or a value of the wrong type or range.
        The message names the file and the key.

    Examples
    --------
    >>> read_config("no/such/model").units is None
    True
    """
    path = Path(path)
    if path.suffix.lower() != ".toml":
        found = find_config(path)
        if found is None:
            return ModelConfig()
        path = found
    try:
        text = path.read_bytes().decode("utf-8")
    except OSError as exc:
        raise ModelError(f"{path}: cannot read settings file ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise ModelError(f"{path}: settings file is not UTF-8 text") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ModelError(f"{path}: not valid TOML: nested too deep") from None
    except ValueError:  # Python refuses to convert integers of more than 4300 digits
        raise ModelError(f"{path}: not valid TOML: an integer with too many digits") from None
    _check_values(data, str(path))
    return _parse(data, str(path))


def _check_values(data: dict[str, Any], where: str) -> None:
    """Refuse integers beyond 64 bits and NaN or infinite numbers, naming the key."""
    stack: list[tuple[str, Any]] = [("", data)]
    while stack:
        key, value = stack.pop()
        if isinstance(value, dict):
            stack.extend((f"{key}.{k}" if key else k, v) for k, v in value.items())
        elif isinstance(value, list):
            stack.extend((f"{key}[{k}]", v) for k, v in enumerate(value))
        elif isinstance(value, int) and not isinstance(value, bool) and abs(value) >= INT64_LIMIT:
            raise ModelError(f"{where}: {shortened(key)}: the integer is too large (64 bits)")
        elif isinstance(value, float) and not math.isfinite(value):
            raise ModelError(f"{where}: {shortened(key)}: {value} is not a finite number")


def _parse(data: dict[str, Any], where: str) -> ModelConfig:
    _check_keys(data, _TOP_KEYS, "", where)
    units = data.get("units")
    if units is not None:
        text = _string(units, "units", where).strip().lower()
        if text not in UNITS:
            raise ModelError(f"{where}: units {quoted(units)} is not one of {', '.join(UNITS)}")
        units = UNITS[text]
    up = data.get("up")
    if up is not None:
        text = _string(up, "up", where)
        if text.strip().lower() == "auto":
            up = None
        else:
            label = axis_label(text)
            if label is None:
                raise ModelError(
                    f"{where}: up {quoted(up)} is not one of {', '.join(DIRECTIONS)} or 'auto'"
                )
            up = label
    exclude = _patterns(data.get("exclude", []), "exclude", where)
    split = _patterns(data.get("split", []), "split", where)
    merge, merge_groups = _merge(data.get("merge", []), where)

    tol = _table(data.get("tolerances", {}), "tolerances", where)
    _check_keys(tol, ("contact", "penetration", "clearance"), "tolerances.", where)
    contact = _number(tol.get("contact"), "tolerances.contact", where, low=0.0)
    penetration = _number(tol.get("penetration"), "tolerances.penetration", where, low=0.0)
    clearance = _number(tol.get("clearance"), "tolerances.clearance", where, low=0.0)

    tes = _table(data.get("tessellation", {}), "tessellation", where)
    _check_keys(tes, ("linear_deflection", "angular_deflection"), "tessellation.", where)
    linear = _number(
        tes.get("linear_deflection"), "tessellation.linear_deflection", where, low=0.0, strict=True
    )
    angular = _number(
        tes.get("angular_deflection"),
        "tessellation.angular_deflection",
        where,
        low=0.0,
        strict=True,
        high=1.5,
    )

    limits_table = _table(data.get("limits", {}), "limits", where)
    _check_keys(limits_table, ("triangles", "unpacked_megabytes"), "limits.", where)
    default = LoadLimits()
    triangles = _count(limits_table.get("triangles"), "limits.triangles", where)
    megabytes = _count(limits_table.get("unpacked_megabytes"), "limits.unpacked_megabytes", where)
    limits = LoadLimits(
        triangles=default.triangles if triangles is None else triangles,
        unpacked_bytes=default.unpacked_bytes if megabytes is None else megabytes << 20,
    )

    parts = []
    for name, table in _table(data.get("parts", {}), "parts", where).items():
        key = f"parts.{name}"
        table = _table(table, key, where)
        _check_keys(table, ("kind", "end_pieces", "mass", "density"), key + ".", where)
        kind = table.get("kind")
        if kind is not None:
            kind = _string(kind, key + ".kind", where).strip().lower()
            if kind not in KINDS:
                raise ModelError(
                    f"{where}: {shortened(key)}.kind {quoted(table['kind'])} is not one of "
                    f"{', '.join(KINDS)}"
                )
        pieces = tuple(
            s.strip() for s in _string_list(table.get("end_pieces", []), key + ".end_pieces", where)
        )
        if pieces and kind not in (None, "string"):
            raise ModelError(
                f"{where}: {shortened(key)}.end_pieces is only for kind = 'string', "
                f"not {quoted(kind)}"
            )
        shown = shortened(key)
        mass = _number(table.get("mass"), shown + ".mass", where, low=0.0, strict=True)
        part_density = _number(table.get("density"), shown + ".density", where, 0.0, strict=True)
        parts.append(
            PartConfig(name=name, kind=kind, end_pieces=pieces, mass=mass, density=part_density)
        )
    density = _number(data.get("density"), "density", where, low=0.0, strict=True)
    support = _table(data.get("support", {}), "support", where)
    _check_keys(support, ("friction", "margin"), "support.", where)
    friction = _number(support.get("friction"), "support.friction", where, low=0.0)
    margin = _number(support.get("margin"), "support.margin", where, low=0.0)
    if margin is not None and margin >= 0.5:
        raise ModelError(
            f"{where}: support.margin must be below 0.5 (a share of the part's size), "
            f"not {_shown(support['margin'])}"
        )
    return ModelConfig(
        units=units,
        up=up,
        contact_tolerance=contact,
        penetration_tolerance=penetration,
        clearance_limit=clearance,
        linear_deflection=linear,
        angular_deflection=angular,
        exclude=exclude,
        parts=tuple(parts),
        merge=merge,
        merge_groups=merge_groups,
        split=split,
        limits=limits,
        density=density,
        friction=friction,
        margin=margin,
        source=where,
    )


def _patterns(value: Any, key: str, where: str) -> tuple[str, ...]:
    patterns = tuple(_string_list(value, key, where))
    for pattern in patterns:
        if not pattern.strip():
            raise ModelError(f"{where}: {key} has an empty pattern")
    return patterns


def _merge(
    value: Any, where: str
) -> tuple[tuple[str, ...], tuple[tuple[str, tuple[str, ...]], ...]]:
    """``merge``: a list of sub-assembly patterns, or a table of named groups of patterns."""
    if not isinstance(value, dict):
        if isinstance(value, str | list):
            return _patterns(value, "merge", where), ()
        raise ModelError(
            f"{where}: merge must be a list of sub-assembly patterns (merge = ['servo*']) "
            f"or a table of named part groups ([merge] servo = ['servo_*']), not {value!r}"
        )
    groups = []
    for name, patterns in value.items():
        if not name.strip():
            raise ModelError(f"{where}: merge has a group with an empty name")
        key = f"merge.{name}"
        found = _patterns(patterns, key, where)
        if not found:
            raise ModelError(f"{where}: {key} lists no pattern")
        groups.append((name, found))
    return (), tuple(groups)


def _check_keys(table: dict[str, Any], allowed: tuple[str, ...], prefix: str, where: str) -> None:
    for key in table:
        if key not in allowed:
            raise ModelError(
                f"{where}: unknown key {shortened(prefix)}{quoted(key)}; "
                f"expected one of {', '.join(allowed)}"
            )


def _table(value: Any, key: str, where: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        key = shortened(key)
        raise ModelError(f"{where}: {key} must be a table ([{key}]), not {type(value).__name__}")
    return value


def _string(value: Any, key: str, where: str) -> str:
    if not isinstance(value, str):
        raise ModelError(f"{where}: {shortened(key)} must be a string, not {_shown(value)}")
    return value


def _string_list(value: Any, key: str, where: str) -> list[str]:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ModelError(
            f"{where}: {shortened(key)} must be a list of strings, not {_shown(value)}"
        )
    return value


def _shown(value: Any) -> str:
    """Return a value as a message shows it: its repr, shortened."""
    return shortened(repr(value))


def _count(value: Any, key: str, where: str) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or not 0 < value < 2**40:
        raise ModelError(f"{where}: {key} must be a positive integer, not {_shown(value)}")
    return value


def _number(
    value: Any,
    key: str,
    where: str,
    low: float,
    strict: bool = False,
    high: float = math.inf,
) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ModelError(f"{where}: {key} must be a number, not {_shown(value)}")
    if isinstance(value, int) and abs(value) >= INT64_LIMIT:
        raise ModelError(f"{where}: {key}: the integer is too large (64 bits)")
    number = float(value)
    too_low = number <= low if strict else number < low
    if not math.isfinite(number) or too_low or number > high:
        bound = f"> {low:g}" if strict else f">= {low:g}"
        if math.isfinite(high):
            bound += f" and <= {high:g}"
        raise ModelError(f"{where}: {key} must be a finite number {bound}, not {_shown(value)}")
    return number
