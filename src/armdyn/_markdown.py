"""Text that is not armdyn's own (file and run names, robot names, log fields, error texts) as
literal text inside Markdown that a renderer may turn into HTML: the page served by
``armdyn view`` and a sweep's ``report.md``."""

from __future__ import annotations

import html

__all__ = ["md_literal"]


def md_literal(text: object, *, punctuation: str, limit: int | None = None,
               quote: bool = True) -> str:
    """``text`` on one line (line breaks become spaces), cut at ``limit`` characters (with
    "..."), every character of ``punctuation`` backslash-escaped, then HTML's ``& < >`` (and,
    with ``quote``, ``" '``) as entities, so that no raw HTML and no Markdown markup survive."""
    flat = " ".join(str(text).split())
    if limit is not None and len(flat) > limit:
        flat = flat[:limit] + "..."
    escaped = "".join("\\" + c if c in punctuation else c for c in flat)
    return html.escape(escaped, quote=quote)
