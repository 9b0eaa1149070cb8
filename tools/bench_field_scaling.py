"""Scaling of the potential field: map side and obstacle count (``hpso_bench field``).

Runs ``build/dev/hpso_bench field --json`` on generated maps: 8 thin walls on square maps of
side 100 to 4000 px, and 1 to 40 000 single-pixel specks on 1000 x 1000 px; prints a
markdown table of the medians (the default field, the exact sum, the planning context and the
reference implementation, measured in one process per map), the default field's error against
the reference (repulsion max in q_R q_L, net direction's p99 in degrees) and the growth
exponent of each series, the least-squares slope of log(time) over log(pixels) or
log(components).

    .venv/bin/python tools/bench_field_scaling.py [--repeats 7] [--bench build/dev/hpso_bench]
"""

from __future__ import annotations

import argparse

from hpso_cpp.experiments import field_scaling


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bench", default="build/dev/hpso_bench")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--reference-repeats", type=int, default=1)
    a = parser.parse_args()
    if a.repeats < 1 or a.reference_repeats < 1:
        parser.error(
            "--repeats and --reference-repeats must be at least 1 (the error columns "
            "compare with the reference)"
        )
    print(field_scaling.markdown(field_scaling.measure(a.bench, a.repeats, a.reference_repeats)))


if __name__ == "__main__":
    main()
