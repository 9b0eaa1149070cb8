"""Deprecated alias of :mod:`hpso_cpp.experiments.sweep`, importable for one more release."""

from __future__ import annotations

import sys

from hpso_cpp.experiments import sweep

sys.modules[__name__] = sweep
