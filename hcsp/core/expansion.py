"""One expansion as plain data: what to grow (:class:`Expansion`), its generator, and
steps 3a–3b of an iteration (GENERATEINTERMEDIATESTATES, RUNPRIMITIVEPLANNER).

Iteration ``i`` expands with a generator from ``SeedSequence([seed, 1, i])``
(:func:`expansion_rng`), so an expansion is a function of plain data — source
state, option, seed, iteration — and can run in the planner's process
(:meth:`hcsp.core.search.Planner.step`) or in another (:mod:`hcsp.parallel`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hcsp.core.action import ExpansionContext, Option, PlanResult, Sample
from hcsp.core.policy import Selection
from hcsp.core.state import State


@dataclass(frozen=True, eq=False)
class Expansion:
    """Steps 1–2 of an iteration, decided where the tree lives: what to grow, and how.

    Attributes:
        iteration: the iteration (1-based).
        selection: the policy's choice; ``selection.node_id`` is the source node.
        option: the option chosen at the source node.
        rng: the iteration's generator, positioned after the option draw; the
            sample and the plan continue from it. Its state
            (``rng.bit_generator.state``) is plain data, so the rest of the
            expansion can run in another process (:mod:`hcsp.parallel`).
    """

    iteration: int
    selection: Selection
    option: Option
    rng: np.random.Generator


def expansion_rng(seed: int, iteration: int) -> np.random.Generator:
    """The generator iteration ``iteration`` expands with."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, 1, iteration])))


def expand_option(
    option: Option, source: State, rng: np.random.Generator, ctx: ExpansionContext
) -> tuple[Sample, PlanResult]:
    """Generate an intermediate state through ``option`` and plan the edge to it.

    A primitive that raises counts as a failed edge with the exception as its
    reason: one bad IK or planner call never stops the search. The two halves
    are :func:`sample_option` and :func:`plan_sample` (they share ``rng``).
    """
    sample = sample_option(option, source, rng, ctx)
    return sample, plan_sample(option, source, sample, rng, ctx)


def sample_option(
    option: Option, source: State, rng: np.random.Generator, ctx: ExpansionContext
) -> Sample:
    """Step 3a: the intermediate state ``option`` generates from ``source`` (a sample
    without a target, with the reason, when sampling fails or raises)."""
    try:
        return option.primitive.sample(source, rng, ctx)
    except Exception as exc:  # a backend failure marks the edge failed
        return Sample(None, f"sampling raised {type(exc).__name__}: {exc}")


def plan_sample(
    option: Option, source: State, sample: Sample, rng: np.random.Generator,
    ctx: ExpansionContext,
) -> PlanResult:
    """Step 3b: plan the edge from ``source`` to ``sample``'s target (failed, with the
    reason, when there is no target or planning raises)."""
    if sample.target is None:
        return PlanResult(False, reason=sample.reason or "no sample generated")
    try:
        return option.primitive.plan(source, sample.target, rng, ctx)
    except Exception as exc:
        return PlanResult(False, reason=f"planning raised {type(exc).__name__}: {exc}")


def choose_option(options: tuple[Option, ...], rng: np.random.Generator) -> Option:
    """One of a node's options: uniformly when their weights are equal (the usual
    case: one integer draw), else with probability proportional to the weights."""
    if len(options) == 1:
        return options[0]
    weights = [o.weight for o in options]
    if all(w == weights[0] for w in weights):
        return options[int(rng.integers(len(options)))]
    p = np.asarray(weights, dtype=float)
    return options[int(rng.choice(len(options), p=p / p.sum()))]
