"""A yaw gyro for the gait simulation: the IMU heading a humanoid integrates from its gyro.

The robot reads its yaw from a MEMS gyro integrated over time. The reading drifts away from the
true heading by two effects, both seeded:

- *White rate noise* (angle random walk): over an interval ``dt`` the integrated angle gains a
  Gaussian error of standard deviation ``noise_density * sqrt(dt)``.
- *Bias*: a constant rate error per trial, drawn once with standard deviation ``bias``, that
  adds ``bias * dt`` per interval (what remains of the turn-on offset after the robot averaged
  the gyro standing still before the start).

Default figures: the Bosch Sensortec BMI088 gyroscope (datasheet BST-BMI088-DS001, table
"Gyroscope ... output noise density", 0.014 deg/s/sqrt(Hz); the product page quotes a bias
stability below 2 deg/h, used here as the residual bias's standard deviation). Angles are
radians, counter-clockwise positive seen from above (z up), as in
:mod:`hpso_cpp.navigation`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hpso_cpp._checks import non_negative, real
from hpso_cpp._config_dict import ConfigDict

__all__ = ["BMI088_BIAS_DEG_PER_HOUR", "BMI088_NOISE_DENSITY", "ImuConfig", "YawGyro"]

#: BMI088 gyroscope output noise density, deg/s/sqrt(Hz) (datasheet BST-BMI088-DS001).
BMI088_NOISE_DENSITY = 0.014
#: BMI088 gyroscope bias stability, deg/h (Bosch Sensortec product page: below 2 deg/h).
BMI088_BIAS_DEG_PER_HOUR = 2.0


@dataclass(frozen=True)
class ImuConfig(ConfigDict):
    """Error model of the yaw gyro.

    Attributes
    ----------
    noise_density : float
        White rate noise, deg/s/sqrt(Hz) (default: BMI088, 0.014).
    bias_deg_per_hour : float
        Standard deviation of the per-trial residual rate bias, deg/h (default: BMI088, 2).
    """

    noise_density: float = BMI088_NOISE_DENSITY
    bias_deg_per_hour: float = BMI088_BIAS_DEG_PER_HOUR

    def __post_init__(self) -> None:
        non_negative(self.noise_density, "noise_density")
        non_negative(self.bias_deg_per_hour, "bias_deg_per_hour")


class YawGyro:
    """The integrated yaw of one trial.

    Parameters
    ----------
    config : ImuConfig
    rng : numpy.random.Generator
        The IMU's own random stream (the bias is its first draw).
    initial_yaw : float
        The reading at the start, radians (the true yaw; the error starts at zero).
    """

    def __init__(self, config: ImuConfig, rng: np.random.Generator, initial_yaw: float) -> None:
        if not isinstance(config, ImuConfig):
            raise TypeError(f"config must be an ImuConfig, got {type(config).__name__}")
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy Generator, got {type(rng).__name__}")
        self.config = config
        self._rng = rng
        self.bias = float(rng.standard_normal()) * math.radians(config.bias_deg_per_hour) / 3600.0
        self._density = math.radians(config.noise_density)
        self._yaw = real(initial_yaw, "initial_yaw")
        self.error = 0.0

    @property
    def yaw(self) -> float:
        """The current reading, radians (not wrapped)."""
        return self._yaw

    def update(self, true_change: float, dt: float) -> float:
        """Integrate a true yaw change over ``dt`` seconds; returns the new reading."""
        change = real(true_change, "true_change")
        duration = non_negative(dt, "dt")
        error = self.bias * duration + self._density * math.sqrt(duration) * float(
            self._rng.standard_normal()
        )
        self.error += error
        self._yaw += change + error
        return self._yaw
