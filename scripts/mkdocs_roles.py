"""A griffe extension for the docs site (``mkdocs.yml``): armdyn's docstrings cross-reference
with reStructuredText roles (``:func:`run_figures```, ``:class:`~armdyn.sim.SimLog```), which
Markdown would show as they are typed. They become inline code: the name, or its last part
for a ``~`` reference."""

from __future__ import annotations

import re
from typing import Any

import griffe

_ROLE = re.compile(r":(?:py:)?(?:func|class|meth|mod|data|attr|exc|obj|const):`(~?)([^`]+)`")


def _code(match: re.Match[str]) -> str:
    short, target = match.group(1), match.group(2).strip()
    return f"`{target.rsplit('.', 1)[-1] if short else target}`"


class ReSTRoles(griffe.Extension):
    """Rewrites the roles in every docstring as it is loaded."""

    def on_object(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None and ":" in obj.docstring.value:
            obj.docstring.value = _ROLE.sub(_code, obj.docstring.value)
