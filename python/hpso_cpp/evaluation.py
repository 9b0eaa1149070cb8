"""Deprecated alias of :mod:`hpso_cpp.experiments.table5`, importable for one more release."""

from __future__ import annotations

import sys

from hpso_cpp.experiments import table5

sys.modules[__name__] = table5
