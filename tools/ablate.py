"""Ablations behind hpso_cpp's own choices: fuzzy breakpoints and the repulsion form.

The paper's membership figures carry no numbers, and eq. 1 measures repulsion from an
obstacle's centre although its prose and figures suggest the boundary, so both are choices.
This script measures how often one attempt of each variant (the paper's budget, no
restarts) ends with a collision-free path, on the built-in default field and on generated
fields of thin walls, and prints a Markdown table.

    .venv/bin/python tools/ablate.py [--seeds 60] [--fields 12] [--threads 2]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass, field

import numpy as np

import hpso_cpp as h
from hpso_cpp import _core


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
    return h.make_problem(
        bitmap,
        start=(width / 2.0, height - 10.0),
        finish=((0.0, 40.0), (width - 1.0, 40.0)),
        safety_width=40.0,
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=60, help="plans per field and variant")
    parser.add_argument("--fields", type=int, default=12, help="generated fields")
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()

    problems = [h.default_problem()] + [wall_field(seed) for seed in range(args.fields)]
    contexts = {
        form: [_core.PlanningContext(p, _core.FieldConfig(repulsion=form)) for p in problems]
        for form in (_core.RepulsionForm.BOUNDARY, _core.RepulsionForm.CENTROID)
    }
    seeds = list(range(args.seeds))
    print(
        f"{args.seeds} seeds per field; default field + {args.fields} generated fields; "
        "one attempt (max_restarts = 0), M = 10, N = 8, E = 300\n"
    )
    print("| variant | success, default field | success, generated (mean) | median ms |")
    print("| --- | --- | --- | --- |")
    started = time.perf_counter()
    for variant in variants():
        config = _core.PlannerConfig(
            max_restarts=0, record_history=False, fuzzy=variant.fuzzy, ga=variant.ga
        )
        rates, times = [], []
        for context in contexts[variant.repulsion]:
            results = _core.plan_batch(
                [context] * len(seeds), seeds, config, variant.method, args.threads
            )
            rates.append(float(np.mean([r.collision_free for r in results])))
            times.extend(r.wall_ms for r in results)
        print(
            f"| {variant.label} | {100 * rates[0]:.1f} % | {100 * np.mean(rates[1:]):.1f} % "
            f"| {np.median(times):.2f} |"
        )
    print(f"\n({time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
