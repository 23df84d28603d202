"""Guess a part's kind (rigid, ring, string) from its name, by whole words.

A name is split into lower-case words at every character that is not a letter (``_ - .``,
spaces, digits, ``:`` ...) and at camelCase boundaries: ``"06_TimingBelt-GT2"`` gives
``timing belt gt``. Then the *last* word that says something decides, as the head of an English
compound does: ``timing_belt`` is a ring, but ``belt_pulley``, ``cable_gland``, ``hose_clamp``,
``chain_sprocket`` and ``lead_screw`` are rigid, because ``pulley``, ``gland``, ``clamp``,
``sprocket`` and ``screw`` name rigid things. ``ring`` alone says nothing (a ring gear, a
retaining ring and a bearing ring are rigid); ``o ring``, ``x ring`` and ``quad ring`` say
"ring". Substrings never count: ``bearing``, ``spring`` and ``string`` do not contain the
word ``ring``.

References
----------
Kiyokawa, Takamatsu, Ogasawara, "Assembly Sequences Based on Multiple Criteria Against
Products with Deformable Parts" (the ring-shaped and string-like part classes).
"""

from __future__ import annotations

import re

RING_WORDS: frozenset[str] = frozenset(
    {
        "belt", "belts", "band", "bands", "rubberband", "rubberbands", "rubber", "chain",
        "chains", "oring", "orings", "elastic", "elastics",
    }
)  # fmt: skip
"""Words that make a part ring-shaped (closed loop, deforms to go round other parts)."""

STRING_WORDS: frozenset[str] = frozenset(
    {
        "cable", "cables", "wire", "wires", "wiring", "hose", "hoses", "cord", "cords",
        "harness", "harnesses", "lead", "leads", "rope", "ropes", "string", "strings",
    }
)  # fmt: skip
"""Words that make a part string-like (flexible length between rigid end pieces)."""

RING_PAIRS: frozenset[tuple[str, str]] = frozenset(
    {("o", "ring"), ("o", "rings"), ("x", "ring"), ("x", "rings"), ("quad", "ring")}
)
"""Two-word names of ring-shaped seals (``O-ring``, ``o_ring``, ``ORing``, ``X-ring``)."""

RIGID_WORDS: frozenset[str] = frozenset(
    {
        "gear", "gears", "pulley", "pulleys", "sprocket", "sprockets", "clamp", "clamps",
        "gland", "glands", "guide", "guides", "tensioner", "bracket", "holder", "clip", "clips",
        "screw", "screws", "bolt", "bolts", "nut", "nuts", "shaft", "bearing", "bearings",
        "spring", "springs", "washer", "spacer", "guard", "cover", "housing", "mount", "reel",
        "spool", "drum", "roller", "wheel", "hub", "plug", "socket", "connector", "terminal",
        "duct", "tray", "saw", "tie", "grip", "lug", "gauge",
    }
)  # fmt: skip
"""Head nouns of rigid parts: when one comes after a deformable word, the part is rigid."""

_CAMEL = re.compile(r"[A-Z]+(?=[A-Z][a-z])|[A-Z]?[a-z]+|[A-Z]+")


def split_words(name: str) -> tuple[str, ...]:
    """Split a part name into lower-case words.

    Parameters
    ----------
    name : str
        A part name such as ``"06_belt"`` or ``"MotorCable-2"``.

    Returns
    -------
    tuple of str
        The words, lower case, in order.

    Examples
    --------
    >>> split_words("06_TimingBelt-GT2")
    ('timing', 'belt', 'gt')
    >>> split_words("ORing.3")
    ('o', 'ring')
    """
    return tuple(w.lower() for w in _CAMEL.findall(name))


def classify_kind(name: str) -> str | None:
    """Guess the kind of a part from its name.

    Parameters
    ----------
    name : str
        The part name.

    Returns
    -------
    {"ring", "string"} or None
        The kind the name says, or None when it says nothing (the part is then rigid by
        default).

    References
    ----------
    Kiyokawa et al., section "Extraction of Part Relationships for Deformable Parts" (the
    classes); the word rules are asgen's (module docstring).

    Examples
    --------
    >>> classify_kind("06_belt"), classify_kind("07_bearing"), classify_kind("o-ring")
    ('ring', None, 'ring')
    >>> classify_kind("motor_cable"), classify_kind("cable_gland"), classify_kind("ring_gear")
    ('string', None, None)
    """
    words = split_words(name)
    for k in range(len(words) - 1, -1, -1):
        word = words[k]
        if k > 0 and (words[k - 1], word) in RING_PAIRS:
            return "ring"
        if word in RIGID_WORDS:
            return None
        if word in RING_WORDS:
            return "ring"
        if word in STRING_WORDS:
            return "string"
    return None
