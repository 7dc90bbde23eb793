"""How many examples the property tests draw: CI's short replay, or the longer profile.

CI replays a fixed sequence (the ``ci`` Hypothesis profile of ``conftest.py``)
of the numbers written in each test. The longer profile draws more, new ones::

    REPETITA_FUZZ_EXAMPLES=2000 python -m pytest -p no:xdist \\
        tests/unit/test_readers_fuzz.py tests/unit/test_config_types.py tests/unit/test_limits.py
"""

from __future__ import annotations

import os


def examples(default: int) -> int:
    """``default``, or ``$REPETITA_FUZZ_EXAMPLES`` when set (the longer profile)."""
    return int(os.environ.get("REPETITA_FUZZ_EXAMPLES", default))
