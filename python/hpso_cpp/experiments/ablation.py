"""Ablations behind hpso_cpp's own choices: fuzzy breakpoints, the repulsion form and the GA's
mutation scale (``tools/ablate.py`` prints them). The paper's membership figures carry no
numbers, and eq. 1 measures repulsion from an obstacle's centre although its prose and
figures suggest the boundary, so both are choices; each variant is measured by how often one
attempt (the paper's budget, no restarts) ends collision free."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hpso_cpp import _core
from hpso_cpp.problems import DEFAULT_SAFETY_WIDTH_PX, default_problem, make_problem

__all__ = ["Variant", "contexts", "success_rates", "variants", "wall_field"]


def wall_field(seed: int, height: int = 450, width: int = 350, walls: int = 8) -> _core.Problem:
    """A field of thin walls (5 px x 40-80 px, 70 % horizontal) between a start point near
    the bottom edge and a finish line 40 px below the top edge, 1 cm per pixel."""
    rng = np.random.default_rng(seed)
    bitmap = np.zeros((height, width), np.uint8)
    for _ in range(walls):
        horizontal = rng.random() < 0.7
        length = int(40 + 40 * rng.random())
        w, h_ = (length, 5) if horizontal else (5, length)
        x0 = int(rng.random() * (width - w))
        y0 = int((0.15 + 0.7 * rng.random()) * (height - h_))
        bitmap[y0 : y0 + h_, x0 : x0 + w] = 1
    return make_problem(
        bitmap,
        start=(width / 2.0, height - 10.0),
        finish=((0.0, 40.0), (width - 1.0, 40.0)),
        safety_width=DEFAULT_SAFETY_WIDTH_PX,
        edge="free",  # the start lies 10 px from the edge, as in the recorded runs
    )


@dataclass(frozen=True)
class Variant:
    label: str
    method: str
    fuzzy: _core.FuzzyConfig = field(default_factory=_core.FuzzyConfig)
    repulsion: _core.RepulsionForm = _core.RepulsionForm.BOUNDARY
    ga: _core.GaParams = field(default_factory=_core.GaParams)


def variants() -> list[Variant]:
    centroid = _core.RepulsionForm.CENTROID
    out = [
        Variant("pso-native", "pso-native", _core.FuzzyConfig()),
        Variant("pso-pfn (W_field = 0.5)", "pso-pfn", _core.FuzzyConfig()),
        Variant("pso-pfn, centroid repulsion", "pso-pfn", _core.FuzzyConfig(), centroid),
        Variant("h-pso (defaults)", "h-pso", _core.FuzzyConfig()),
        Variant("h-pso, centroid repulsion", "h-pso", _core.FuzzyConfig(), centroid),
        Variant("h-gsa (defaults)", "h-gsa", _core.FuzzyConfig()),
        Variant("h-gsa, centroid repulsion", "h-gsa", _core.FuzzyConfig(), centroid),
    ]
    for dot in (0.05, 0.2, 1.0):  # the default is +-0.5
        fuzzy = _core.FuzzyConfig(sigma_dot_negative=-dot, sigma_dot_positive=dot)
        out.append(Variant(f"h-pso, sigma_dot terms +-{dot}", "h-pso", fuzzy))
    for small, medium, big in ((0.05, 0.2, 0.4), (0.2, 0.5, 0.8)):
        fuzzy = _core.FuzzyConfig(sigma_small=small, sigma_medium=medium, sigma_big=big)
        out.append(Variant(f"h-pso, sigma terms {small}/{medium}/{big}", "h-pso", fuzzy))
    for scale in (20.0, 120.0):  # 120 px is the default
        ga = _core.GaParams(mutation_scale=scale)
        out.append(Variant(f"ga-native, mutation scale {scale:.0f} px", "ga-native", ga=ga))
    return out


def contexts(fields: int) -> dict[_core.RepulsionForm, list[_core.PlanningContext]]:
    """The default field and ``fields`` wall fields, planned on with either repulsion form."""
    problems = [default_problem()] + [wall_field(seed) for seed in range(fields)]
    return {
        form: [_core.PlanningContext(p, _core.FieldConfig(repulsion=form)) for p in problems]
        for form in (_core.RepulsionForm.BOUNDARY, _core.RepulsionForm.CENTROID)
    }


def success_rates(
    variant: Variant,
    planning_contexts: dict[_core.RepulsionForm, list[_core.PlanningContext]],
    seeds: Sequence[int],
    threads: int,
) -> tuple[list[float], list[float]]:
    """Per context, the share of one-attempt plans that end collision free, and every plan's
    wall time (ms)."""
    config = _core.PlannerConfig(
        max_restarts=0, record_history=False, fuzzy=variant.fuzzy, ga=variant.ga
    )
    rates: list[float] = []
    times: list[float] = []
    for context in planning_contexts[variant.repulsion]:
        results = _core.plan_batch(
            [context] * len(seeds), list(seeds), config, variant.method, threads
        )
        rates.append(float(np.mean([r.collision_free for r in results])))
        times.extend(r.wall_ms for r in results)
    return rates, times
