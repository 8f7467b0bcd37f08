"""Example counts for hypothesis tests under the active profile (ledloc.testing.plugin registers them).

A test states the count it needs in CI; ``examples(n)`` is that count under the ``ci`` profile and
DEV_EXAMPLES_FACTOR times it under ``dev``. Hypothesis's own profile setting cannot do this: a test's
explicit ``max_examples`` overrides the profile's.
"""

from __future__ import annotations

from hypothesis import settings

BASE_MAX_EXAMPLES = 100  # hypothesis's default: the ci profile keeps it
DEV_EXAMPLES_FACTOR = 3


def examples(n: int) -> int:
    """n scaled by the active profile (read when the test module is imported, after pytest has
    loaded the profile)."""
    return max(1, n * settings.default.max_examples // BASE_MAX_EXAMPLES)
