"""The field scaling experiment (tools/bench_field_scaling.py) on small maps."""

from __future__ import annotations

from pathlib import Path

import pytest

import hpso_cpp
from hpso_cpp.experiments import field_scaling


def test_table_gives_the_exact_baseline_and_the_error_against_the_reference() -> None:
    installed = Path(hpso_cpp.__file__).with_name("bin") / "hpso_bench"
    built = Path(__file__).resolve().parents[1] / "build" / "dev" / "hpso_bench"
    bench = installed if installed.is_file() else built
    if not bench.is_file():
        pytest.skip("hpso_bench is neither installed next to the package nor in build/dev")
    common = ["--repeats", "1", "--reference-repeats", "1"]
    rows = [
        ("walls", field_scaling.run(str(bench), ["--map", "walls", "--size", "100x100", *common])),
        ("walls", field_scaling.run(str(bench), ["--map", "walls", "--size", "120x120", *common])),
        (
            "specks",
            field_scaling.run(
                str(bench), ["--map", "specks", "--size", "150x150", "--obstacles", "1", *common]
            ),
        ),
        (
            "specks",
            field_scaling.run(
                str(bench), ["--map", "specks", "--size", "150x150", "--obstacles", "400", *common]
            ),
        ),
    ]
    table = field_scaling.markdown(rows)
    header = table.splitlines()[0]
    assert "exact, median ms" in header and "net angle, p99 (deg)" in header
    assert "floats differing" not in header
    assert table.count("\n| walls ") == 2 and table.count("\n| specks ") == 2
    assert "exact: time ~ pixels^" in table
    # 400 specks take the coarse far field: its error is seen, and within the tolerance.
    many = rows[3][1]
    assert 0.0 < many["repulsion_error"]["max"] <= 0.06
    assert many["net_angle_deg"]["p99"] <= 3.0
    assert all(r["exact_ms"]["median"] > 0.0 for _, r in rows)
