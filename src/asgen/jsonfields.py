"""Strict JSON for asgen's files: one reader, one message style, never NaN on either side.

``load_json`` parses the text of a file as strict JSON (RFC 8259): not UTF-8, ``NaN`` and
``Infinity`` (which Python's ``json`` accepts by default), numbers that overflow a float,
integers of more than ``MAX_INT_DIGITS`` digits and nesting too deep to parse are errors that
name the file and, where the document could be parsed, the field. ``Fields`` reads typed values
out of the parsed document, every failure one line ``FILE: FIELD: what is wrong``, with fields
written as paths (``plans[0].steps[2].vector``, ``free["+x"][3]``). ``dumps_json`` refuses to
write a non-finite number and names its field.

Examples
--------
>>> from asgen.errors import PlanError
>>> data = load_json('{"a": [1, 2.5]}', PlanError, "x.json")
>>> Fields(PlanError, "x.json").number(data["a"], 1, "a")
2.5
>>> load_json('{"a": [1, NaN]}', PlanError, "x.json")
Traceback (most recent call last):
...
asgen.errors.PlanError: x.json: a[1]: NaN is not a JSON number (strict JSON has no NaN or Infinity)
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterator
from typing import Any, NoReturn

from asgen.errors import AsgenError

MAX_INT_DIGITS = 19
"""Longest integer (in digits) a file may hold: every integer asgen reads fits in 64 bits."""

INT64 = (-(2**63), 2**63 - 1)
"""The range of integers asgen stores (numpy ``int64``)."""

_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_MISSING: Any = object()


class _Refused:
    """A value the JSON parser accepted but asgen does not: NaN, Infinity, a huge integer."""

    __slots__ = ("what",)

    def __init__(self, what: str) -> None:
        self.what = what


_BIG = 10**MAX_INT_DIGITS
"""The smallest magnitude with more than ``MAX_INT_DIGITS`` digits."""


def _parse_int(text: str) -> int | _Refused:
    digits = len(text.lstrip("-"))
    if digits > MAX_INT_DIGITS:
        return _Refused(f"an integer of {digits} digits is too large")
    return int(text)


def _parse_constant(text: str) -> _Refused:
    return _Refused(f"{text} is not a JSON number (strict JSON has no NaN or Infinity)")


def join(where: str, key: str | int) -> str:
    """Return the path of ``key`` inside the field ``where``.

    Examples
    --------
    >>> join("", "plans"), join("plans", 0), join("free", "+x"), join("a", "b")
    ('plans', 'plans[0]', 'free["+x"]', 'a.b')
    """
    if isinstance(key, int):
        return f"{where}[{key}]"
    if not _IDENTIFIER.match(key):
        return f"{where}[{json.dumps(key)}]"
    return f"{where}.{key}" if where else key


def _refusal(value: Any) -> str | None:
    """Return what is wrong with a scalar asgen does not read or write, or None."""
    if isinstance(value, _Refused):
        return value.what
    if isinstance(value, float) and not math.isfinite(value):
        return f"{value!r} is not a finite number"
    if isinstance(value, int) and not isinstance(value, bool) and not -_BIG < value < _BIG:
        return f"an integer of {len(str(abs(value)))} digits is too large"
    return None


def _children(value: dict[Any, Any] | list[Any]) -> Iterator[tuple[str | int, Any]]:
    if isinstance(value, dict):
        return ((str(k), v) for k, v in value.items())
    return enumerate(value)


def _first_bad(data: Any) -> tuple[str, str] | None:
    """Return ``(path, what)`` of the first refused value in document order, or None.

    Depth first without recursion; a path is built only for a container entered or the value
    refused, so the common scalars (finite numbers, small integers, strings) cost a type test.
    """
    what = _refusal(data)
    if what is not None:
        return "", what
    if not isinstance(data, dict | list):
        return None
    stack = [("", _children(data))]
    while stack:
        where, children = stack[-1]
        for key, value in children:
            kind = type(value)
            if kind is str or value is None or kind is bool:
                continue
            if kind is int and -_BIG < value < _BIG:
                continue
            if kind is float and math.isfinite(value):
                continue
            what = _refusal(value)
            if what is not None:
                return join(where, key), what
            if isinstance(value, dict | list):
                stack.append((join(where, key), _children(value)))
                break
        else:
            stack.pop()
    return None


def load_json(text: str | bytes, error: type[AsgenError], source: str) -> Any:
    """Parse strict JSON text (or UTF-8 bytes, a leading byte-order mark allowed).

    Parameters
    ----------
    text : str or bytes
        The file's content.
    error : type of AsgenError
        The error to raise (``RelationsError``, ``PlanError``).
    source : str
        The file, for messages.

    Raises
    ------
    AsgenError
        Of type ``error``: not UTF-8, not JSON, nested too deep, or a field holding NaN,
        Infinity, a number beyond a float or an integer of more than ``MAX_INT_DIGITS`` digits.
    """
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise error(f"{source}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    text = text.removeprefix("\ufeff")
    try:
        data = _loads(text)
    except json.JSONDecodeError as exc:
        raise error(f"{source}: not JSON ({exc.msg} at line {exc.lineno})") from None
    except RecursionError:
        raise error(f"{source}: not usable JSON (nested too deep)") from None
    bad = _first_bad(data)
    if bad is not None:
        where, what = bad
        raise error(f"{source}: {where or 'top level'}: {what}")
    return data


def _loads(text: str) -> Any:
    """``json.loads`` with NaN and Infinity refused and no integer beyond Python's limit.

    Integers are parsed by ``json``'s own C code (``_first_bad`` then refuses the long ones);
    only a text with an integer past Python's digit limit for ``int`` (4300 digits, a
    ``ValueError``) is parsed again with every integer checked before conversion.
    """
    try:
        return json.loads(text, parse_constant=_parse_constant)
    except json.JSONDecodeError:
        raise
    except ValueError:
        return json.loads(text, parse_int=_parse_int, parse_constant=_parse_constant)


def dumps_json(data: Any, error: type[AsgenError], what: str, **options: Any) -> str:
    """Return ``json.dumps(data)`` with ``allow_nan=False``; a non-finite number is an error.

    Parameters
    ----------
    data : object
        The document.
    error : type of AsgenError
        The error to raise.
    what : str
        What is written, for the message (``"relations.json"``).
    **options
        Passed to ``json.dumps`` (``indent``, ``ensure_ascii``).

    Examples
    --------
    >>> from asgen.errors import PlanError
    >>> dumps_json({"ratio": float("nan")}, PlanError, "plan.json")
    Traceback (most recent call last):
    ...
    asgen.errors.PlanError: cannot write plan.json: ratio: nan is not a finite number
    """
    bad = _first_bad(data)
    if bad is not None:
        raise error(f"cannot write {what}: {bad[0] or 'top level'}: {bad[1]}")
    return json.dumps(data, allow_nan=False, **options)


def dumps_compact(data: Any, error: type[AsgenError], what: str, indent: int = 1) -> str:
    """``dumps_json`` with ``indent``, each list of numbers written on one line.

    Coordinates (``[x, y, z]``) and matrix rows then take one line each instead of one line
    per number. Strings are written as ``json.dumps`` writes them.

    Examples
    --------
    >>> from asgen.errors import PlanError
    >>> print(dumps_compact({"a": [[1, 2.5], [3, 4]], "b": ["x"]}, PlanError, "x.json"))
    {
     "a": [
      [1, 2.5],
      [3, 4]
     ],
     "b": [
      "x"
     ]
    }
    """
    bad = _first_bad(data)
    if bad is not None:
        raise error(f"cannot write {what}: {bad[0] or 'top level'}: {bad[1]}")

    def plain(value: Any) -> bool:
        return isinstance(value, int | float) and not isinstance(value, bool)

    def dump(value: Any, level: int) -> str:
        if isinstance(value, dict | list) and value:
            pad = "\n" + " " * (indent * (level + 1))
            if isinstance(value, list):
                if all(plain(v) for v in value):
                    return json.dumps(value, allow_nan=False)
                items = [dump(v, level + 1) for v in value]
                brackets = "[]"
            else:
                items = [json.dumps(str(k)) + ": " + dump(v, level + 1) for k, v in value.items()]
                brackets = "{}"
            close = "\n" + " " * (indent * level)
            return brackets[0] + pad + ("," + pad).join(items) + close + brackets[1]
        return json.dumps(value, allow_nan=False)

    return dump(data, 0)


class Fields:
    """Typed reads from a parsed JSON document; every failure is one error naming the field.

    Parameters
    ----------
    error : type of AsgenError
        The error to raise.
    source : str
        The file, the first part of every message.
    """

    def __init__(self, error: type[AsgenError], source: str) -> None:
        self.error = error
        self.source = source

    def fail(self, where: str, what: str) -> AsgenError:
        """Return the error ``SOURCE: WHERE: WHAT`` (to be raised by the caller)."""
        return self.error(f"{self.source}: {where or 'top level'}: {what}")

    def _lookup(self, data: Any, key: str | int, where: str) -> tuple[str, Any]:
        """Return the path and value of ``data[key]``, or ``_MISSING`` when it is absent."""
        path = join(where, key)
        if isinstance(key, int):
            if not isinstance(data, list):
                raise self.fail(where, f"expected a list, got {_kind_of(data)}")
            return path, data[key] if 0 <= key < len(data) else _MISSING
        if not isinstance(data, dict):
            raise self.fail(where, f"expected an object, got {_kind_of(data)}")
        return path, data.get(key, _MISSING)

    def get(
        self,
        data: Any,
        key: str | int,
        where: str,
        kind: type | tuple[type, ...],
        default: Any = _MISSING,
    ) -> Any:
        """Return ``data[key]``, which must be of ``kind`` (``float`` accepts integers too).

        ``default`` is returned when the key is absent (a present key must have the kind).
        Booleans are never integers or numbers here.
        """
        path, value = self._lookup(data, key, where)
        if value is _MISSING:
            if default is _MISSING:
                raise self.fail(path, "missing")
            return default
        kinds = kind if isinstance(kind, tuple) else (kind,)
        if float in kinds:
            kinds = (*kinds, int)
        if (isinstance(value, bool) and bool not in kinds) or not isinstance(value, kinds):
            raise self.fail(path, f"expected {_kind_name(kinds)}, got {_kind_of(value)}")
        return value

    def string(self, data: Any, key: str | int, where: str, default: Any = _MISSING) -> str:
        """Return a string field."""
        return str(self.get(data, key, where, str, default))

    def integer(
        self,
        data: Any,
        key: str | int,
        where: str,
        low: int = INT64[0],
        high: int = INT64[1],
        default: Any = _MISSING,
    ) -> int:
        """Return an integer field in ``low..high`` (within 64 bits by default)."""
        value = self.get(data, key, where, int, default)
        if default is not _MISSING and value is default:
            return int(default)
        if not low <= value <= high:
            raise self.fail(join(where, key), f"{value} is outside {low}..{high}")
        return int(value)

    def number(
        self,
        data: Any,
        key: str | int,
        where: str,
        low: float = -math.inf,
        high: float = math.inf,
        default: Any = _MISSING,
    ) -> float:
        """Return a finite number field in ``[low, high]``."""
        value = self.get(data, key, where, float, default)
        if default is not _MISSING and value is default:
            return float(default)
        number = float(value)
        if not math.isfinite(number) or not low <= number <= high:
            raise self.fail(join(where, key), f"{value!r} is outside [{low:g}, {high:g}]")
        return number

    def numbers(
        self, data: Any, key: str | int, where: str, length: int | None = None
    ) -> list[float]:
        """Return a list of finite numbers (of ``length`` items, if given)."""
        values = self.get(data, key, where, list)
        path = join(where, key)
        for k in range(len(values)):
            self.number(values, k, path)
        if length is not None and len(values) != length:
            raise self.fail(path, f"expected {length} numbers, got {len(values)}")
        return [float(v) for v in values]

    def missing(self, where: str) -> NoReturn:
        """Raise the error for a required field that is absent."""
        raise self.fail(where, "missing")


def _kind_of(value: Any) -> str:
    if value is None:
        return "null"
    return {
        bool: "true or false",
        int: "an integer",
        float: "a number",
        str: "a string",
        list: "a list",
        dict: "an object",
    }.get(type(value), type(value).__name__)


def _kind_name(kinds: tuple[type, ...]) -> str:
    names = {
        dict: "an object",
        list: "a list",
        str: "a string",
        bool: "true or false",
        int: "an integer",
        float: "a number",
        type(None): "null",
    }
    if float in kinds:
        kinds = tuple(k for k in kinds if k is not int)
    return " or ".join(names.get(k, k.__name__) for k in kinds)
