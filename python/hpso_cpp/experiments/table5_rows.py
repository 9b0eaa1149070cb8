"""The rows of the paper's Table 5 and the paper's own numbers (:mod:`.table5` runs them)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import NamedTuple

__all__ = [
    "ALL_ROWS",
    "PAPER_TABLE5",
    "REFINED_ROWS",
    "TABLE5_ROWS",
    "PaperRow",
    "Row",
    "select_rows",
]


@dataclass(frozen=True)
class Row:
    """One row of Table 5: a method and, for the hybrids, the fuzzy output w_B.

    Attributes
    ----------
    method : str
        Method label (``'h-pso'``, ``'pso-pfn'``, ...).
    w_big : float or None
        w_B of the fuzzy controller for ``'h-pso'`` and ``'h-gsa'``; None for the others
        (they have no controller).
    refine : bool
        Not in the paper: the refinement stage after the E iterations
        (``PlannerConfig.refine``).
    corridor : bool
        Not in the paper: the corridor search seeds the swarm (``PlannerConfig.corridor_seed``).
    """

    method: str
    w_big: float | None = None
    refine: bool = False
    corridor: bool = False

    @property
    def stages(self) -> str:
        """The stages not in the paper, as a suffix: ``''``, ``'+refine'``,
        ``'+corridor+refine'``."""
        return ("+corridor" if self.corridor else "") + ("+refine" if self.refine else "")

    @property
    def label(self) -> str:
        """The method with its stages: ``'h-pso'``, ``'h-pso+refine'``,
        ``'h-pso+corridor+refine'``."""
        return self.method + self.stages

    @property
    def key(self) -> str:
        """A unique label: ``'h-pso w_B=1.0'``, ``'pso-pfn'``, ``'h-pso+refine w_B=1.0'``."""
        return self.label if self.w_big is None else f"{self.label} w_B={self.w_big:.1f}"

    @property
    def title(self) -> str:
        """The method's name as the paper's table prints it (``'Hybrid PSO'``, ...)."""
        return _TITLES[self.method] + self.stages.replace("+", " + ")


_TITLES: Mapping[str, str] = {
    "h-pso": "Hybrid PSO",
    "pso-pfn": "PSO-PFN",
    "pso-native": "PSO-Native",
    "h-gsa": "Hybrid GSA",
    "gsa-pfn": "GSA-PFN",
    "gsa-native": "GSA-Native",
    "ga-native": "GA-Native",
}
_HYBRIDS = ("h-pso", "h-gsa")
_W_BIG_VALUES = (1.0, 0.9, 0.8, 0.7, 0.6)

#: The rows of the paper's Table 5, in its order.
TABLE5_ROWS: tuple[Row, ...] = (
    *(Row("h-pso", w) for w in _W_BIG_VALUES),
    Row("pso-pfn"),
    Row("pso-native"),
    *(Row("h-gsa", w) for w in _W_BIG_VALUES),
    Row("gsa-pfn"),
    Row("gsa-native"),
    Row("ga-native"),
)

#: Rows that are not in the paper: H-PSO (w_B = 1.0) with the refinement stage, and with the
#: corridor search seeding its swarm as well.
REFINED_ROWS: tuple[Row, ...] = (
    Row("h-pso", 1.0, refine=True),
    Row("h-pso", 1.0, refine=True, corridor=True),
)

#: What ``'all'`` selects: the paper's rows, then ours.
ALL_ROWS: tuple[Row, ...] = TABLE5_ROWS + REFINED_ROWS


class PaperRow(NamedTuple):
    """One row of the paper's Table 5 (100 runs on the paper's own map)."""

    success_rate: float  #: percent
    final_fitness: float
    convergence_iteration: int
    kbias_iteration: int | None  #: blank in the paper (the average never exceeds K_Bias)
    run_time_s: float  #: seconds for the 100 runs


#: The paper's Table 5 ("Analysis of the simulation result", section 4.1 of the H-PSO paper,
#: ``paper/hpso_paper.txt`` in the shared folder), keyed by :attr:`Row.key`. Blank cells of
#: the "Fitness > K_Bias iteration" column are None; they are exactly the rows whose final
#: averaged fitness is below K_Bias = 400.
PAPER_TABLE5: Mapping[str, PaperRow] = {
    "h-pso w_B=1.0": PaperRow(100, 494.468, 8, 7, 21.701),
    "h-pso w_B=0.9": PaperRow(100, 494.497, 10, 7, 21.568),
    "h-pso w_B=0.8": PaperRow(100, 494.471, 12, 8, 21.407),
    "h-pso w_B=0.7": PaperRow(100, 494.369, 13, 9, 21.711),
    "h-pso w_B=0.6": PaperRow(100, 494.297, 14, 10, 21.574),
    "pso-pfn": PaperRow(100, 494.177, 16, 11, 21.762),
    "pso-native": PaperRow(89, 451.097, 37, 32, 20.231),
    "h-gsa w_B=1.0": PaperRow(66, 357.755, 8, None, 32.706),
    "h-gsa w_B=0.9": PaperRow(94, 467.451, 31, 24, 32.872),
    "h-gsa w_B=0.8": PaperRow(89, 447.948, 21, 20, 32.494),
    "h-gsa w_B=0.7": PaperRow(76, 396.968, 20, None, 32.641),
    "h-gsa w_B=0.6": PaperRow(54, 310.965, 17, None, 32.884),
    "gsa-pfn": PaperRow(54, 311.182, 13, None, 31.930),
    "gsa-native": PaperRow(34, 230.226, 59, None, 30.231),
    "ga-native": PaperRow(100, 494.299, 37, 14, 26.567),
}


def select_rows(selection: str | Iterable[str] = "all") -> tuple[Row, ...]:
    """The rows of :data:`ALL_ROWS` named by ``selection``, in the table's order.

    Parameters
    ----------
    selection
        ``'all'`` (the paper's rows and :data:`REFINED_ROWS`), ``'paper'`` (the paper's
        only), or method labels and row keys (``'h-pso'`` selects its five w_B rows,
        ``'h-pso w_B=0.8'`` or ``'h-pso@0.8'`` one of them, ``'h-pso+refine'`` and
        ``'h-pso+corridor+refine'`` the rows with our stages), as an iterable or one
        comma-separated string.

    Raises
    ------
    ValueError
        For an unknown name, or when nothing is selected.
    """
    names = selection.split(",") if isinstance(selection, str) else list(selection)
    wanted = {name.strip().lower().replace("_", "-") for name in names if name.strip()}
    if "all" in wanted:
        return ALL_ROWS
    if "paper" in wanted:
        wanted = (wanted - {"paper"}) | {row.key.replace("_", "-").lower() for row in TABLE5_ROWS}
    chosen: set[Row] = set()
    for name in wanted:
        label, at, w = name.partition("@")
        matches = [
            row
            for row in ALL_ROWS
            if row.label == name
            or row.key.replace("_", "-").lower() == name
            or (at and row.label == label and row.w_big is not None and _same_w(row.w_big, w))
        ]
        if not matches:
            known = ", ".join(dict.fromkeys(row.label for row in ALL_ROWS))
            raise ValueError(f"unknown row {name!r}; use 'all', 'paper' or methods among {known}")
        chosen.update(matches)
    if not chosen:
        raise ValueError("no rows selected")
    return tuple(row for row in ALL_ROWS if row in chosen)


def _same_w(w_big: float, text: str) -> bool:
    try:
        return abs(float(text) - w_big) < 1e-9
    except ValueError:
        return False
