"""Scaling of the potential field with the map's side and its obstacle count, measured by
``hpso_bench field --json`` (``tools/bench_field_scaling.py``).

:func:`measure` runs the benchmark on generated maps: 8 thin walls on square maps of side
100 to 4000 px, and 1 to 40 000 single-pixel specks on 1000 x 1000 px. :func:`markdown`
tabulates the medians (the fast field, the planning context and the reference implementation
beside it) and gives the growth exponent of each series, the least-squares slope of log(time)
over log(pixels) or log(components).
"""

from __future__ import annotations

import json
import math
import subprocess
from typing import Any

SIDES = [100, 200, 450, 1000, 2000, 4000]
SPECKS = [1, 10, 100, 1000, 10_000, 40_000]


def run(bench: str, args: list[str]) -> dict[str, Any]:
    """The JSON record of one ``hpso_bench field`` run with these arguments."""
    out = subprocess.run(
        [bench, "field", "--json", *args], check=True, capture_output=True, text=True
    )
    result: dict[str, Any] = json.loads(out.stdout)
    return result


def slope(xs: list[float], ys: list[float]) -> float:
    """Least-squares slope of log(y) over log(x)."""
    lx = [math.log(x) for x in xs]
    ly = [math.log(y) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)


def measure(bench: str, repeats: int, reference_repeats: int) -> list[tuple[str, dict[str, Any]]]:
    """(map kind, record) for the wall maps of every side in :data:`SIDES`, then the speck maps
    of every count in :data:`SPECKS`."""
    rows: list[tuple[str, dict[str, Any]]] = []
    common = ["--repeats", str(repeats), "--reference-repeats", str(reference_repeats)]
    for side in SIDES:
        rows.append(("walls", run(bench, ["--map", "walls", "--size", f"{side}x{side}", *common])))
    for count in SPECKS:
        rows.append(
            (
                "specks",
                run(
                    bench,
                    ["--map", "specks", "--size", "1000x1000", "--obstacles", str(count), *common],
                ),
            )
        )
    return rows


def markdown(rows: list[tuple[str, dict[str, Any]]]) -> str:
    """The table of :func:`measure`'s records, the growth exponents and the machine."""
    lines = [
        "| map | pixels | components | field, median ms | exact, median ms | context, median ms | "
        "reference, median ms | repulsion error, max (q_R q_L) | net angle, p99 (deg) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for kind, r in rows:
        lines.append(
            f"| {kind} {r['height']} x {r['width']} | {r['height'] * r['width']:,} | "
            f"{r['obstacles']:,} | {r['field_ms']['median']:.2f} | "
            f"{r['exact_ms']['median']:.2f} | {r['context_ms']['median']:.2f} | "
            f"{r['reference_ms']['median']:.2f} | {r['repulsion_error']['max']:.2g} | "
            f"{r['net_angle_deg']['p99']:.2g} |"
        )
    walls = [r for kind, r in rows if kind == "walls"]
    specks = [r for kind, r in rows if kind == "specks"]
    pixels = [float(r["height"] * r["width"]) for r in walls]
    components = [float(r["obstacles"]) for r in specks]
    for label, key in (
        ("field", "field_ms"),
        ("exact", "exact_ms"),
        ("context", "context_ms"),
        ("reference", "reference_ms"),
    ):
        lines.append(
            f"{label}: time ~ pixels^{slope(pixels, [r[key]['median'] for r in walls]):.2f} "
            f"(8 walls), ~ components^{slope(components, [r[key]['median'] for r in specks]):.2f} "
            "(specks on 1000 x 1000)"
        )
    lines.append(f"machine: {rows[0][1]['machine']}")
    return "\n".join(lines)
