"""Regression tests of the hardening work (issue 17): inputs that gave silently wrong answers,
truncated sizes or raw errors, each with its reproducer, and seeded property tests against
independent numpy recounts."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import hpso_cpp as h
from conftest import exact_touch


def _score(bitmap: np.ndarray, path: np.ndarray, safety_width: float) -> h.FitnessResult:
    problem = h.make_problem(
        bitmap,
        start=tuple(path[0]),
        finish=(tuple(path[-1]), tuple(path[-1])),
        safety_width=safety_width,
        edge="free",
    )
    return h.path_fitness(problem, path)


# --------------------------------------------------------------------------------------------
# 1. A huge safety width must not wrap around.


@pytest.mark.parametrize("safety_width", [4.2e9, 4.4e9, 1e12, 1e200, 1.7e308])
def test_huge_safety_width_still_counts_a_full_width_wall(safety_width: float) -> None:
    bitmap = np.zeros((40, 30), np.uint8)
    bitmap[20, :] = 1
    path = np.array([[15.0, 39.0], [15.0, 0.0]])
    result = _score(bitmap, path, safety_width)
    assert not result.collision_free
    assert result.touch == 30.0  # the whole wall


def test_huge_safety_width_plans_no_path_through_a_wall() -> None:
    bitmap = np.zeros((40, 30), np.uint8)
    bitmap[20, :] = 1
    problem = h.make_problem(bitmap, safety_width=4.4e9, edge="free")
    result = h.plan(h.PlanningContext(problem), h.PlannerConfig(iterations=5), "h-pso", seed=1)
    assert result.status != h.PlanStatus.FOUND
    assert result.touch > 0


def test_cli_score_with_a_huge_safety_width_is_not_collision_free(
    tmp_path: pytest.TempPathFactory, capsys: pytest.CaptureFixture[str]
) -> None:
    import json
    from pathlib import Path

    from hpso_cpp.cli import main

    problem = h.default_problem()
    height, width = problem.map.shape
    through = [[width / 2.0, height - 1.0], [width / 2.0, 0.0]]
    path_file = Path(str(tmp_path)) / "through.json"
    path_file.write_text(json.dumps({"path": through}))
    argv = ["score", str(path_file), "--pixels", "--safety-width", "1e8", "--json"]
    argv += ["--edge", "free"]
    assert main(argv) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["collision_free"] is False
    assert record["touch"] == problem.map.obstacle_pixels  # the region is the whole map
    # Beyond an obstacle edge the region also covers the ring the fitness frames the map by.
    assert main(argv[:-2]) == 0
    framed = json.loads(capsys.readouterr().out)
    assert framed["touch"] > record["touch"] + 2 * (height + width)


# --------------------------------------------------------------------------------------------
# 3. Safety width 0 or denormal: a pixel centre on the path is in the region.


@pytest.mark.parametrize("safety_width", [0.0, 5e-324, 1e-310, 2.2250738585072014e-308])
def test_zero_width_path_through_a_pixel_centre_touches(safety_width: float) -> None:
    bitmap = np.zeros((35, 37), np.uint8)
    bitmap[29, 1] = 1
    path = np.array([[0.0, 30.0], [30.0, 0.0]])
    result = _score(bitmap, path, safety_width)
    assert not result.collision_free
    assert result.touch == 1.0 == exact_touch(bitmap, path, safety_width)


def test_zero_width_every_pixel_on_a_diagonal_is_found() -> None:
    for k in range(1, 30):
        bitmap = np.zeros((35, 37), np.uint8)
        bitmap[30 - k, k] = 1
        result = _score(bitmap, np.array([[0.0, 30.0], [30.0, 0.0]]), 0.0)
        assert result.touch == 1.0, k


def _random_case(
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray, float]:
    """A small random map, a path with integer or quarter-pixel vertices (so that pixel
    centres lie exactly on segments and at exactly w / 2 from them) and a width among 0,
    denormals and multiples of 1/4 (whose halves square exactly)."""
    height, width = int(rng.integers(3, 30)), int(rng.integers(3, 30))
    bitmap = (rng.random((height, width)) < rng.uniform(0.05, 0.6)).astype(np.uint8)
    n = int(rng.integers(2, 9))
    step = float(rng.choice([1.0, 0.5, 0.25]))
    xs = np.round(rng.uniform(0, width - 1, n) / step) * step
    ys = np.round(rng.uniform(0, height - 1, n) / step) * step
    path = np.column_stack([np.clip(xs, 0, width - 1), np.clip(ys, 0, height - 1)])
    if n > 2 and rng.random() < 0.3:
        path[1] = path[0]  # a zero-length segment
    choice = rng.random()
    if choice < 0.3:
        safety_width = 0.0
    elif choice < 0.5:
        safety_width = float(rng.choice([5e-324, 1e-320, 1e-310, 2.2250738585072014e-308]))
    else:
        safety_width = float(rng.integers(1, 24)) / 4.0
    return bitmap, path, safety_width


def test_touch_equals_an_exact_brute_force_count_on_seeded_cases() -> None:
    rng = np.random.default_rng(17)
    for case in range(600):
        bitmap, path, safety_width = _random_case(rng)
        result = _score(bitmap, path, safety_width)
        expected = exact_touch(bitmap, path, safety_width)
        assert result.touch == expected, (case, path.tolist(), safety_width)
        assert result.collision_free == (expected == 0.0)


def test_touch_equals_a_brute_force_count_on_generic_float_cases() -> None:
    """Random real coordinates and widths: ties have probability 0, so float64 suffices."""
    rng = np.random.default_rng(18)
    for case in range(300):
        height, width = int(rng.integers(3, 40)), int(rng.integers(3, 40))
        bitmap = (rng.random((height, width)) < rng.uniform(0.02, 0.4)).astype(np.uint8)
        n = int(rng.integers(2, 12))
        path = np.column_stack([rng.uniform(0, width - 1, n), rng.uniform(0, height - 1, n)])
        safety_width = float(rng.choice([rng.uniform(0, 1.5), rng.uniform(0, 12)]))
        result = _score(bitmap, path, safety_width)
        assert result.touch == exact_touch(bitmap, path, safety_width), case


# --------------------------------------------------------------------------------------------
# 4. map_shortest_path at w <= 1 px: its feasible paths are collision free under the fitness.


def test_map_shortest_path_at_small_widths_is_collision_free() -> None:
    from hpso_cpp import _core

    rng = np.random.default_rng(4)
    feasible = 0
    for case in range(150):
        height, width = int(rng.integers(12, 40)), int(rng.integers(12, 40))
        bitmap = (rng.random((height, width)) < rng.uniform(0.03, 0.25)).astype(np.uint8)
        start = (float(rng.integers(0, width)), float(height - 1))
        bitmap[height - 1, int(start[0])] = 0
        safety_width = float(rng.choice([0.0, 5e-324, rng.uniform(0.0, 1.0), 1.0]))
        problem = h.make_problem(bitmap, start=start, safety_width=safety_width, edge="free")
        optimum = _core.map_shortest_path(problem)
        if not optimum.feasible:
            continue
        feasible += 1
        result = h.path_fitness(problem, optimum.points)
        assert result.collision_free, (case, safety_width, result.touch)
        assert result.touch == exact_touch(bitmap, np.asarray(optimum.points), safety_width)
    assert feasible >= 50


# --------------------------------------------------------------------------------------------
# 2. Sizes of 2^31 or more are refused on the 64-bit shape, before any copy or narrowing cast.


def _huge_view(shape: tuple[int, ...], dtype: type = np.uint8) -> np.ndarray:
    """A view of one byte claiming `shape`: nothing of that size is ever allocated."""
    return np.lib.stride_tricks.as_strided(np.zeros(1, dtype), shape, (0,) * len(shape))


@pytest.mark.parametrize(
    "shape", [(1, 2**32 + 10), (2**32 + 10, 1), (1, 2**31 + 3), (2**31 + 3, 1), (2**16, 2**16)]
)
@pytest.mark.parametrize("dtype", [np.uint8, np.bool_])
def test_obstacle_map_refuses_huge_shapes_before_copying(
    shape: tuple[int, int], dtype: type
) -> None:
    view = _huge_view(shape, dtype)  # not contiguous: a copy would allocate all of it
    with pytest.raises(
        ValueError, match=r"bitmap of \d+ x \d+ pixels.*above the limit of 67108864"
    ):
        h.ObstacleMap(view, edge=h.MapEdge.FREE)
    with pytest.raises(ValueError, match=r"kMaxMapPixels"):
        h.make_problem(view, edge="free")


@pytest.mark.parametrize("shape", [(2**32 + 3, 1, 3), (1, 2**31 + 3, 3), (2**14, 2**14, 3)])
def test_segment_colours_refuses_huge_shapes_before_copying(shape: tuple[int, int, int]) -> None:
    with pytest.raises(ValueError, match=r"image of \d+ x \d+ pixels.*above the limit"):
        h.segment_colours(_huge_view(shape))


def test_segment_colours_checks_the_channels_before_copying() -> None:
    with pytest.raises(ValueError, match=r"image must have shape \(H, W, 3\), got 4294967296"):
        h.segment_colours(_huge_view((2, 2, 2**32)))


def test_a_map_at_the_limit_is_still_accepted() -> None:
    obstacle_map = h.ObstacleMap(np.zeros((1, 2**16), np.uint8), edge=h.MapEdge.FREE)
    assert obstacle_map.shape == (1, 2**16)


def test_batch_fitness_refuses_more_vertices_than_the_limit() -> None:
    problem = h.make_problem(np.zeros((10, 10), np.uint8), edge="free")
    paths = np.broadcast_to(np.zeros(2), (1, 2**20 + 1, 2))
    with pytest.raises(ValueError, match=r"vertex count N is 1048577, above the limit of 1048576"):
        h.batch_fitness(problem, paths)


# --------------------------------------------------------------------------------------------
# 5. Field charges or a finish line that would give NaN or infinite fields are refused up
# front, naming the parameter; so are swarm coefficients that overflow.


@pytest.mark.parametrize(
    ("field", "value", "named"),
    [
        ("k_region", 1e-300, "k_region"),
        ("k_region", 1e-25, "k_region"),
        ("q_robot", 1e300, "q_robot"),
        ("q_line", 1e300, "q_line"),
    ],
)
def test_field_config_refuses_overflowing_charges(field: str, value: float, named: str) -> None:
    config = h.FieldConfig()
    with pytest.raises(ValueError, match=rf"{named}.*above the limit of 1e\+30"):
        setattr(config, field, value)
        config.validate()
    with pytest.raises(ValueError, match=named):
        h.FieldConfig(**{field: value})


def test_field_config_charges_below_the_limit_give_a_finite_field() -> None:
    problem = h.default_problem()
    for kwargs in ({"k_region": 1e-15}, {"q_robot": 1e20}, {"q_line": 1e25}, {"q_robot": 1e-300}):
        field = h.compute_potential_field(problem.map, problem.finish, h.FieldConfig(**kwargs))
        for part in (field.net, field.attraction, field.repulsion):
            assert np.isfinite(np.asarray(part)).all(), kwargs


@pytest.mark.parametrize("far", [1e200, -1e13, 1e13])
def test_a_far_finish_line_is_refused(far: float) -> None:
    problem = h.default_problem()
    with pytest.raises(ValueError, match=r"\|finish\.b\.x\|.*kMaxFieldCoordinate"):
        h.compute_potential_field(problem.map, h.Segment((0.0, 0.0), (far, 0.0)))


def test_a_finish_line_far_outside_the_map_still_gives_a_finite_field() -> None:
    problem = h.default_problem()
    field = h.compute_potential_field(problem.map, h.Segment((0.0, -1e11), (1e11, -1e11)))
    assert np.isfinite(np.asarray(field.net)).all()


@pytest.mark.parametrize("name", ["inertia", "cognitive", "social"])
def test_pso_coefficients_that_overflow_are_refused(name: str) -> None:
    values = {"inertia": 0.4, "cognitive": 2.0, "social": 2.0, name: 1e307}
    config = h.PlannerConfig()
    config.pso = h.PsoParams(values["inertia"], values["cognitive"], values["social"])
    with pytest.raises(ValueError, match=rf"pso\.{name} is 1e\+307, above the limit of 1000000"):
        config.validate()


def test_huge_pso_coefficients_no_longer_reach_a_non_finite_vertex() -> None:
    config = h.PlannerConfig(iterations=5)
    config.pso = h.PsoParams(1e307, 1e307, 1e307)
    with pytest.raises(ValueError, match=r"pso\.inertia"):
        h.plan(h.default_problem(), config, "h-pso", seed=1)
    config.pso = h.PsoParams(1e6, 1e6, 1e6)  # at the limit: the velocity clamp keeps it finite
    result = h.plan(h.default_problem(), config, "h-pso", seed=1)
    assert np.isfinite(result.path).all()


# --------------------------------------------------------------------------------------------
# 7. path_clearance reads the map's snapshot, as the planner and the fitness do.


def test_path_clearance_ignores_writes_after_the_map_was_built() -> None:
    from hpso_cpp import measures

    bitmap = np.zeros((40, 40), np.uint8)
    bitmap[20, 5] = 1
    obstacle_map = h.ObstacleMap(bitmap, edge=h.MapEdge.FREE)  # views bitmap without copying
    path = np.array([[30.0, 39.0], [30.0, 0.0]])
    before = measures.path_clearance(obstacle_map, path)
    bitmap[20, 30] = 1  # a write the map does not see
    after = measures.path_clearance(obstacle_map, path)
    assert before == after == 25.0
    problem = h.make_problem(
        obstacle_map, start=(30.0, 39.0), finish=(30.0, 0.0), safety_width=2, edge="free"
    )
    assert h.path_fitness(problem, path).collision_free  # the fitness agrees
    assert measures.path_clearance(bitmap, path) == 0.0  # the array itself is read as it is


# --------------------------------------------------------------------------------------------
# 8. load_ros_map's thresholds and resolution; the CLI's --min-success and --resolution.


def _ros_map(tmp_path: pytest.TempPathFactory, **meta: object) -> str:
    from pathlib import Path

    import cv2

    folder = Path(str(tmp_path))
    image = np.full((8, 10), 254, np.uint8)
    image[2:4, 3:6] = 0
    cv2.imwrite(str(folder / "map.pgm"), image)
    fields = {
        "image": "map.pgm",
        "resolution": 0.05,
        "origin": [0.0, 0.0, 0.0],
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
        "negate": 0,
    }
    fields.update(meta)
    lines = [f"{key}: {value}" for key, value in fields.items()]
    (folder / "map.yaml").write_text("\n".join(lines) + "\n")
    return str(folder / "map.yaml")


def test_load_ros_map_accepts_the_usual_thresholds(tmp_path: pytest.TempPathFactory) -> None:
    from hpso_cpp import loaders

    loaded = loaders.load_ros_map(_ros_map(tmp_path))
    assert int(loaded.bitmap.sum()) == 6


@pytest.mark.parametrize(
    ("meta", "message"),
    [
        ({"occupied_thresh": 0.196, "free_thresh": 0.65}, r"'free_thresh' \(0.65\) must be below"),
        ({"occupied_thresh": 0.5, "free_thresh": 0.5}, r"'free_thresh' \(0.5\) must be below"),
        ({"free_thresh": -0.1}, r"'free_thresh' is a probability.*\[0, 1\], got -0.1"),
        ({"occupied_thresh": 1.5}, r"'occupied_thresh' is a probability.*\[0, 1\], got 1.5"),
        ({"resolution": "1.0e-320"}, r"'resolution' must be at least 1e-09 m/px, got 9.99989e-321"),
        ({"resolution": 0.0}, r"'resolution' must be at least 1e-09 m/px, got 0"),
    ],
)
def test_load_ros_map_refuses_bad_thresholds_and_resolutions(
    tmp_path: pytest.TempPathFactory, meta: dict[str, object], message: str
) -> None:
    from hpso_cpp import loaders

    with pytest.raises(ValueError, match=message):
        loaders.load_ros_map(_ros_map(tmp_path, **meta))


def test_cli_validate_refuses_a_nan_min_success(capsys: pytest.CaptureFixture[str]) -> None:
    from hpso_cpp.cli import main

    for value in ("nan", "-0.5", "1.5"):
        assert main(["validate", "--min-success", value]) == 2
        assert "--min-success must be a success rate in [0, 1]" in capsys.readouterr().err


@pytest.mark.parametrize("suffix", [".png", ".npy"])
@pytest.mark.parametrize("resolution", ["0", "-0.01"])
def test_cli_field_refuses_a_zero_resolution_on_images_and_arrays(
    tmp_path: pytest.TempPathFactory,
    capsys: pytest.CaptureFixture[str],
    suffix: str,
    resolution: str,
) -> None:
    from pathlib import Path

    import cv2

    from hpso_cpp.cli import main

    bitmap = np.zeros((30, 20), np.uint8)
    bitmap[10:12, 5:15] = 1
    map_file = Path(str(tmp_path)) / f"map{suffix}"
    if suffix == ".npy":
        np.save(map_file, bitmap)
    else:
        cv2.imwrite(str(map_file), np.where(bitmap != 0, 0, 255).astype(np.uint8))
    out = Path(str(tmp_path)) / "out.png"
    assert main(["field", str(map_file), "--resolution", resolution, "--out", str(out)]) == 2
    assert "resolution" in capsys.readouterr().err
    assert not out.exists()


# --------------------------------------------------------------------------------------------
# 10. The resource policy: sizes that would exhaust memory are refused up front.


def test_refine_path_refuses_a_sample_spacing_that_exhausts_memory() -> None:
    problem = h.make_problem(
        np.zeros((60, 40), np.uint8), start=(20.0, 59.0), safety_width=4.0, edge="free"
    )
    context = h.PlanningContext(problem)
    path = np.array([[20.0, 59.0], [5.0, 30.0], [20.0, 0.0]])
    config = h.RefineConfig()
    config.sample_spacing = 1e-6
    with pytest.raises(
        ValueError,
        match=r"refinement's samples .*refine\.sample_spacing 1e-06 px.*above the limit of "
        r"4194304 \(kMaxRefineSamples in hpso/limits\.hpp; use a larger refine\.sample_spacing",
    ):
        h.refine_path(context, path, config)
    config.sample_spacing = 1e-4  # about 650 000 samples: within the limit
    refined, stats = h.refine_path(context, path, config)
    assert stats.refined


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"vertices": 2**30 + 1}, r"vertices \(N\) is 1073741825, above the limit of 1048576"),
        (
            {"particles": 43_920_703, "iterations": 5, "record_history": False},
            r"particles x vertices \(M x N = 43920703 x 8\) is 351365624.*kMaxSwarmPoints",
        ),
        (
            {"iterations": 10**9, "time_budget_ms": 5, "record_history": True},
            r"history rows .* is 4000000004, above the limit of 4194304 \(kMaxHistoryRows.*"
            r"record_history=False",
        ),
        (
            {"iterations": 3000, "snapshot_iterations": list(range(3001)), "particles": 1000},
            r"snapshot points .*kMaxSnapshotPoints",
        ),
    ],
)
def test_planner_config_refuses_memory_beyond_the_limits(
    kwargs: dict[str, object], message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        h.PlannerConfig(**kwargs).validate()  # type: ignore[arg-type]


def test_a_long_budgeted_plan_without_history_is_still_accepted() -> None:
    config = h.PlannerConfig(iterations=10**9, time_budget_ms=5, record_history=False)
    config.validate()
    result = h.plan(h.default_problem(), config, "h-pso", seed=1)
    assert result.status == h.PlanStatus.BUDGET


# --------------------------------------------------------------------------------------------
# 9. the closed loop's worker processes receive the whole PlannerConfig.


def test_vision_batch_workers_receive_every_planner_field() -> None:
    import pickle

    from hpso_cpp.walking.loop import LoopConfig
    from hpso_cpp.walking.vision_batch import _portable, _restore

    planner = h.PlannerConfig(
        corridor_seed=True,
        corridor_spread=5.0,
        refine=True,
        stall_iterations=5,
        corridor=h.CorridorConfig(cell=3),
        fuzzy=h.FuzzyConfig(w_big=0.7),
        pso=h.PsoParams(0.5, 1.5, 2.5),
        refinement=h.RefineConfig(sample_spacing=0.75),
    )
    config = LoopConfig(planner_config=planner)
    portable, fields = _portable(config)
    # what a worker process gets: both parts pickled, then put together again
    restored = _restore(*pickle.loads(pickle.dumps((portable, fields))))
    assert restored.planner_config == planner
    assert restored.planner_config is not planner
    assert restored == dataclasses.replace(config, planner_config=restored.planner_config)


# --------------------------------------------------------------------------------------------
# 12. The CLI ends with one message, never a traceback or a library's log lines.


def _cli(args: list[str], capfd: pytest.CaptureFixture[str]) -> tuple[int, str]:
    """main(args)'s exit status and everything written on file descriptor 2."""
    from hpso_cpp.cli import main

    status = main(args)
    err = capfd.readouterr().err
    assert "Traceback" not in err
    return status, err


def _only_the_message(err: str, command: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"hpso {command}: error: "), err
    return lines[0]


def _write_huge_headers(folder: object) -> list[str]:
    """Image files whose headers declare 100000 x 100000 pixels, each a few bytes long."""
    import struct
    import zlib
    from pathlib import Path

    base = Path(str(folder))
    (base / "huge.pgm").write_bytes(b"P5\n# a comment\n100000 100000\n255\n" + bytes(100))
    ihdr = struct.pack(">IIBBBBB", 100000, 100000, 8, 0, 0, 0, 0)
    chunk = b"IHDR" + ihdr
    png = b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + chunk
    (base / "huge.png").write_bytes(png + struct.pack(">I", zlib.crc32(chunk)) + bytes(100))
    bmp = b"BM" + bytes(16) + struct.pack("<ii", 100000, -100000) + bytes(100)
    (base / "huge.bmp").write_bytes(bmp)
    return [str(base / name) for name in ("huge.pgm", "huge.png", "huge.bmp")]


def test_image_header_sizes_are_read_without_decoding(tmp_path: pytest.TempPathFactory) -> None:
    from pathlib import Path

    from hpso_cpp import loaders

    for file in _write_huge_headers(tmp_path):
        assert loaders.image_header_size(Path(file)) == (100000, 100000)
        with pytest.raises(ValueError, match=r"declares 100000 x 100000 pixels.*kMaxMapPixels"):
            loaders.load_image(file)


def test_cli_refuses_an_image_header_beyond_the_map_limit(
    tmp_path: pytest.TempPathFactory, capfd: pytest.CaptureFixture[str]
) -> None:
    from pathlib import Path

    files = _write_huge_headers(tmp_path)
    out = str(Path(str(tmp_path)) / "out.png")
    for file in files:
        status, err = _cli(["field", file, "--out", out], capfd)
        assert status == 2
        assert "declares 100000 x 100000 pixels, above the map limit" in _only_the_message(
            err, "field"
        )
    yaml_file = Path(str(tmp_path)) / "map.yaml"
    yaml_file.write_text(
        "image: huge.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\nnegate: 0\n"
    )
    status, err = _cli(["field", str(yaml_file), "--out", out], capfd)
    assert status == 2
    assert "referred to by ROS map YAML" in _only_the_message(err, "field")


@pytest.mark.parametrize("damage", ["data", "truncated", "header"])
def test_cli_a_corrupt_png_gives_one_line_without_decoder_logs(
    tmp_path: pytest.TempPathFactory, capfd: pytest.CaptureFixture[str], damage: str
) -> None:
    from pathlib import Path

    import cv2

    folder = Path(str(tmp_path))
    image = np.full((50, 40), 255, np.uint8)
    image[10:20, 5:30] = 0
    cv2.imwrite(str(folder / "ok.png"), image)
    data = (folder / "ok.png").read_bytes()
    broken = {
        "data": data[:60] + bytes(40) + data[100:],
        "truncated": data[: len(data) // 2],
        "header": data[:8] + bytes(30) + data[38:],
    }[damage]
    (folder / "bad.png").write_bytes(broken)
    status, err = _cli(["field", str(folder / "bad.png"), "--out", str(folder / "o.png")], capfd)
    assert status == 2
    line = _only_the_message(err, "field")
    assert "could not be decoded by OpenCV" in line
    assert "[ WARN" not in err and "[ERROR" not in err


def test_cli_a_fine_resolution_names_the_map_limit(
    tmp_path: pytest.TempPathFactory, capfd: pytest.CaptureFixture[str]
) -> None:
    from pathlib import Path

    out = str(Path(str(tmp_path)) / "out.png")
    status, err = _cli(["field", "--resolution", "0.0001", "--out", out], capfd)
    assert status == 2
    assert "above the limit of 67108864 (kMaxMapPixels" in _only_the_message(err, "field")


@pytest.mark.parametrize("option", ["--iterations", "--particles", "--vertices", "--restarts"])
@pytest.mark.parametrize("value", ["3000000000", "-3000000000", str(10**30)])
def test_cli_integers_beyond_int32_name_the_option_without_a_signature_dump(
    capfd: pytest.CaptureFixture[str], option: str, value: str
) -> None:
    status, err = _cli(["plan", option, value], capfd)
    assert status == 2
    line = _only_the_message(err, "plan")
    assert "must be an integer in [-2147483648, 2147483647], got" in line
    assert "incompatible function arguments" not in err


def test_config_integers_out_of_range_raise_value_error_naming_the_field() -> None:
    with pytest.raises(ValueError, match=r"PlannerConfig\.iterations must be an integer in"):
        h.PlannerConfig(iterations=2**31)
    config = h.PlannerConfig()
    with pytest.raises(ValueError, match=r"PlannerConfig\.particles must be an integer in"):
        config.particles = -(2**40)
    with pytest.raises(TypeError, match=r"PlannerConfig\.vertices must be an int, got float"):
        config.vertices = 8.0  # type: ignore[assignment]
    with pytest.raises(TypeError, match=r"CorridorConfig\.cell must be an int, got str"):
        h.CorridorConfig(cell="3")  # type: ignore[arg-type]
    config.particles = np.int64(12)  # numpy integers still count as ints
    assert config == h.PlannerConfig(particles=np.int32(12))


def test_cli_an_unreachable_dask_scheduler_fails_fast_with_a_message(
    capfd: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import time

    pytest.importorskip("distributed")
    from hpso_cpp import _runner

    monkeypatch.setattr(_runner, "DASK_CONNECT_TIMEOUT_S", 1.0)
    started = time.perf_counter()
    status, err = _cli(
        ["table5", "--runs", "1", "--fields", "0", "--dask-scheduler", "tcp://127.0.0.1:9"], capfd
    )
    assert time.perf_counter() - started < 15.0
    assert status == 2
    line = _only_the_message(err, "table5")
    assert "--dask-scheduler: no Dask scheduler answered at 'tcp://127.0.0.1:9' within 1 s" in line


# --------------------------------------------------------------------------------------------
# The walking tick rate is part of the resource policy.


@pytest.mark.parametrize(
    ("tick_hz", "time_limit", "message"),
    [
        (1e6, 180.0, r"tick_hz is 1e\+06, above the limit of 1000 .*MAX_TICK_HZ in "),
        (1000.0, 1e5, r"tick_hz x time_limit .* above the limit of 1048576 \(MAX_TRIAL_TICKS"),
        (10.0, 180.0, r"tick_hz must be at least 30"),
    ],
)
def test_walking_tick_rates_beyond_the_limits_are_refused_up_front(
    tick_hz: float, time_limit: float, message: str
) -> None:
    pytest.importorskip("pybullet")
    from hpso_cpp import fields
    from hpso_cpp.walking.loop import LoopConfig
    from hpso_cpp.walking.trial import run_trial

    field = fields.default_field()
    path = np.array([field.start, (field.start[0], 0.2)])
    with pytest.raises(ValueError, match=message):
        run_trial(field, path, tick_hz=tick_hz, time_limit=time_limit)
    with pytest.raises(ValueError, match=message):
        LoopConfig(tick_hz=tick_hz, time_limit=time_limit)


def test_a_field_raster_beyond_the_map_limit_is_refused_before_allocating() -> None:
    import resource

    from hpso_cpp import fields

    field = fields.default_field()
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with pytest.raises(ValueError, match=r"field raster of [0-9]+ x 35000 px.*kMaxMapPixels"):
        field.rasterise(0.0001)
    grown_mb = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024
    assert grown_mb < 100  # the 1.5 GB raster was never allocated
