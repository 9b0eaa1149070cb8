"""The plan scaling experiment (tools/bench_plan_scaling.py) on small maps."""

from __future__ import annotations

import numpy as np

from hpso_cpp.experiments import plan_scaling


def test_generated_maps_have_the_kinds_statistics() -> None:
    noise = plan_scaling.noise_bitmap(side=200)
    assert abs(noise.mean() - 0.10) < 0.01
    rooms = plan_scaling.rooms_bitmap(side=256)
    assert rooms.shape == (256, 256) and rooms[64, :].mean() < 1.0  # every wall has a door
    specks = plan_scaling.specks_bitmap(50, side=100)
    assert 40 <= int(specks.sum()) <= 50
    walls = plan_scaling.walls_bitmap(450)
    assert walls.any() and not walls[-1].any()  # the start row is clear
    problem = plan_scaling.problem_on(walls, 20.0)
    assert problem.safety_width == 20.0 and problem.start.a[1] == 449.0


def test_rows_and_table_name_the_field_and_the_growth() -> None:
    rows = [
        plan_scaling.measure_map("walls", plan_scaling.walls_bitmap(side), side / 45.0, 1, 1)
        for side in (100, 200)
    ]
    rows += [
        plan_scaling.measure_map("specks", plan_scaling.specks_bitmap(n, side=150), 10.0, 1, 1)
        for n in (1, 10)
    ]
    assert all(r.context_ms > 0.0 and r.paper_ms > 0.0 for r in rows)
    assert all(r.optimum_ms is not None and r.optimum.endswith("px") for r in rows)
    assert [r.components for r in rows[2:]] == [1, 10]
    table = plan_scaling.markdown(rows)
    assert table.count("\n| walls ") == 2 and table.count("\n| specks ") == 2
    assert "- context: time ~ pixels^" in table and "components^" in table
    assert "- potential field measured: " in table
    assert np.isfinite([r.headline_ms for r in rows]).all()


def test_the_start_is_chosen_on_the_distances_the_plan_sees() -> None:
    # Beyond the edge is free for these problems: the bottom row's distances must not count
    # the edge, else every pixel of that row ties at 1 px and the start lands beside a wall.
    rooms = plan_scaling.rooms_bitmap(side=256)
    problem = plan_scaling.problem_on(rooms, 20.0)
    x, y = (int(v) for v in problem.start.a)
    assert np.asarray(problem.map.distance)[y, x] >= problem.safety_width / 2
    assert plan_scaling.measure_map("rooms 64", rooms, 20.0, 1, 1).headline_found == "1/1"


def test_a_closed_map_is_answered_no_way_unless_the_check_is_off() -> None:
    noise = plan_scaling.noise_bitmap(side=96)
    checked = plan_scaling.measure_map("noise", noise, 40.0, 1, 1)
    assert checked.paper_found == checked.headline_found == "0/1, 1 no way"
    assert checked.optimum == "infeasible"
    assert checked.reach != "joined" and checked.reach_ms > 0.0
    assert "| noise 96 x 96 |" in plan_scaling.markdown([checked])
    searched = plan_scaling.measure_map("noise", noise, 40.0, 1, 1, check_reachability=False)
    assert searched.paper_found == searched.headline_found == "0/1"
    rows = plan_scaling.measure(1, 1, kinds="nothing of that name")
    assert rows == []
