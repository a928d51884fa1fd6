"""The imported scene's action hierarchy: the PDDL action, one sub-hierarchy per operator.

Each PDDL operator is mapped by what its effects do to the hand (the same
rules for every instance of every family, nothing keyed by name):

* adds ``(holding ?x)`` -> **pick** ``?x``;
* deletes ``(holding ?x)`` and adds ``(on ?x ?y)`` or ``(on-surface ?x ?y)``
  -> **place** ``?x`` on ``?y``;
* adds ``(on ?x ?y)`` / ``(on-surface ?x ?y)`` and never mentions holding
  (Hanoi's ``move``) -> **pick** ``?x`` then **place** it on ``?y``;
* anything else has no mapping (an error naming the operator).

A pick: [drive near ``?x``] -> arm to a sampled grasp ``standoff`` m (5 cm) back from
it -> straight in -> close onto ``?x`` -> grasp -> straight up ``lift`` m. A
place: [drive near ``?y``] -> arm to a sampled placement ``lift`` m above the
place -> straight down -> open -> release -> back out along the approach. The
planar-base robot tucks its arm into ``carry`` before each drive.

Blockers (what the PDDL does not say): when the domain has no ``clear``
predicate, a pick is a Parallel of *pick it now* and *first move one of the
candidate blockers aside* (pick it, put it elsewhere on the first static surface
under it with room: a target plate's single point has none, the table under it has;
guarded: offered only while the blocker stands ``Near`` the object
picked, or, when it stands in front of a goal place still to be filled, only before the
pick of the object that goes there and while it still stands there: ``Same`` and
``NearOrigin``), then the same choice once more
(``blocker_depth``: up to two blockers, e.g. one in the way of the grasp and one in
the way of the place).
Failed edges name the body in the way; the search learns which branch works.

In the same domains (no ``clear``: what is in the way is geometry the blocker
branches deal with), the PDDL action commits after each operator that ends with
a place (``commit_after``, the hand empty again): a checkpoint (thesis §3.1.4)
over the plan steps since the last commit, so the other attempts at that
pick-and-place are locked and a plan of many operators (clutter's 14
pick-and-places with drives) is searched one pick-and-place at a time instead of
all at once. A pick is not committed on its own: whether it was the right one (a
blocker moved first or not) shows only when the place after it succeeds or
fails. Where the domain has ``clear``, the
symbolic plan stacks objects whose geometry constrains later steps (a block set
down under blocksworld's ceiling can leave the next place no way out), a
committed place can be a dead end, and nothing is committed.
The PDDL action re-plans from the state reached (``rounds``) when the goal
does not hold after a plan: an object of the goal moved aside is then brought
back.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

SUPPORT_PREDICATES = ("on", "on-surface")


class MappingError(ValueError):
    """An operator whose effects match no rule (``operator``: its name)."""

    def __init__(self, operator: str, message: str) -> None:
        self.operator = operator
        super().__init__(message)


@dataclass(frozen=True)
class Step:
    """One part of an operator: ``pick`` of ``obj`` or ``place`` of ``obj`` on ``support``
    (parameter names of the operator)."""

    kind: str
    obj: str
    support: str = ""


def operator_steps(name: str, effects: Sequence[tuple[str, tuple[str, ...], bool]]
                   ) -> list[Step]:
    """The pick/place steps of an operator from its effects (module docstring rules)."""
    held_add = [a[0] for p, a, add in effects if p == "holding" and add and a]
    held_del = [a[0] for p, a, add in effects if p == "holding" and not add and a]
    puts = [(a[0], a[1]) for p, a, add in effects
            if p in SUPPORT_PREDICATES and add and len(a) == 2]
    if held_add and not puts:
        return [Step("pick", held_add[0])]
    if held_del and puts:
        x, y = next(((x, y) for x, y in puts if x == held_del[0]), puts[0])
        return [Step("place", x, y)]
    if puts and not held_add and not held_del:
        x, y = puts[0]
        return [Step("pick", x), Step("place", x, y)]
    raise MappingError(name, f"operator {name!r} has no mapping to hcsp primitives: its "
                             f"effects neither add (holding ?x), nor delete it while adding "
                             f"(on ?x ?y) / (on-surface ?x ?y), nor add those without holding")


@dataclass(frozen=True)
class Motions:
    """Tuning of the generated sub-hierarchies (m) and the robot's hand values."""

    gripper_open: float
    gripper_closed: float
    planar: bool
    standoff: float = 0.05
    lift: float = 0.08
    #: the base stops this far (m) from what it drives to: up to three quarters of the
    #: arm's reach beyond its mount (:func:`drive_range`)
    drive_min: float = 0.45
    drive_max: float = 0.70
    carry: str = "carry"
    #: approach directions within this angle (rad) of the arm's bearing: wide enough to
    #: come in from the side, away from neighbouring stacks
    spread: float = 1.9
    #: candidate final (grasp / placement) poses checked with IK before the standoff
    check_final: int = 6
    #: at most this many blockers moved aside before one pick
    blocker_depth: int = 2
    #: bodies whose origin a blocker set aside keeps ``keep_free_radius`` m away from
    #: (where they are then): the goal's point places (a target plate) and the goal's
    #: objects still to be moved, so that a blocker set aside never blocks again
    keep_free: tuple[str, ...] = ()
    keep_free_radius: float = 0.15


def _ph(param: str) -> str:
    return "{" + param + "}"


def pick(m: Motions, obj: str, tag: str) -> list[dict[str, Any]]:
    """The primitives of a pick of ``obj`` (a placeholder or a body name)."""
    out: list[dict[str, Any]] = []
    if m.planar:
        out += _drive(m, obj, f"drive_to_{tag}")
    out += [
        {"type": "sampled_pose_set", "name": f"reach_{tag}",
         "params": {"sampler": "template_grasp", "args": {"object": obj, "standoff": m.standoff,
                                                        "spread": m.spread,
                                                        "check_final": m.check_final}}},
        {"type": "cartesian_move", "name": f"approach_{tag}",
         "params": {"offset": [0.0, 0.0, m.standoff], "frame": "tool"}},
        {"type": "hand", "name": f"close_on_{tag}",
         "params": {"opening": m.gripper_closed, "onto": obj}},
        {"type": "grasp", "name": f"grasp_{tag}", "params": {"object": obj, "max_distance": 0.15}},
        {"type": "cartesian_move", "name": f"lift_{tag}",
         "params": {"offset": [0.0, 0.0, m.lift], "frame": "world"}},
    ]
    return out


def place(m: Motions, obj: str, support: str, tag: str, *, aside: bool = False
          ) -> list[dict[str, Any]]:
    """The primitives of a place of the held ``obj`` on ``support`` (``aside``: away from
    the places kept free)."""
    out: list[dict[str, Any]] = []
    if m.planar:
        out += _drive(m, support, f"drive_to_{tag}")
    out += [
        {"type": "sampled_pose_set", "name": f"above_{tag}",
         "params": {"sampler": "place_in_region",
                    "args": {"object": obj, "support": support, "lift": m.lift,
                             "spread": m.spread, "check_final": m.check_final,
                             **({"avoid": " ".join(m.keep_free),
                                 "avoid_radius": m.keep_free_radius}
                                if aside and m.keep_free else {})}}},
        {"type": "cartesian_move", "name": f"lower_{tag}",
         "params": {"offset": [0.0, 0.0, -m.lift], "frame": "world"}},
        {"type": "hand", "name": f"open_{tag}", "params": {"opening": m.gripper_open}},
        {"type": "release", "name": f"release_{tag}", "params": {"object": obj}},
        {"type": "cartesian_move", "name": f"retreat_{tag}",
         "params": {"offset": [0.0, 0.0, -m.standoff], "frame": "tool"}},
    ]
    return out


def ends_with_place(steps: Sequence[Step]) -> bool:
    """Does the operator leave the hand empty (its last step a place)?"""
    return bool(steps) and steps[-1].kind == "place"


def drive_range(reach: float, mount_x: float) -> tuple[float, float]:
    """Base-to-target distances (m) for an arm reaching ``reach`` m horizontally from its
    mount, ``mount_x`` m ahead of the base's centre: from 0.45 m to the mount plus three
    quarters of the reach (no less than 0.7 m)."""
    return 0.45, round(max(0.7, mount_x + 0.75 * reach), 2)


def _drive(m: Motions, target: str, name: str) -> list[dict[str, Any]]:
    return [
        {"type": "plan_configuration", "name": f"carry_before_{name}",
         "params": {"group": "arm", "goal": m.carry}},
        {"type": "sampled_pose_set", "name": name,
         "params": {"sampler": "base_near",
                    "args": {"target": target, "distance_min": m.drive_min,
                             "distance_max": m.drive_max, "scan": True}}},
    ]


def move_aside(m: Motions, obj: str, surface: str, level: int = 1) -> dict[str, Any]:
    """Pick ``obj`` and put it elsewhere on ``surface`` (``level``: makes names unique)."""
    tag = obj if level == 1 else f"{obj}_{level}"
    return {"type": "sequence", "name": f"move_{tag}_aside",
            "children": pick(m, obj, tag) + place(m, obj, surface, f"{tag}_aside", aside=True)}


def guarded_move_aside(m: Motions, obj: str, blocker: str, surface: str, level: int,
                       *, places: Sequence[tuple[str, str]] = ()) -> dict[str, Any]:
    """Move ``blocker`` aside before the pick of ``obj``, offered while it stands near
    ``obj`` (``Near``) or, for a ``(goal object, goal place)`` of ``places``, when ``obj``
    is that object and the blocker stands at that place (``Same`` and ``NearOrigin``)."""
    move = move_aside(m, blocker, surface, level)
    when = " or ".join([f"Near({obj}, {blocker})"] + [
        f"Same({obj}, {goal_obj}) and NearOrigin({blocker}, {spot})"
        for goal_obj, spot in places])
    return {"type": "guard", "name": f"if_{move['name']}", "params": {"when": when},
            "child": move}


def _pick_clearing(m: Motions, obj: str, blockers: Mapping[str, str], level: int,
                   places: Sequence[tuple[str, str]]) -> list[dict[str, Any]]:
    """Pick ``obj`` now, or first move one candidate blocker aside and recurse (up to
    ``m.blocker_depth`` blockers before the pick)."""
    suffix = "" if level == 1 else str(level)
    now = {"type": "sequence", "name": f"pick_now{suffix}",
           "children": pick(m, obj, f"it{suffix}")}
    if level > m.blocker_depth:
        return [now]
    first = {"type": "parallel", "name": f"move_a_blocker{suffix}",
             "children": [guarded_move_aside(m, obj, b, s, level, places=places)
                          for b, s in sorted(blockers.items())]}
    rest = _pick_clearing(m, obj, blockers, level + 1, places)
    then = rest[0] if len(rest) == 1 else {"type": "parallel", "name": f"pick{level + 1}",
                                           "children": rest}
    return [now, {"type": "sequence", "name": f"clear_then_pick{suffix}",
                  "children": [first, then]}]


def operator_template(m: Motions, name: str, steps: Sequence[Step], *,
                      blockers: Mapping[str, str],
                      places: Sequence[tuple[str, str]] = ()) -> dict[str, Any]:
    """The sub-hierarchy template of one operator (``{param}`` placeholders): the sequence
    of its steps.

    ``blockers``: candidate blocker body -> the surface to set it aside on;
    empty for domains that model obstruction symbolically. Each is offered
    before a pick while it stands near the object picked, and, for each
    ``(goal object, goal place)`` of ``places`` (point places still to be filled),
    before the pick of that goal object while it stands at its place: in the way
    of the place that follows the pick, not of the pick.
    """
    children: list[dict[str, Any]] = []
    for step in steps:
        if step.kind == "pick":
            if blockers:
                children.append({"type": "parallel", "name": "pick",
                                 "children": _pick_clearing(m, _ph(step.obj), blockers, 1,
                                                            places)})
            else:
                children.extend(pick(m, _ph(step.obj), "it"))
        else:
            children.extend(place(m, _ph(step.obj), _ph(step.support), "it"))
    return {"type": "sequence", "children": children}
