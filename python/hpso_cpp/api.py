"""Deprecated alias of :mod:`hpso_cpp.problems`, importable for one more release."""

from __future__ import annotations

import sys

from hpso_cpp import problems

sys.modules[__name__] = problems
