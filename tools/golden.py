"""Fingerprints of the planners' output, to show that a refactoring changes no result.

    python tools/golden.py write golden.json     # before the change
    python tools/golden.py compare golden.json   # after it: exit 1 and name what differs

It plans with every method of Table 3 and with the corridor and refinement variants on the
default field and six generated fields (adult and kid), several seeds each, history on (and
off for the PSO family, which then scores lazily), and
records each plan's path, fitness, status, counters and history arrays as hashes of their
bytes (floats compared bit for bit). It also runs the refinement stage and the corridor
search on their own and `hpso_bench plan` (when build/dev/hpso_bench exists), whose JSON it
keeps without the timing fields.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from hpso_cpp.experiments.golden import collect, differences

BENCH = Path(__file__).resolve().parents[1] / "build" / "dev" / "hpso_bench"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("action", choices=["write", "compare"])
    parser.add_argument("file", type=Path)
    parser.add_argument(
        "--no-reachability",
        action="store_true",
        help="plan without the reachability check (the same fingerprints where a way exists)",
    )
    args = parser.parse_args(argv)
    now = collect(BENCH, check_reachability=not args.no_reachability)
    if args.action == "write":
        args.file.write_text(json.dumps(now, indent=1, sort_keys=True) + "\n")
        print(f"wrote {len(now)} fingerprints to {args.file}")
        return 0
    before = json.loads(args.file.read_text())
    now = json.loads(json.dumps(now))
    differ = differences(before, now)
    for key in differ[:20]:
        print(f"differs: {key}\n  before {before.get(key)}\n  now    {now.get(key)}")
    print(f"{len(now)} fingerprints, {len(differ)} differ")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
