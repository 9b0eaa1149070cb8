"""Analysis of a field: what the planner derives from a map before any swarm runs."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hpso_cpp import _core


@dataclass(frozen=True)
class FieldAnalysis:
    """The map's obstacles, distance map and potential field, with a printable summary."""

    problem: _core.Problem
    potential: _core.PotentialField
    config: _core.FieldConfig
    seconds: dict[str, float] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """A JSON-ready summary: sizes, obstacles, clearance and timings."""
        m = self.problem.map
        distance = np.asarray(m.distance)
        free = distance > 0
        clearance = float(distance[free].max()) if free.any() and m.obstacles else None
        return {
            "shape": [m.height, m.width],
            "resolution_m_per_px": m.resolution,
            "obstacles": [
                {
                    "label": o.label,
                    "area_px": o.area,
                    "centroid_px": [float(c) for c in o.centroid],
                    "bbox_px": list(o.bbox),
                    "charge_q": o.area / self.config.k_region,
                }
                for o in m.obstacles
            ],
            "obstacle_fraction": m.obstacle_pixels / (m.height * m.width),
            "max_clearance_px": clearance,
            "start_px": [
                list(map(float, self.problem.start.a)),
                list(map(float, self.problem.start.b)),
            ],
            "finish_px": [
                list(map(float, self.problem.finish.a)),
                list(map(float, self.problem.finish.b)),
            ],
            "safety_width_px": self.problem.safety_width,
            "field_config": {
                "k_region": self.config.k_region,
                "tau": self.config.tau,
                "k_decay": self.config.k_decay,
                "q_robot": self.config.q_robot,
                "q_line": self.config.q_line,
                "repulsion": self.config.repulsion.name.lower(),
                "cutoff": self.config.cutoff,
                "edge_repulsion": self.config.edge_repulsion,
                "edge_strip": self.config.edge_strip,
            },
            "seconds": dict(self.seconds),
        }


def analyse(problem: _core.Problem, config: _core.FieldConfig | None = None) -> FieldAnalysis:
    """Computes the potential field of ``problem`` and times it."""
    config = config if config is not None else _core.FieldConfig()
    started = time.perf_counter()
    potential = _core.compute_potential_field(problem.map, problem.finish, config)
    elapsed = time.perf_counter() - started
    return FieldAnalysis(problem, potential, config, {"potential_field": elapsed})


__all__ = ["FieldAnalysis", "analyse"]
