"""Fuzzy controller (Table 1) and behaviour identification (eq. 9) through the binding."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hpso_cpp as h

#: Inputs inside each pure term of the default breakpoints: S, M, B and N, Z, P.
SIGMA = (0.05, 0.4, 0.9)
SIGMA_DOT = (-1.0, 0.0, 1.0)
#: Table 1 as output term names; rows sigma S, M, B, columns sigma_dot N, Z, P.
TABLE_1 = (("S", "S", "M"), ("S", "M", "B"), ("M", "B", "B"))


def singletons(config: h.FuzzyConfig) -> dict[str, float]:
    return {"S": 1.0 - config.w_big, "M": 0.5, "B": config.w_big}


def test_defaults_pin_table_4_and_breakpoints() -> None:
    c = h.FuzzyConfig()
    assert c.w_big == 1.0
    assert c.w_small == 0.0
    assert h.FuzzyConfig.w_medium == 0.5
    assert (c.sigma_small, c.sigma_medium, c.sigma_big) == (0.1, 0.4, 0.7)
    assert (c.sigma_dot_negative, c.sigma_dot_zero, c.sigma_dot_positive) == (-0.5, 0.0, 0.5)
    assert "w_big=1" in repr(c)


@pytest.mark.parametrize("w_big", [1.0, 0.6])
@pytest.mark.parametrize("row", range(3))
@pytest.mark.parametrize("column", range(3))
def test_pure_rule_cells(w_big: float, row: int, column: int) -> None:
    config = h.FuzzyConfig(w_big=w_big)
    expected = singletons(config)[TABLE_1[row][column]]
    assert h.fuzzy_w_field(SIGMA[row], SIGMA_DOT[column], config) == expected


def test_mixed_points_by_hand() -> None:
    # See tests/cpp/test_fuzzy.cpp for the rule strengths behind each value.
    assert h.fuzzy_w_field(0.25, 0.0) == pytest.approx(0.25)
    assert h.fuzzy_w_field(0.55, 0.25) == pytest.approx(0.875)
    assert h.fuzzy_w_field(0.16, -0.4) == pytest.approx(1 / 14)
    weak = h.FuzzyConfig(w_big=0.6)
    assert h.fuzzy_w_field(0.55, 0.25, weak) == pytest.approx(0.575)
    assert h.fuzzy_w_field(0.16, -0.4, config=weak) == pytest.approx(0.58 / 1.4)


def test_memberships_partition_unity() -> None:
    (s, m, b), (n, z, p) = h.fuzzy_memberships(0.61, 0.4)
    assert (s, m, b) == pytest.approx((0.0, 0.3, 0.7))
    assert (n, z, p) == pytest.approx((0.0, 0.2, 0.8))
    rng = np.random.default_rng(7)
    for sigma, sigma_dot in zip(rng.uniform(-0.2, 1.5, 200), rng.uniform(-2.0, 2.0, 200)):
        terms_sigma, terms_dot = h.fuzzy_memberships(float(sigma), float(sigma_dot))
        assert math.fsum(terms_sigma) == pytest.approx(1.0, abs=1e-12)
        assert math.fsum(terms_dot) == pytest.approx(1.0, abs=1e-12)
        assert min(terms_sigma + terms_dot) >= 0.0


@pytest.mark.parametrize("w_big", [1.0, 0.75, 0.6])
def test_control_surface_sweep(w_big: float) -> None:
    config = h.FuzzyConfig(w_big=w_big)
    sigma, sigma_dot = np.meshgrid(
        np.linspace(-0.1, 1.2, 50), np.linspace(-1.0, 1.0, 50), indexing="ij"
    )
    surface = h.fuzzy_w_field(sigma, sigma_dot, config)
    assert surface.shape == (50, 50)
    assert surface.dtype == np.float64
    assert np.all(surface >= config.w_small - 1e-15)
    assert np.all(surface <= w_big + 1e-15)
    # Table 1's rows and columns never decrease, so neither does the surface.
    assert np.all(np.diff(surface, axis=0) >= -1e-12)
    assert np.all(np.diff(surface, axis=1) >= -1e-12)
    assert surface.min() == pytest.approx(config.w_small)
    assert surface.max() == pytest.approx(w_big)
    # Broadcasting agrees with scalar calls.
    assert surface[17, 31] == h.fuzzy_w_field(
        float(sigma[17, 31]), float(sigma_dot[17, 31]), config
    )


@pytest.mark.parametrize("w_big", [0.49, 1.01, -1.0, math.nan])
def test_w_big_outside_range_raises(w_big: float) -> None:
    with pytest.raises(ValueError, match="w_big"):
        h.FuzzyConfig(w_big=w_big)
    config = h.FuzzyConfig()
    config.w_big = w_big  # plain attribute: checked when used
    with pytest.raises(ValueError, match="w_big"):
        h.fuzzy_w_field(0.5, 0.0, config)
    with pytest.raises(ValueError, match="w_big"):
        config.validate()


def test_unordered_breakpoints_raise() -> None:
    with pytest.raises(ValueError, match="sigma_big"):
        h.FuzzyConfig(sigma_medium=0.9)
    with pytest.raises(ValueError, match="sigma_dot_negative"):
        h.FuzzyConfig(sigma_dot_negative=0.0)


@pytest.mark.parametrize(
    ("sigma", "sigma_dot", "name"),
    [
        (math.nan, 0.0, "sigma_ratio"),
        (0.3, math.nan, "sigma_dot_ratio"),
        (math.inf, 0.0, "sigma_ratio"),
    ],
)
def test_non_finite_inputs_raise(sigma: float, sigma_dot: float, name: str) -> None:
    with pytest.raises(ValueError, match=name):
        h.fuzzy_w_field(sigma, sigma_dot)
    with pytest.raises(ValueError, match=name):
        h.fuzzy_memberships(sigma, sigma_dot)
    with pytest.raises(ValueError, match=name):
        h.fuzzy_w_field(np.array([0.2, sigma]), np.array([0.0, sigma_dot]))


def test_swarm_spread_matches_numpy() -> None:
    rng = np.random.default_rng(3)
    for particles, coordinates in [(10, 16), (1, 4), (7, 1), (50, 30)]:
        positions = rng.uniform(0.0, 600.0, (particles, coordinates))
        expected = np.std(positions, axis=0).sum()
        assert h.swarm_spread(positions) == pytest.approx(expected, rel=1e-12, abs=1e-12)
    # Non-contiguous and integer input are converted.
    positions = rng.uniform(-5.0, 5.0, (8, 12))
    assert h.swarm_spread(positions[:, ::2]) == pytest.approx(
        np.std(positions[:, ::2], axis=0).sum()
    )
    ints = np.array([[0, 1], [3, 1], [6, 4]])
    assert h.swarm_spread(ints) == pytest.approx(math.sqrt(6) + math.sqrt(2))


@pytest.mark.parametrize("shape", [(5,), (2, 3, 4), ()])
def test_swarm_spread_wrong_ndim(shape: tuple[int, ...]) -> None:
    with pytest.raises(ValueError, match="positions"):
        h.swarm_spread(np.zeros(shape))


def test_swarm_spread_bad_values() -> None:
    with pytest.raises(ValueError, match="particles"):
        h.swarm_spread(np.zeros((0, 3)))
    with pytest.raises(ValueError, match="positions"):
        h.swarm_spread(np.array([[0.0, math.nan], [1.0, 2.0]]))


def test_behaviour_inputs() -> None:
    assert h.behaviour_inputs(30.0, 40.0, 120.0) == pytest.approx((0.25, -0.25))
    assert h.behaviour_inputs(5.0, 0.0, 0.0) == (0.0, 0.0)
    with pytest.raises(ValueError, match="sigma_prev"):
        h.behaviour_inputs(1.0, math.nan, 1.0)
