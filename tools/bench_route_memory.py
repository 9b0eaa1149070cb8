"""Peak memory of one plan whose restarts search the free space's route on a large map.

The map (``--size`` x ``--size`` pixels, free beyond its edge) has a wall across its
middle with one gap only ``--gap`` pixels wide, so narrow for w = ``--safety-width`` that the
route's lattice wave finds no way through it and the search runs its waves on every pixel
centre. One plan (``--method``, a few iterations, one restart on the route unless
``--random-restarts``) then prints its status, its wall time and the process's peak resident
memory (``ru_maxrss``) after the map and after the plan. Run it under ``/usr/bin/time -v``
for the kernel's own figure; to measure an older build, put it on PYTHONPATH and pass
``--no-editable``.
"""

from __future__ import annotations

import argparse
import resource
import sys
import time

from _build_choice import add_no_editable_option, apply_no_editable_option


def _max_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--size", type=int, default=8192, help="map side, pixels")
    parser.add_argument("--safety-width", type=float, default=24.0, help="w, pixels")
    parser.add_argument("--gap", type=int, default=25, help="free columns of the wall's gap")
    parser.add_argument("--method", default="pso-native")
    parser.add_argument("--iterations", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument(
        "--random-restarts",
        action="store_true",
        help="plan with free_space_restarts=False (the restarts without the route)",
    )
    add_no_editable_option(parser)
    args = parser.parse_args()
    apply_no_editable_option(args)

    import numpy as np

    import hpso_cpp as h

    size, middle = args.size, args.size // 2
    bitmap = np.zeros((size, size), dtype=np.uint8)
    bitmap[middle - 5 : middle + 5, :] = 1
    bitmap[middle - 5 : middle + 5, middle - args.gap // 2 : middle - args.gap // 2 + args.gap] = 0
    started = time.perf_counter()
    problem = h.make_problem(
        bitmap,
        (middle, size - 1),
        ((0, 0), (size - 1, 0)),
        safety_width=args.safety_width,
        edge="free",
    )
    del bitmap
    context = h.PlanningContext(problem, lazy_field=True)
    map_ms = (time.perf_counter() - started) * 1e3
    after_map = _max_rss_mib()
    config = h.PlannerConfig(
        iterations=args.iterations,
        max_restarts=1,
        free_space_restarts=not args.random_restarts,
    )
    started = time.perf_counter()
    result = h.plan(context, config, args.method, args.seed)
    plan_ms = (time.perf_counter() - started) * 1e3
    print(
        f"{size} x {size} px, w = {args.safety_width:g} px, gap {args.gap} px; {args.method} "
        f"E = {args.iterations}, seed {args.seed}: {result.status.label}, "
        f"{result.restarts} restart(s), collision free {result.collision_free}, "
        f"first free in attempt {result.first_free_restart}, free-space route "
        f"{result.free_route.label}, fitness {result.fitness:.6f}, "
        f"{result.evaluations} evaluations"
    )
    print(f"map and context {map_ms:.0f} ms, max RSS {after_map:.0f} MiB")
    print(f"plan {plan_ms:.0f} ms, max RSS {_max_rss_mib():.0f} MiB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
