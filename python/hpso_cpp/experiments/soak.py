"""The soak benchmark (``tools/soak.py``): many plans, planning contexts and walking trials in
one process, with the resident set size (RSS) sampled as they run, to show that memory stays
flat once the first calls have warmed the allocators and caches.

Each phase runs its calls in equal rounds and records the RSS after every round; the phase's
drift is the last round's RSS minus the RSS after the warm-up rounds (the first tenth).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from hpso_cpp import _core
from hpso_cpp._runner import machine
from hpso_cpp.planning import plan, plan_batch
from hpso_cpp.problems import make_problem

#: Allowed growth of the RSS after warm-up, bytes.
RSS_TOLERANCE = 5 * 1024 * 1024


def rss_bytes() -> int:
    """The resident set size of this process (Linux /proc/self/status), bytes."""
    with open("/proc/self/status", encoding="ascii") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    raise OSError("no VmRSS line in /proc/self/status")


@dataclass(frozen=True)
class PhaseReport:
    """The RSS record of one phase."""

    name: str
    calls: int
    seconds: float
    rss_before: int
    rss_warm: int
    rss_peak_after_warm: int
    rss_end: int

    @property
    def drift(self) -> int:
        """RSS at the end minus RSS after warm-up, bytes."""
        return self.rss_end - self.rss_warm

    @property
    def flat(self) -> bool:
        return self.rss_peak_after_warm - self.rss_warm <= RSS_TOLERANCE


def run_phase(
    name: str, rounds: int, calls_per_round: int, call: Callable[[int], None]
) -> PhaseReport:
    """``call(k)`` for each round k, RSS sampled after each round."""
    before = rss_bytes()
    started = time.perf_counter()
    samples = []
    for k in range(rounds):
        call(k)
        samples.append(rss_bytes())
    warm = max(1, rounds // 10)
    return PhaseReport(
        name,
        rounds * calls_per_round,
        time.perf_counter() - started,
        before,
        samples[warm - 1],
        max(samples[warm - 1 :]),
        samples[-1],
    )


def _small_map(seed: int, height: int = 60, width: int = 40) -> np.ndarray:
    rng = np.random.default_rng(seed)
    bitmap = (rng.random((height, width)) < 0.02).astype(np.uint8)
    bitmap[height - 3 :, :] = 0
    return bitmap


def plans_phase(plans: int, batch: int = 1000) -> PhaseReport:
    """``plans`` H-PSO plans (10 particles, 8 vertices, 10 iterations, history recorded) on
    one 60 x 40 map, by plan_batch in batches of ``batch`` on one shared context, one thread
    per core."""
    problem = make_problem(_small_map(1), start=(20.0, 59.0), safety_width=3.0)
    context = _core.PlanningContext(problem)
    config = _core.PlannerConfig(iterations=10)
    rounds = max(1, plans // batch)

    def call(k: int) -> None:
        plan_batch(context, range(k * batch, (k + 1) * batch), config, "h-pso")

    return run_phase("plans (plan_batch of 1 000, one context)", rounds, batch, call)


def contexts_phase(contexts: int, per_round: int = 20) -> PhaseReport:
    """``contexts`` planning contexts on fresh 120 x 90 maps (field, fitness tables), each
    planned on once (10 iterations)."""
    config = _core.PlannerConfig(iterations=10, record_history=False)
    rounds = max(1, contexts // per_round)

    def call(k: int) -> None:
        for j in range(per_round):
            seed = k * per_round + j
            problem = make_problem(_small_map(seed, 120, 90), start=(45.0, 119.0), safety_width=4)
            context = _core.PlanningContext(problem)
            plan(context, config, "h-pso", seed)

    return run_phase("contexts (120 x 90 map, one plan each)", rounds, per_round, call)


def trials_phase(trials: int, per_round: int = 5) -> PhaseReport:
    """``trials`` kinematic walking trials of one H-PSO plan on the built-in field, in one
    walking session (PyBullet world)."""
    from hpso_cpp.fields import default_field
    from hpso_cpp.problems import problem_from_field
    from hpso_cpp.walking import paths_to_field
    from hpso_cpp.walking.trial import WalkingSession, run_trial

    field = default_field()
    result = plan(problem_from_field(field, 0.01), None, "h-pso", 1)
    path = paths_to_field(np.asarray(result.path), 0.01)
    rounds = max(1, trials // per_round)
    with WalkingSession(field) as session:

        def call(k: int) -> None:
            for j in range(per_round):
                run_trial(session, path, seed=k * per_round + j)

        return run_phase("walking trials (one session)", rounds, per_round, call)


def report_lines(plans: int, contexts: int, trials: int) -> Iterator[str]:
    """The Markdown report: one row per phase, all in this process."""
    yield f"Machine: {machine()}"
    yield ""
    yield (
        "| phase | calls | time s | RSS before MB | RSS after warm-up MB | peak after warm-up "
        "MB | RSS end MB | drift MB | flat within 5 MB |"
    )
    yield "|---|---:|---:|---:|---:|---:|---:|---:|---|"
    mb = 1024.0 * 1024.0
    for phase in (plans_phase(plans), contexts_phase(contexts), trials_phase(trials)):
        yield (
            f"| {phase.name} | {phase.calls} | {phase.seconds:.1f} | {phase.rss_before / mb:.1f}"
            f" | {phase.rss_warm / mb:.1f} | {phase.rss_peak_after_warm / mb:.1f} | "
            f"{phase.rss_end / mb:.1f} | {phase.drift / mb:+.2f} | "
            f"{'yes' if phase.flat else 'no'} |"
        )
