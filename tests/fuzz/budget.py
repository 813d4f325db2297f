"""How hard the fuzz tests try: a short deterministic run in `make test`, a long random one
when SEACABIN_FUZZ_EXAMPLES is set (`make fuzz`)."""

from __future__ import annotations

import os
from datetime import timedelta

from hypothesis import HealthCheck, settings

LONG = "SEACABIN_FUZZ_EXAMPLES" in os.environ
EXAMPLES = int(os.environ.get("SEACABIN_FUZZ_EXAMPLES", "200"))

# A deadline per example is the hang check: every input is bounded in size (a few KiB), so a
# reader that needs more than this for one of them is looping, not working. Generous, so that a
# loaded CI machine never fails it by being slow.
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=timedelta(seconds=10),
    derandomize=not LONG,  # make test: the same inputs every run; make fuzz: new ones
    database=None if not LONG else settings.default.database,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
