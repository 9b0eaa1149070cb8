"""How the planning context, the plans and the exact optimum grow with the map
(``tools/bench_plan_scaling.py``, the scaling table of BENCHMARKS.md).

:func:`measure` times, on generated maps, the planning context (potential field and fitness
evaluator), one plan of the paper's H-PSO and one of the headline planner (their own
``wall_ms``, which excludes the context) and ``map_shortest_path`` (the optimum on the
bitmap; refused above its size limit, which the table says). The planners run the core's
reachability check first (``PlannerConfig.check_reachability``; ``check_reachability=False``
measures them without it), so on a closed map they answer "no way" at once, which the found
column says; the check's own time on the problem is a column of its own (the first plan on a
context pays it, the others read the context's verdict). The maps: 8 thin walls on square
maps of side 100 to 4000 px, 1 to 40 000 single-pixel specks on 1000 x 1000 px, and the two
512 x 512 maps of the MovingAI kinds (10 % random noise, a room grid with a door in every
wall). Every map asks for a path from the bottom row to the top row, with the default field's
safety width of 40 px scaled with the wall maps' side (the same field on a finer raster), 40 px
on the specks and the noise, 20 px in the rooms (whose doors are 32 px wide).

:func:`markdown` tabulates the medians with the growth exponent of each series (the
least-squares slope of log(time) over log(pixels) or log(components)) and names the potential
field measured: the last commit that changed ``cpp/src/potential_field.cpp``.
"""

from __future__ import annotations

import functools
import os
import platform
import statistics
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from hpso_cpp import _core, planning
from hpso_cpp.experiments.field_scaling import slope
from hpso_cpp.navigation import default_planner_config
from hpso_cpp.problems import make_problem

SIDES = (100, 200, 450, 1000, 2000, 4000)
SPECKS = (1, 10, 100, 1000, 10_000, 40_000)
#: The default field's safety width on its 450 px wide raster, pixels.
SAFETY_WIDTH_PX = 40.0

Bitmap = npt.NDArray[np.uint8]


def walls_bitmap(side: int, walls: int = 8, seed: int = 2000) -> Bitmap:
    """Thin walls of 5 cm x 40-80 cm of a 4.5 m field, scaled to a ``side`` x ``side`` map."""
    rng = np.random.default_rng(seed)
    bitmap = np.zeros((side, side), dtype=np.uint8)
    scale = side / 450.0
    for _ in range(walls):
        length, thick = int((40 + 40 * rng.random()) * scale), max(1, int(5 * scale))
        w, h = (length, thick) if rng.random() < 0.7 else (thick, length)
        x0 = int(rng.integers(0, max(1, side - w)))
        y0 = int((0.15 + 0.7 * rng.random()) * (side - h))
        bitmap[y0 : y0 + h, x0 : x0 + w] = 1
    return bitmap


def specks_bitmap(specks: int, side: int = 1000, seed: int = 40) -> Bitmap:
    """``specks`` single obstacle pixels at random places (some coincide or touch)."""
    rng = np.random.default_rng(seed)
    bitmap = np.zeros((side, side), dtype=np.uint8)
    bitmap[rng.integers(0, side, specks), rng.integers(0, side, specks)] = 1
    return bitmap


def noise_bitmap(side: int = 512, density: float = 0.10, seed: int = 10) -> Bitmap:
    """Each pixel an obstacle with probability ``density`` (like MovingAI's random512-10-0)."""
    rng = np.random.default_rng(seed)
    return (rng.random((side, side)) < density).astype(np.uint8)


def rooms_bitmap(side: int = 512, room: int = 64, seed: int = 8) -> Bitmap:
    """1 px walls every ``room`` px with a door of ``room / 2`` px in each wall, and a tenth
    of a percent of random specks (like MovingAI's 8room maps: 8 x 8 rooms of 64 px)."""
    rng = np.random.default_rng(seed)
    bitmap = np.zeros((side, side), dtype=np.uint8)
    bitmap[::room, :] = 1
    bitmap[:, ::room] = 1
    door = room // 2
    for y in range(0, side, room):
        for x in range(0, side, room):
            along, down = rng.integers(1, room - door + 1, 2)
            bitmap[y, x + along : x + along + door] = 0
            bitmap[y + down : y + down + door, x] = 0
    specks = side * side // 1000
    bitmap[rng.integers(0, side, specks), rng.integers(0, side, specks)] = 1
    return bitmap


def problem_on(bitmap: Bitmap, safety_width: float = SAFETY_WIDTH_PX) -> _core.Problem:
    """From the bottom row to the top row, beyond the edge free (start and finish lie on the
    edge rows). The start is the pixel of the bottom row's middle half farthest from obstacles
    (the leftmost of equals)."""
    height, width = bitmap.shape
    # The start is chosen on the distances the plan sees: beyond the edge free.
    obstacles = _core.ObstacleMap(bitmap, edge=_core.MapEdge.FREE)
    bottom = np.asarray(obstacles.distance)[height - 1, width // 4 : width - width // 4]
    start = (float(width // 4 + int(np.argmax(bottom))), float(height - 1))
    return make_problem(
        obstacles,
        start=start,
        finish=((0.0, 0.0), (width - 1.0, 0.0)),
        safety_width=safety_width,
        edge="free",
    )


def headline_config() -> _core.PlannerConfig:
    """The headline planner of BENCHMARKS.md, without per-iteration history."""
    config = default_planner_config()
    config.record_history = False
    return config


def paper_config() -> _core.PlannerConfig:
    """The paper's H-PSO (M = 10, N = 8, E = 300, up to 3 restarts), without history."""
    return _core.PlannerConfig(record_history=False)


@dataclass
class Row:
    """The medians (ms) of one map; ``optimum_ms`` is None when the optimum was refused."""

    kind: str
    safety_width: float
    height: int
    width: int
    components: int
    context_ms: float
    paper_ms: float
    paper_found: str
    headline_ms: float
    headline_found: str
    optimum_ms: float | None
    optimum: str
    #: check_reachability on the problem alone (what the first plan on a context pays for it;
    #: the plans after it read the context's verdict) and its verdict.
    reach_ms: float = 0.0
    reach: str = ""
    extra: dict[str, str] = field(default_factory=dict)


def _median_ms(run: Callable[[], object], repeats: int) -> tuple[float, object]:
    times, last = [], None
    for _ in range(repeats):
        started = time.perf_counter()
        last = run()
        times.append((time.perf_counter() - started) * 1e3)
    return statistics.median(times), last


def _plans(
    context: _core.PlanningContext, config: _core.PlannerConfig, seeds: int
) -> tuple[float, str]:
    results = [planning.plan(context, config, "h-pso", seed) for seed in range(1, seeds + 1)]
    found = sum(r.collision_free for r in results)
    no_way = sum(r.status == _core.PlanStatus.NO_WAY for r in results)
    verdict = f"{found}/{seeds}" + (f", {no_way} no way" if no_way else "")
    return statistics.median(r.wall_ms for r in results), verdict


def measure_map(
    kind: str,
    bitmap: Bitmap,
    safety_width: float,
    repeats: int,
    seeds: int,
    check_reachability: bool = True,
) -> Row:
    """One row: the context ``repeats`` times, ``seeds`` plans per planner, the optimum."""
    problem = problem_on(bitmap, safety_width)
    context_ms, built = _median_ms(lambda: planning.context(problem), repeats)
    assert isinstance(built, _core.PlanningContext)
    configs = paper_config(), headline_config()
    for config in configs:
        config.check_reachability = check_reachability
    reach_ms, reach = _median_ms(lambda: _core.check_reachability(problem), repeats)
    assert isinstance(reach, _core.Reach)
    paper_ms, paper_found = _plans(built, configs[0], seeds)
    headline_ms, headline_found = _plans(built, configs[1], seeds)
    try:
        optimum_ms, optimal = _median_ms(lambda: _core.map_shortest_path(problem), repeats)
    except ValueError as refusal:
        optimum_ms, verdict = None, "refused: " + str(refusal).split(", above", 1)[0][-40:]
    else:
        assert isinstance(optimal, _core.OptimalPath)
        verdict = f"{optimal.length:.0f} px" if optimal.feasible else "infeasible"
    return Row(
        kind=kind,
        safety_width=safety_width,
        height=problem.map.height,
        width=problem.map.width,
        components=len(problem.map.obstacles),
        context_ms=context_ms,
        paper_ms=paper_ms,
        paper_found=paper_found,
        headline_ms=headline_ms,
        headline_found=headline_found,
        optimum_ms=optimum_ms,
        optimum=verdict,
        reach_ms=reach_ms,
        reach=reach.label,
    )


def maps() -> list[tuple[str, Callable[[], Bitmap], float]]:
    """(series, generator, safety width in pixels) of every map of the table, in its order."""
    out: list[tuple[str, Callable[[], Bitmap], float]] = []
    for side in SIDES:
        width = round(SAFETY_WIDTH_PX * side / 450.0, 1)
        out.append(("walls", functools.partial(walls_bitmap, side), width))
    for count in SPECKS:
        out.append(("specks", functools.partial(specks_bitmap, count), SAFETY_WIDTH_PX))
    out.append(("noise 10 %", noise_bitmap, SAFETY_WIDTH_PX))
    out.append(("rooms 64", rooms_bitmap, 20.0))
    return out


def measure(
    repeats: int = 3, seeds: int = 5, check_reachability: bool = True, kinds: str = ""
) -> list[Row]:
    """Every map of :func:`maps`, in order (only the series whose name contains one of the
    comma-separated ``kinds``, when given), after one untimed row on a small map (so that no
    row pays for first calls into the libraries)."""
    wanted = [k.strip() for k in kinds.split(",") if k.strip()]
    measure_map("warm-up", walls_bitmap(100), 8.9, 1, 1)
    return [
        measure_map(kind, make(), width, repeats, seeds, check_reachability)
        for kind, make, width in maps()
        if not wanted or any(w in kind for w in wanted)
    ]


def field_version(source: Path | None = None) -> str:
    """The last commit that changed ``cpp/src/potential_field.cpp`` (hash, date, subject), or
    ``"unknown"`` outside a git checkout."""
    root = source or Path(__file__).resolve().parents[3]
    try:
        out = subprocess.run(
            ["git", "log", "-1", "--format=%h %cs %s", "--", "cpp/src/potential_field.cpp"],
            cwd=root,
            check=True,
            capture_output=True,
            text=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return out[:100] or "unknown"


def _exponent(rows: list[Row], x: Callable[[Row], float], y: Callable[[Row], float | None]) -> str:
    points = [(x(r), v) for r in rows if (v := y(r)) is not None and v > 0.0]
    if len(points) < 2:
        return "n/a"
    return f"{slope([p for p, _ in points], [v for _, v in points]):.2f}"


def markdown(rows: list[Row]) -> str:
    """The table of :func:`measure`'s rows, the growth exponents, the field and the machine."""
    lines = [
        "| map | w px | pixels | components | context ms | reachability ms | H-PSO (paper) ms | "
        "found | headline ms | found | optimum ms | optimum |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        optimum_ms = "-" if r.optimum_ms is None else f"{r.optimum_ms:.1f}"
        lines.append(
            f"| {r.kind} {r.height} x {r.width} | {r.safety_width:g} | {r.height * r.width:,} | "
            f"{r.components:,} | "
            f"{r.context_ms:.1f} | {r.reach_ms:.2f} ({r.reach}) | {r.paper_ms:.2f} | "
            f"{r.paper_found} | {r.headline_ms:.2f} | "
            f"{r.headline_found} | {optimum_ms} | {r.optimum} |"
        )
    walls = [r for r in rows if r.kind == "walls"]
    specks = [r for r in rows if r.kind == "specks"]
    lines.append("")
    for label, get in (
        ("context", lambda r: r.context_ms),
        ("H-PSO (paper)", lambda r: r.paper_ms),
        ("headline", lambda r: r.headline_ms),
        ("optimum", lambda r: r.optimum_ms),
    ):
        lines.append(
            f"- {label}: time ~ pixels^{_exponent(walls, lambda r: r.height * r.width, get)} "
            f"(8 walls), ~ components^{_exponent(specks, lambda r: r.components, get)} "
            "(specks on 1000 x 1000)"
        )
    lines.append(f"- potential field measured: {field_version()}")
    lines.append(f"- machine: {_cpu()}, {os.cpu_count()} cores, {_load()}")
    return "\n".join(lines)


def _cpu() -> str:
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.machine()


def _load() -> str:
    try:
        with open("/proc/loadavg", encoding="ascii") as f:
            return "load average " + " ".join(f.read().split()[:3])
    except OSError:
        return "load unknown"
