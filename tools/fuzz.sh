#!/usr/bin/env bash
# Long fuzzing runs of the property tests (tests/test_fuzz.py and the field-JSON schema test):
# fresh random examples under hypothesis's "fuzz" profile instead of CI's derandomised few.
#
#   bash tools/fuzz.sh                  # 5 000 examples per test
#   HPSO_FUZZ_EXAMPLES=100000 bash tools/fuzz.sh -x
#
# HPSO_FUZZ_TIMEOUT_S (default 3600) ends a test that hangs, with every thread's stack.
# Failing examples are kept in .hypothesis/ and replayed first by the next run.
# Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
export HPSO_HYPOTHESIS_PROFILE=fuzz
export HPSO_FUZZ_TIMEOUT_S="${HPSO_FUZZ_TIMEOUT_S:-3600}"
exec .venv/bin/python -m pytest tests/test_fuzz.py \
  "tests/test_field_spec.py::test_generated_descriptions_get_one_verdict" \
  --hypothesis-show-statistics -q "$@"
