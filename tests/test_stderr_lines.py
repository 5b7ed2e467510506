"""tests/stderr_lines.py strips exactly the one compile notice a cold kernel cache prints."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from stderr_lines import stderr_lines  # noqa: E402

from armdyn._jit import NOTICE  # noqa: E402


def test_only_the_notice_is_stripped_and_only_once() -> None:
    error = "armdyn: error: --rate: must be > 0"
    assert stderr_lines(f"{NOTICE}\n{error}\n") == [error]
    assert stderr_lines(f"{error}\n") == [error]
    assert stderr_lines("") == []
    assert stderr_lines(f"{NOTICE}\n{NOTICE}\n") == [NOTICE]
    assert stderr_lines(f"{NOTICE} (more)\n") == [f"{NOTICE} (more)"]
