"""Table 5's outputs: CSV (one line per run), JSON (everything), Markdown (the paper's layout,
its numbers beside ours) and, through :mod:`hpso_cpp.plot`, its figures."""

from __future__ import annotations

import csv
import json
import math
import os
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hpso_cpp._runner import json_safe
from hpso_cpp.experiments.table5_metrics import CSV_COLUMNS, POOLED
from hpso_cpp.experiments.table5_rows import PAPER_TABLE5

if TYPE_CHECKING:
    from hpso_cpp.experiments.table5 import MapInfo, Table5Result

__all__ = ["map_title", "markdown", "to_dict", "write_all", "write_csv", "write_json"]


def write_csv(result: Table5Result, path: str | os.PathLike[str]) -> None:
    """One line per run, the columns of :data:`CSV_COLUMNS`."""
    with open(path, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(CSV_COLUMNS)
        for record in result.records:
            writer.writerow(record.csv_row())


def to_dict(result: Table5Result) -> dict[str, Any]:
    """A JSON-ready record: settings, maps, the paper's table, metrics, curves, runs
    (with their best paths). Infinite and NaN numbers become None."""
    record: dict[str, Any] = json_safe(
        {
            "settings": result.settings,
            "maps": [asdict(m) | {"ratio_floor": m.ratio_floor} for m in result.maps],
            "rows": [
                {
                    "key": r.key,
                    "method": r.method,
                    "w_big": r.w_big,
                    "refine": r.refine,
                    "corridor": r.corridor,
                }
                for r in result.rows
            ],
            "paper_table5": {key: value._asdict() for key, value in PAPER_TABLE5.items()},
            "metrics": [asdict(m) for m in result.metrics.values()],
            "curves": [
                {"row": row, "map": name, "mean_best_fitness": curve.tolist()}
                for (row, name), curve in result.curves.items()
            ],
            "runs": [asdict(r) for r in result.records],
        }
    )
    return record


def write_json(result: Table5Result, path: str | os.PathLike[str]) -> None:
    """:meth:`to_dict` as JSON."""
    Path(path).write_text(json.dumps(to_dict(result), indent=1, allow_nan=False))


def markdown(result: Table5Result) -> str:
    """Tables laid out like the paper's Table 5, the paper's numbers beside ours: pooled
    over all maps, then one per map. One line per row in each table."""
    runs = result.settings.get("runs", "?")
    config = result.settings.get("config", {})
    lines = [
        "# Table 5 reproduced",
        "",
        f"{len(result.maps)} maps (the paper's map is not published: its numbers come from "
        "another map, so compare tendencies, not values); "
        f"{runs} seeded runs per row and map, M = {config.get('particles', '?')}, "
        f"N = {config.get('vertices', '?')}, E = {config.get('iterations', '?')}, "
        f"{result.settings.get('max_restarts', 0)} restarts. "
        "Cells with two numbers: paper / ours. The paper's run time is for 100 runs of "
        "its implementation on its machine; ours is the planners' wall time summed over "
        "the runs (potential field not included). Iterations: 0 is the initial swarm; "
        "'-' means the run-averaged best fitness never exceeds K_Bias = 400. "
        "L/L*, clearance (px, to the nearest obstacle pixel centre; collision free means "
        "> w/2; pooled over maps of different w it is the smallest of any map), turns "
        "(heading change > 1 deg) and turning angle (deg, sum) are over the successful "
        "runs.",
        "",
    ]
    sections = [(POOLED, "All maps pooled")] + [(m.name, map_title(m)) for m in result.maps]
    for name, title in sections:
        lines += [f"## {title}", "", *_table(result, name), ""]
    return "\n".join(lines)


def _table(result: Table5Result, map_name: str) -> list[str]:
    runs = result.metrics[(result.rows[0].key, map_name)].runs
    header = [
        "Method",
        "w_B",
        "Success rate (%)",
        "Final averaged fitness",
        "Convergence iteration",
        "Fitness > K_Bias iteration",
        f"Run time (s; paper: 100 runs, ours: {runs})",
        "ms / plan (median)",
        "L/L* median",
        "L/L* max",
        "clearance min (px)",
        "turns (mean)",
        "turning angle (median, deg)",
    ]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in result.rows:
        m = result.metrics[(row.key, map_name)]
        paper = PAPER_TABLE5.get(row.key)
        cells = [
            row.title,
            "" if row.w_big is None else f"{row.w_big:.1f}",
            _pair(None if paper is None else paper.success_rate, m.success_rate, "{:.0f}"),
            _pair(None if paper is None else paper.final_fitness, m.final_fitness, "{:.3f}"),
            _pair(
                None if paper is None else paper.convergence_iteration,
                m.convergence_iteration,
                "{}",
            ),
            _pair(None if paper is None else paper.kbias_iteration, m.kbias_iteration, "{}"),
            _pair(None if paper is None else paper.run_time_s, m.run_time_s, "{:.3f}"),
            _fmt(m.ms_per_plan_median, "{:.2f}"),
            _fmt(m.ratio_median, "{:.3f}"),
            _fmt(m.ratio_max, "{:.3f}"),
            _fmt(m.clearance_min, "{:.1f}"),
            _fmt(m.turns_mean, "{:.1f}"),
            _fmt(m.turning_angle_median, "{:.0f}"),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def write_all(
    result: Table5Result, out_dir: str | os.PathLike[str], *, dpi: int = 110
) -> dict[str, Path]:
    """Writes results.csv, results.json, table5.md, learning_curves.png and paths.png
    into ``out_dir`` (created); returns their paths by name."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        name: out / name
        for name in (
            "results.csv",
            "results.json",
            "table5.md",
            "learning_curves.png",
            "paths.png",
        )
    }
    write_csv(result, paths["results.csv"])
    write_json(result, paths["results.json"])
    paths["table5.md"].write_text(markdown(result) + "\n")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for name, figure in (
        ("learning_curves.png", result.learning_curves_figure()),
        ("paths.png", result.paths_figure()),
    ):
        figure.savefig(paths[name], dpi=dpi)
        plt.close(figure)
    return paths


def map_title(info: MapInfo) -> str:
    kind = "the default field" if info.preset is None else f"{info.preset} field, seed {info.seed}"
    return (
        f"{info.name} ({kind}; {info.height} x {info.width} px, w = {info.safety_width_px:g} "
        f"px, L* = {info.optimum_length:.1f} px)"
    )


def _fmt(value: float | int | None, pattern: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return pattern.format(value)


def _pair(paper: float | int | None, ours: float | int | None, pattern: str) -> str:
    return f"{_fmt(paper, pattern)} / {_fmt(ours, pattern)}"
