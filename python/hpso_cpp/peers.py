"""Deprecated alias of :mod:`hpso_cpp.experiments.peers`, importable for one more release."""

from __future__ import annotations

import sys

from hpso_cpp.experiments import peers

sys.modules[__name__] = peers
