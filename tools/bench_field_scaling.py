"""Scaling of the potential field: map side and obstacle count (``hpso_bench field``).

Runs ``build/dev/hpso_bench field --json`` on generated maps: 8 thin walls on square maps of
side 100 to 4000 px, and 1 to 40 000 single-pixel specks on 1000 x 1000 px; prints a
markdown table of the medians (the fast field, the planning context and the reference
implementation beside it) and the growth exponent of each series, the least-squares slope
of log(time) over log(pixels) or log(components).

    .venv/bin/python tools/bench_field_scaling.py [--repeats 7] [--bench build/dev/hpso_bench]
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
from typing import Any

SIDES = [100, 200, 450, 1000, 2000, 4000]
SPECKS = [1, 10, 100, 1000, 10_000, 40_000]


def run(bench: str, args: list[str]) -> dict[str, Any]:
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bench", default="build/dev/hpso_bench")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--reference-repeats", type=int, default=1)
    a = parser.parse_args()
    rows: list[tuple[str, dict[str, Any]]] = []
    common = ["--repeats", str(a.repeats), "--reference-repeats", str(a.reference_repeats)]
    for side in SIDES:
        rows.append(
            ("walls", run(a.bench, ["--map", "walls", "--size", f"{side}x{side}", *common]))
        )
    for count in SPECKS:
        rows.append(
            (
                "specks",
                run(
                    a.bench,
                    ["--map", "specks", "--size", "1000x1000", "--obstacles", str(count), *common],
                ),
            )
        )
    print(
        "| map | pixels | components | field, median ms | context, median ms | "
        "reference, median ms | floats differing |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for kind, r in rows:
        print(
            f"| {kind} {r['height']} x {r['width']} | {r['height'] * r['width']:,} | "
            f"{r['obstacles']:,} | {r['field_ms']['median']:.2f} | "
            f"{r['context_ms']['median']:.2f} | "
            f"{r['reference_ms']['median']:.2f} | {r['floats_differing_from_reference']} |"
        )
    walls = [r for kind, r in rows if kind == "walls"]
    specks = [r for kind, r in rows if kind == "specks"]
    pixels = [float(r["height"] * r["width"]) for r in walls]
    components = [float(r["obstacles"]) for r in specks]
    for label, key in (
        ("field", "field_ms"),
        ("context", "context_ms"),
        ("reference", "reference_ms"),
    ):
        print(
            f"{label}: time ~ pixels^{slope(pixels, [r[key]['median'] for r in walls]):.2f} "
            f"(8 walls), ~ components^{slope(components, [r[key]['median'] for r in specks]):.2f} "
            "(specks on 1000 x 1000)"
        )
    print(f"machine: {rows[0][1]['machine']}")


if __name__ == "__main__":
    main()
