"""How the planner searches: ``PlanOptions``, asgen's defaults and the paper's GA."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from asgen.errors import PlanError
from asgen.relations.values import Relations

MODES: tuple[str, ...] = ("asgen", "paper", "custom")

_PAPER: dict[str, Any] = {
    "connected": False,
    "best_directions": False,
    "initial_samples": 0,
    "repair": False,
    "local_search": False,
    "merge_exact": False,
    "tie_breaks": False,
    "holds": False,
}
"""The fields that ``PlanOptions.paper`` sets: every extension of asgen off."""

EXTENSION_SWITCHES = tuple(name for name, off in _PAPER.items() if off is False)
"""The extensions that are on/off switches (all of ``_PAPER`` but the wide start's size)."""


INITIAL_PAIRS = 2000 * 33 * 33
"""Bound on ``initial_samples * n**2`` (step pairs evaluated for a run's start): the wide start
costs about as much as 2000 chromosomes of the paper's 33 parts, whatever the size."""

_INT_MAX = 2**63 - 1  # integers are stored and written as int64
_START_BYTES = 80  # per gene (chromosome x part) of the interference-guided start
_GENERATION_BYTES = 200  # per gene of the population, parents and offspring merged
_KEPT_BYTES = 60  # per gene of each run's final population, kept and merged for the front
_HISTORY_BYTES = 32  # per generation and run
_MEMORY_BASE = 128 << 20  # chunked pair gathers, exact front, history


@dataclass(frozen=True, slots=True)
class PlanOptions:
    """How the planner searches; the defaults are asgen's.

    The GA parameters default to the paper's (population ``n``, 100 generations, 10 runs, its
    operator rates: Table "GA parameters used in our experiments"), and every extension of
    asgen is on (the connected rule, best directions, the wider start, repair, local search,
    the exact merge, the survival tie-breaks, holds); ``PlanOptions.paper()`` switches the
    extensions off.

    Parameters
    ----------
    population : int or None
        Chromosomes per generation; None means the number of parts ``n`` (the paper's
        ``eta``). At least 4.
    generations : int
        Generation updates per run (the paper: 100). 0 keeps the initial population.
    runs : int
        Independent runs, seeded ``seed, seed + 1, ...`` (the paper: 10).
    seed : int
        Seed of the first run.
    connected : bool
        Require every part after the first to touch a part placed before it (asgen's
        default); False gives the paper's rule (Smith's free-direction test only).
    best_directions : bool
        Before evaluation, give every chromosome (initial and offspring) the directions with
        the fewest changes that keep its order feasible (``fitness.fewest_changes``; exact
        for a fixed order, written back into the chromosome). asgen's extension: the GA then
        searches orders and never loses Fitness 1 to a needless direction change. False
        evaluates the direction genes as the operators left them (the paper's GA).
    initial_samples : int or None
        The initial population of each run is the ``population`` best, by rank and
        crowding, of this many interference-guided chromosomes (at least ``population``,
        at most ``INITIAL_PAIRS // n**2``: 18 000 at 11 parts, 2000 at 33, 201 at 104).
        None: 2000 under the connected rule, 20 000 under the paper's rule, whose wider
        space (parts may float) needs more to find the whole front at 10-16 parts, and
        whose chromosomes cost less to build (no spanning tree; both measured in
        ``benchmarks/bench_planning.py``). asgen's extension: a wider start finds the far
        ends of the front that a start of ``population`` chromosomes misses; 0 gives the
        paper's start.
    repair : bool
        Map every offspring whose order is infeasible to a nearby feasible one before it
        is evaluated (``population.repair``: rebuilt by reverse disassembly from its first
        infeasible step). asgen's extension: on large products almost every offspring of
        the operators is infeasible, and an infeasible chromosome scores (n/2, 0).
    repair_window : int or None
        The longest stretch of steps a repair rebuilds (None: any). The cost of a repair
        grows with it; a cut-and-paste that moves a short block usually needs a few steps,
        a break-and-join up to ``n``.
    crossover_rate, mutation_rate, cut_paste_rate, break_join_rate : float
        Probability that an offspring comes from each operator (the paper: 0.2, 0.1, 0.35,
        0.35). Non-negative, summing to 1.
    exact_max_parts : int or None
        Compute the exact Pareto front (dynamic programming) when ``n`` is at most this,
        merge it into the result and report the GA's share of its hypervolume. None means
        automatic: ``asgen.planning.exact.exact_is_affordable`` (at most ``EXACT_MAX_PARTS``
        parts, or few enough feasible sub-assemblies); 0 switches it off.
    local_search : bool
        After the GA, apply every single-part move and every direction change (and, with
        ``best_directions``, every move with the moved part's best free direction) to each
        front plan, keeping the moves that dominate it, until no front plan has a
        dominating neighbour (``local_search.improve``). asgen's extension: it makes the
        paper's neighbourhood check a guarantee.
    merge_exact : bool
        Merge the exact front's plans into the result (where computed). False keeps the
        exact front as the yardstick only.
    tie_breaks : bool
        In survival, distinct chromosomes go before repeats, and among chromosomes of equal
        rank and crowding those with more steps from above (-z) go first. asgen's
        extension; False ranks by rank and crowding only, ties at random (NSGA-II as the
        paper uses it).
    precedence : bool
        Apply the relations' precedence (a ring such as a belt goes on after the parts it
        wraps; asgen's addition to the paper). False plans as if there were none.
    neighbourhood : bool
        Run the neighbourhood check (every single-part move) of the best plan.
    alternatives : bool
        Keep every distinct sequence on the front (often several per point). By default
        the front has one plan per point: the one with the most steps from above (-z).
    holds : bool
        Minimise, as a third objective, the steps that need a hold or fixture under gravity
        (``asgen.planning.holds``), where the relations have support data (computed from a
        model; not in hand-made relations or older files, for which the planner says it
        counts none). asgen's extension; off in paper mode.

    Examples
    --------
    >>> PlanOptions().rates
    (0.2, 0.1, 0.35, 0.35)
    >>> PlanOptions(population=8).population_for(33)
    8
    >>> PlanOptions(runs=0)
    Traceback (most recent call last):
    ...
    asgen.errors.PlanError: runs must be at least 1, got 0
    >>> PlanOptions().mode, PlanOptions.paper().mode, PlanOptions(connected=False).mode
    ('asgen', 'paper', 'custom')

    References
    ----------
    Kiyokawa et al., "Assembly Sequences Based on Multiple Criteria Against Products with
    Deformable Parts", Table "GA parameters used in our experiments".
    """

    population: int | None = None
    generations: int = 100
    runs: int = 10
    seed: int = 0
    connected: bool = True
    best_directions: bool = True
    initial_samples: int | None = None
    crossover_rate: float = 0.2
    mutation_rate: float = 0.1
    cut_paste_rate: float = 0.35
    break_join_rate: float = 0.35
    exact_max_parts: int | None = None
    repair: bool = True
    repair_window: int | None = 16
    local_search: bool = True
    merge_exact: bool = True
    tie_breaks: bool = True
    precedence: bool = True
    neighbourhood: bool = True
    alternatives: bool = False
    holds: bool = True

    def __post_init__(self) -> None:
        if self.population is not None and (
            not isinstance(self.population, int) or self.population < 4
        ):
            raise PlanError(f"population must be None or an integer >= 4, got {self.population!r}")
        checks = (
            ("generations", 0),
            ("runs", 1),
            ("exact_max_parts", 0),
            ("initial_samples", 0),
            ("repair_window", 1),
        )
        for name, low in checks:
            value = getattr(self, name)
            if value is None and name in ("exact_max_parts", "repair_window", "initial_samples"):
                continue
            if not isinstance(value, int) or isinstance(value, bool) or value < low:
                raise PlanError(f"{name} must be at least {low}, got {value!r}")
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise PlanError(f"seed must be a non-negative integer, got {self.seed!r}")
        for name in ("population", "generations", "runs", "exact_max_parts", "initial_samples"):
            value = getattr(self, name)
            if value is not None and value > _INT_MAX:
                raise PlanError(f"{name} must be at most {_INT_MAX} (64 bits), got {value}")
        if self.seed + self.runs - 1 > _INT_MAX:
            raise PlanError(
                f"seed must be at most {_INT_MAX} - runs + 1 (64 bits, one seed a run), "
                f"got {self.seed}"
            )
        rates = self.rates
        if any(not np.isfinite(r) or r < 0 for r in rates):
            raise PlanError(f"operator rates must be non-negative, got {rates}")
        if abs(sum(rates) - 1.0) > 1e-9:
            raise PlanError(f"operator rates must sum to 1, got {rates} (sum {sum(rates):g})")
        for name in (
            "connected",
            "best_directions",
            "repair",
            "local_search",
            "merge_exact",
            "tie_breaks",
            "precedence",
            "neighbourhood",
            "alternatives",
            "holds",
        ):
            if not isinstance(getattr(self, name), bool):
                raise PlanError(f"{name} must be true or false, got {getattr(self, name)!r}")

    @classmethod
    def paper(cls, **overrides: Any) -> PlanOptions:
        """Return the paper's GA: every asgen extension off (``overrides`` set the rest).

        Connected rule, best directions, the wider start, repair, local search, the exact
        merge, the survival tie-breaks and holds are off; what remains is the paper's NSGA-II
        with the interference-guided start (reverse disassembly) and the ring precedence
        (``precedence``, asgen's addition, which has its own switch).

        Examples
        --------
        >>> options = PlanOptions.paper(seed=3)
        >>> options.connected, options.initial_samples, options.seed, options.precedence
        (False, 0, 3, True)
        """
        return cls(**{**_PAPER, **overrides})

    @property
    def mode(self) -> str:
        """``"paper"`` (every extension off), ``"asgen"`` (every extension on) or ``"custom"``."""
        if all(getattr(self, name) == value for name, value in _PAPER.items()):
            return "paper"
        defaults = PlanOptions()
        if all(getattr(self, name) == getattr(defaults, name) for name in _PAPER):
            return "asgen"
        return "custom"

    @property
    def rates(self) -> tuple[float, float, float, float]:
        """Operator rates in the order crossover, mutation, cut-and-paste, break-and-join."""
        return (self.crossover_rate, self.mutation_rate, self.cut_paste_rate, self.break_join_rate)

    def relations_for(self, relations: Relations) -> Relations:
        """Return the relations as planned (without precedence when ``precedence`` is off)."""
        if self.precedence or not relations.precedence.any():
            return relations
        n = relations.n
        return replace(relations, precedence=np.zeros((n, n), bool), precedence_why=())

    def population_for(self, n: int) -> int:
        """Return the population size for ``n`` parts (``n`` when unset, at least 4)."""
        return self.population if self.population is not None else max(n, 4)

    def memory_for(self, n: int) -> int:
        """Estimate the planner's peak memory in bytes for ``n`` parts.

        The arrays of one run grow with chromosomes times parts ("genes"): the
        interference-guided start with ``initial_samples`` (about 80 bytes a gene), the
        generations with twice the population while parents and offspring are merged (about
        200 bytes a gene); the final population of every run is kept and merged with the
        others for the front (about 60 bytes a gene and run), the history takes 32 bytes a
        generation and run; the pair gathers are chunked and the exact front is bounded,
        together under ``_MEMORY_BASE``.
        ``benchmarks/bench_memory.py`` prints this estimate beside the measured peak.

        Examples
        --------
        >>> PlanOptions(population=5_000_000).memory_for(16) > 8 * 2**30
        True
        """
        p = self.population_for(n)
        start = _START_BYTES * self.samples_for(n) * n
        generations = _GENERATION_BYTES * p * n if self.generations else 0
        kept = _KEPT_BYTES * p * n * self.runs
        history = _HISTORY_BYTES * (self.generations + 1) * self.runs
        return int(max(start, generations) + kept + history + _MEMORY_BASE)

    def samples_for(self, n: int) -> int:
        """Return the chromosomes drawn for each run's start (``initial_samples``, bounded).

        Examples
        --------
        >>> PlanOptions().samples_for(33), PlanOptions().samples_for(104)
        (2000, 201)
        >>> PlanOptions().samples_for(11), PlanOptions(connected=False).samples_for(11)
        (2000, 18000)
        >>> PlanOptions(initial_samples=0).samples_for(33)
        33
        """
        p = self.population_for(n)
        wanted = self.initial_samples
        if wanted is None:
            wanted = 2000 if self.connected else 20000
        return max(p, min(wanted, INITIAL_PAIRS // max(n * n, 1)))

    def to_dict(self) -> dict[str, Any]:
        """Return the options as a JSON-safe dict (field name to value)."""
        return {name: getattr(self, name) for name in self.__dataclass_fields__}
