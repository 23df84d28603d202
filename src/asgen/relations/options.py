"""Options of the relations computation: tolerances, sampling, thresholds."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from asgen.directions import MODEL_AXES, axis_label
from asgen.errors import ModelError
from asgen.model.settings import MAX_TOLERANCE_FRACTION, ModelConfig

if TYPE_CHECKING:
    from asgen.model.assembly import Assembly


#: Default contact tolerance as a fraction of the assembly's bounding-box diagonal.
CONTACT_FRACTION = 5e-4
#: Default penetration tolerance as a fraction of the assembly's bounding-box diagonal.
PENETRATION_FRACTION = 4e-4
#: Default largest overlap in the assembled pose that is still read as a contact, as a fraction.
OVERLAP_FRACTION = 1e-2
#: Default clearance limit (see ``RelationOptions.clearance_limit``), as a fraction.
CLEARANCE_FRACTION = 1e-2
#: Default sample spacing on part surfaces, as a fraction of the diagonal.
SPACING_FRACTION = 1 / 300
#: The default spacing is widened so that all parts together get at most this many samples.
SAMPLE_BUDGET = 200_000
#: A given spacing may ask for at most this many times ``SAMPLE_BUDGET`` samples.
SAMPLE_BUDGET_FACTOR = 50

#: The ``asgen.toml`` keys of the options it can set (``RelationOptions.from_config``).
_CONFIG_KEYS = {
    "contact_tolerance": "tolerances.contact",
    "penetration_tolerance": "tolerances.penetration",
    "clearance_limit": "tolerances.clearance",
}
#: Largest length option (tolerances, overlap limit, spacing), as a fraction of the diagonal.
MAX_LENGTH_FRACTION = MAX_TOLERANCE_FRACTION


@dataclass(frozen=True, slots=True)
class RingSearchOptions:
    """How far and how finely ring-shaped parts are scaled.

    Parameters
    ----------
    max_strain : float
        Largest relative change of size tried, both ways (0.3: factors 0.7 to 1.3).
    step : float
        Coarse step of the search.
    resolution : float
        The adopted factor is within this of the smallest passing one.

    Examples
    --------
    >>> RingSearchOptions().max_strain
    0.3
    """

    max_strain: float = 0.3
    step: float = 0.1
    resolution: float = 0.0025

    def __post_init__(self) -> None:
        if not 0 < self.max_strain < 1:
            raise ModelError(f"ring search: max_strain must lie in (0, 1), got {self.max_strain}")
        if not 0 < self.resolution <= self.step <= self.max_strain:
            raise ModelError(
                "ring search: need 0 < resolution <= step <= max_strain, got "
                f"resolution={self.resolution}, step={self.step}, max_strain={self.max_strain}"
            )


@dataclass(frozen=True, slots=True)
class RelationOptions:
    """How relations are computed. Lengths are in model units; None means "from the model".

    Every setting of the relations is declared here once. The model's ``asgen.toml``
    (``Assembly.config``) fills the fields left None (``RelationOptions.from_config``, which
    ``options_of`` applies: given options, then the file, then the defaults), and the lengths
    still None are resolved against the model by ``assembly_tolerances``.

    Parameters
    ----------
    contact_tolerance : float or None
        Two surfaces closer than this are in contact. Default ``5e-4`` of the assembly's
        bounding-box diagonal, chosen to fall between fits drawn as touching and real gaps
        (docs/design.md, "Default tolerances and the WRS gaps").
    penetration_tolerance : float or None
        A motion that pushes a part into another by less than this is allowed (sliding
        along a contact). Default ``4e-4`` of the diagonal, above the meshing error of
        curved fits.
    overlap_limit : float or None
        Deepest overlap in the assembled pose that is read as "in contact" (placement
        errors, press fits, threads drawn at nominal size). Default ``1e-2`` of the diagonal.
    clearance_limit : float or None
        The clearance-fit rule: a pair at most this far apart, not already an insertion,
        that the sweeps block across an axis and let go along it, is an insertion when its
        contact found with this length as the tolerance says so; it is then in contact,
        with centroid, ``cfree`` and ``C`` from that clearance patch (a pin in a clearance
        hole gets C = 8). Pairs merely near each other stay apart. Default ``1e-2`` of the
        diagonal; 0 switches the rule off (docs/design.md, "Insertions and clearance fits").
    up : str or None
        The model axis that points up (``"+y"``); None: found from the shape (the stable
        pose with the widest bottom face, ``frame.choose_up``).
    sample_spacing : float or None
        Mean distance between the surface samples used for contacts and sweeps (spread by
        area, however the parts are cut into triangles) and between the samples along
        their sharp edges. Default ``1/300`` of the diagonal, widened where the parts' total
        area would need more than ``SAMPLE_BUDGET`` samples (docs/design.md, "Preparing the
        parts").
    angle_tolerance : float
        Degrees. A contact normal blocks a motion only if the motion points into the
        other part by more than this angle, so that a 32-facet (and a 16-facet) cylinder
        counts as round: a pin may rotate about its own axis. Default 12.
    seed : int
        Seed of the surface sampling (the result is the same for the same seed).
    ring_search : RingSearchOptions or None
        How ring-shaped parts are scaled (``asgen.relations.rings``); None for its
        defaults.

    Examples
    --------
    >>> RelationOptions(contact_tolerance=0.1).contact_tolerance
    0.1
    >>> RelationOptions(up="y").up
    '+y'
    """

    contact_tolerance: float | None = None
    penetration_tolerance: float | None = None
    overlap_limit: float | None = None
    clearance_limit: float | None = None
    up: str | None = None
    sample_spacing: float | None = None
    angle_tolerance: float = 12.0
    seed: int = 0
    ring_search: RingSearchOptions | None = None

    def __post_init__(self) -> None:
        for name in (
            "contact_tolerance",
            "penetration_tolerance",
            "overlap_limit",
            "clearance_limit",
            "sample_spacing",
        ):
            value = getattr(self, name)
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ModelError(f"relation option {name} must be a number, got {value!r}")
            if not math.isfinite(value) or value < 0 or (name == "sample_spacing" and value == 0):
                raise ModelError(
                    f"relation option {name} must be a finite positive length, got {value!r}"
                )
            object.__setattr__(self, name, float(value))
        if self.up is not None:
            up = axis_label(self.up) if isinstance(self.up, str) else None
            if up is None:
                raise ModelError(
                    f"relation option up must be one of {', '.join(MODEL_AXES)}, got {self.up!r}"
                )
            object.__setattr__(self, "up", up)
        if not 0.0 <= float(self.angle_tolerance) < 45.0:
            raise ModelError(
                f"relation option angle_tolerance must lie in [0, 45) degrees, "
                f"got {self.angle_tolerance!r}"
            )
        if self.ring_search is not None and not isinstance(self.ring_search, RingSearchOptions):
            raise ModelError(
                f"relation option ring_search must be a RingSearchOptions, got {self.ring_search!r}"
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ModelError(
                f"relation option seed must be a non-negative integer, got {self.seed!r}"
            )

    @classmethod
    def from_config(cls, config: ModelConfig, **given: Any) -> RelationOptions:
        """Return the options an ``asgen.toml`` sets, with the ``given`` ones on top.

        Parameters
        ----------
        config : ModelConfig
            The model's settings: its up axis and ``[tolerances]`` contact, penetration
            and clearance.
        **given
            Options by field name (the command line's flags); a None one leaves the
            settings' value, so the order is: given, then ``asgen.toml``, then the default.

        Examples
        --------
        >>> config = ModelConfig(up="+y", contact_tolerance=0.2)
        >>> options = RelationOptions.from_config(config, contact_tolerance=0.1, up=None)
        >>> options.up, options.contact_tolerance, options.penetration_tolerance
        ('+y', 0.1, None)
        """
        unknown = sorted(set(given) - set(cls.__dataclass_fields__))
        if unknown:
            raise ModelError(f"no relation option {', '.join(unknown)}")
        read = cls(
            up=config.up,
            contact_tolerance=config.contact_tolerance,
            penetration_tolerance=config.penetration_tolerance,
            clearance_limit=config.clearance_limit,
        )
        return dataclasses.replace(read, **{k: v for k, v in given.items() if v is not None})


@dataclass(frozen=True, slots=True)
class Tolerances:
    """The resolved lengths of one computation, in model units.

    Parameters
    ----------
    contact, penetration, overlap_limit, spacing : float
        See ``RelationOptions``.
    clearance : float
        The clearance limit (``RelationOptions.clearance_limit``), at least ``contact``
        (or 0: no clearance fits).
    sin_angle : float
        Sine of the angle tolerance.
    """

    contact: float
    penetration: float
    overlap_limit: float
    spacing: float
    sin_angle: float
    clearance: float = 0.0


def options_of(assembly: Assembly, options: RelationOptions | None = None) -> RelationOptions:
    """Return the options of ``assembly``'s relations: ``options`` over its ``asgen.toml``.

    Every field of ``options`` that is not None wins; the up axis and tolerances it leaves
    None come from ``assembly.config`` (``RelationOptions.from_config``), and what that
    leaves None is resolved by ``assembly_tolerances``.

    Examples
    --------
    >>> import trimesh
    >>> from asgen.model import Assembly, ModelConfig, Part
    >>> assembly = Assembly((Part("a", trimesh.creation.box()),), config=ModelConfig(up="-y"))
    >>> options_of(assembly).up, options_of(assembly, RelationOptions(up="+x")).up
    ('-y', '+x')
    """
    given = (
        {}
        if options is None
        else {f.name: getattr(options, f.name) for f in dataclasses.fields(options)}
    )
    return RelationOptions.from_config(assembly.config, **given)


def assembly_tolerances(assembly: Assembly, options: RelationOptions) -> Tolerances:
    """Turn options into lengths for ``assembly``: each given one, else its default.

    The defaults are fractions of the assembly's bounding-box diagonal; the default sample
    spacing is widened so that the parts' total surface area needs at most
    ``SAMPLE_BUDGET`` samples.

    Raises
    ------
    ModelError
        A given length is more than ``MAX_LENGTH_FRACTION`` of the diagonal (every part would
        touch every other; the message names the option, or the file and key of a setting
        from ``asgen.toml``), or a given sample spacing would ask
        for more than ``SAMPLE_BUDGET_FACTOR * SAMPLE_BUDGET`` samples.
    """
    scale = assembly.scale()
    area = float(sum(p.mesh.area for p in assembly.parts))
    if not math.isfinite(scale) or scale <= 0:
        raise ModelError(f"assembly has a degenerate size ({scale!r}); cannot set tolerances")

    def pick(name: str, default: float) -> float:
        value = getattr(options, name)
        if value is None:
            return default
        if value > MAX_LENGTH_FRACTION * scale:
            key = _CONFIG_KEYS.get(name)
            config = assembly.config
            source = f"relation option {name}"
            if key is not None and getattr(config, name) == value:  # the model's own setting
                source = f"{config.source or 'asgen.toml'}: {key}"
            raise ModelError(
                f"{source} = {value:g} is more than {MAX_LENGTH_FRACTION:.0%} of the model's "
                f"diagonal ({scale:.4g}): a length that large makes every part touch every "
                "other; give a smaller one"
            )
        return float(value)

    contact = pick("contact_tolerance", CONTACT_FRACTION * scale)
    clearance = pick("clearance_limit", CLEARANCE_FRACTION * scale)
    spacing = pick(
        "sample_spacing", max(SPACING_FRACTION * scale, math.sqrt(max(area, 0.0) / SAMPLE_BUDGET))
    )
    samples = max(area, 0.0) / spacing / spacing
    if samples > SAMPLE_BUDGET_FACTOR * SAMPLE_BUDGET:
        raise ModelError(
            f"relation option sample_spacing = {spacing:g} asks for about {samples:.3g} surface "
            f"samples, more than {SAMPLE_BUDGET_FACTOR * SAMPLE_BUDGET:,}; give a larger one"
        )
    return Tolerances(
        contact=contact,
        penetration=pick("penetration_tolerance", PENETRATION_FRACTION * scale),
        overlap_limit=pick("overlap_limit", OVERLAP_FRACTION * scale),
        spacing=spacing,
        sin_angle=math.sin(math.radians(options.angle_tolerance)),
        clearance=max(clearance, contact) if clearance > 0 else 0.0,
    )
