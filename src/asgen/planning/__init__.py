"""Planning: Pareto-optimal assembly sequences from ``Relations``.

``plan(relations, options)`` runs the whole planner and returns a ``Front``;
``evaluate`` scores any population of sequences; ``write_plan`` / ``read_plan`` handle
``plan.json``; ``read_sequence`` reads a user's text sequence for ``asgen check``; a plan's
``steps`` are ``Step`` values (part name, ``Direction``, CSTD).
"""

from asgen.planning.check import SequenceReport, StepReport, check_sequence
from asgen.planning.exact import EXACT_MAX_PARTS, ExactFront, exact_front
from asgen.planning.fitness import Evaluation, evaluate, fewest_changes, reference_point
from asgen.planning.io import (
    PlanFile,
    dumps_plan,
    parse_sequence,
    plan_from_dict,
    plan_from_json,
    plan_to_dict,
    plan_to_json,
    read_plan,
    read_sequence,
    sequences_for,
    write_plan,
)
from asgen.planning.local_search import Improved, improve
from asgen.planning.locks import ensure_feasible, find_locked_parts, find_sequence
from asgen.planning.moves import MoveScores, score_moves
from asgen.planning.neighbourhood import Neighbourhood, check_neighbourhood
from asgen.planning.plan import plan
from asgen.planning.steps import Direction, Parts, Step
from asgen.planning.values import OBJECTIVES, ExactInfo, Front, Plan, PlanOptions, RunHistory

__all__ = [
    "EXACT_MAX_PARTS",
    "OBJECTIVES",
    "Direction",
    "Evaluation",
    "ExactFront",
    "ExactInfo",
    "Front",
    "Improved",
    "MoveScores",
    "Neighbourhood",
    "Parts",
    "Plan",
    "PlanFile",
    "PlanOptions",
    "RunHistory",
    "SequenceReport",
    "Step",
    "StepReport",
    "check_neighbourhood",
    "check_sequence",
    "dumps_plan",
    "ensure_feasible",
    "evaluate",
    "exact_front",
    "fewest_changes",
    "find_locked_parts",
    "find_sequence",
    "improve",
    "parse_sequence",
    "plan",
    "plan_from_dict",
    "plan_from_json",
    "plan_to_dict",
    "plan_to_json",
    "read_plan",
    "read_sequence",
    "reference_point",
    "score_moves",
    "sequences_for",
    "write_plan",
]
