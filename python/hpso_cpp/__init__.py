"""hpso_cpp: hybrid particle swarm path planning (H-PSO) for humanoid obstacle runs.

The compiled core (:mod:`hpso_cpp._core`) holds the obstacle map, colour segmentation,
potential field and fitness; this package adds numpy-friendly helpers, loaders, the
built-in default field, plots and the ``hpso`` command line.
"""

from __future__ import annotations

import os

__version__ = "0.1.0"

if os.environ.get("HPSO_NO_CORE") != "1":
    try:
        from hpso_cpp._core import (
            ColourClass,
            CorridorConfig,
            CorridorStats,
            FieldConfig,
            FitnessConfig,
            FitnessEvaluator,
            FitnessResult,
            FuzzyConfig,
            GaParams,
            GsaParams,
            HsvRange,
            MapEdge,
            Method,
            Obstacle,
            ObstacleClass,
            ObstacleMap,
            PlannerConfig,
            PlanningContext,
            PlanResult,
            PlanStatus,
            PotentialField,
            PotentialFieldConfig,
            Problem,
            PsoParams,
            Reach,
            RefineConfig,
            RefineStats,
            RepulsionForm,
            RouteSearch,
            Segment,
            SegmentationConfig,
            SegmentationResult,
            attraction_direction,
            behaviour_inputs,
            check_reachability,
            compute_potential_field,
            corridor_path,
            fuzzy_memberships,
            fuzzy_w_field,
            influence_radius,
            keep_freed_memory_for_reuse,
            refine_path,
            repulsion,
            segment_colours,
            swarm_spread,
        )
    except ImportError as error:  # pragma: no cover - depends on the installation
        error.msg += (
            "\n\nThe compiled part of hpso_cpp is missing or stale. Build it with "
            "`bash tools/setup.sh` (or `pip install -e . --no-build-isolation "
            "-Cbuild-dir=build/dev`) from the source checkout."
        )
        raise

    from hpso_cpp.planning import plan, plan_batch
    from hpso_cpp.problems import (
        batch_fitness,
        default_problem,
        make_problem,
        path_fitness,
        problem_from_field,
    )

__all__ = [
    "ColourClass",
    "CorridorConfig",
    "CorridorStats",
    "FieldConfig",
    "FitnessConfig",
    "FitnessEvaluator",
    "FitnessResult",
    "FuzzyConfig",
    "GaParams",
    "GsaParams",
    "HsvRange",
    "MapEdge",
    "Method",
    "Obstacle",
    "ObstacleClass",
    "ObstacleMap",
    "PlanResult",
    "PlanStatus",
    "PlannerConfig",
    "PlanningContext",
    "PotentialField",
    "PotentialFieldConfig",
    "Problem",
    "PsoParams",
    "Reach",
    "RefineConfig",
    "RefineStats",
    "RepulsionForm",
    "RouteSearch",
    "Segment",
    "SegmentationConfig",
    "SegmentationResult",
    "__version__",
    "attraction_direction",
    "batch_fitness",
    "behaviour_inputs",
    "check_reachability",
    "compute_potential_field",
    "corridor_path",
    "default_problem",
    "fuzzy_memberships",
    "fuzzy_w_field",
    "influence_radius",
    "keep_freed_memory_for_reuse",
    "make_problem",
    "path_fitness",
    "plan",
    "plan_batch",
    "problem_from_field",
    "refine_path",
    "repulsion",
    "segment_colours",
    "swarm_spread",
]
