"""Overrides: dotted field paths into a scenario's mapping (``rates.control_hz``,
``trajectory.segments[2].radius``) and the CLI's ``--set key.path=value``."""

from __future__ import annotations

import copy
import math
import re
from collections.abc import Mapping
from typing import Any

from armdyn import _yaml
from armdyn._fields import short
from armdyn.errors import ScenarioError

__all__ = ["apply_overrides", "numbers", "parse_set", "split_path"]

_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_\-]*)((?:\[\d+\])*)$")
#: numbers YAML 1.1 reads as strings: an exponent without a dot or a sign (1e300, 2.5e3), inf, nan
_NUMBER = re.compile(r"[-+]?(?:(?:\d+\.?\d*|\.\d+)[eE][-+]?\d+|inf|infinity|nan)", re.IGNORECASE)


def split_path(key: str) -> list[str | int]:
    """``"a.b[2].c"`` -> ``["a", "b", 2, "c"]``."""
    if not isinstance(key, str) or not key or len(key) > 300:
        raise ScenarioError(f"override {short(key)}: expected a dotted field path like rates.control_hz")
    out: list[str | int] = []
    for part in key.split("."):
        m = _PART.match(part)
        if m is None:
            raise ScenarioError(f"override {short(key)}: {short(part)} is not a field name "
                                f"(letters, digits, _ and -, optionally [index])")
        out.append(m.group(1))
        out += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    return out


def apply_overrides(raw: dict[str, Any], overrides: Mapping[str, object]) -> dict[str, Any]:
    """A deep copy of ``raw`` with each dotted ``key`` set to its value; missing intermediate
    mappings are created, list items are addressed as ``name[i]``."""
    out = copy.deepcopy(raw)
    for key, value in overrides.items():
        parts = split_path(key)
        node: Any = out
        for i, part in enumerate(parts[:-1]):
            here = _show(parts[:i + 1])
            if isinstance(part, int):
                if not isinstance(node, list) or part >= len(node):
                    raise ScenarioError(f"override {key}: {here} is not an item of a list")
                node = node[part]
                continue
            if not isinstance(node, dict):
                raise ScenarioError(f"override {key}: {_show(parts[:i]) or 'the scenario'} is not a mapping")
            nxt = node.get(part)
            if nxt is None:
                nxt = [] if isinstance(parts[i + 1], int) else {}
                node[part] = nxt
            node = nxt
        last = parts[-1]
        if isinstance(last, int):
            if not isinstance(node, list) or last >= len(node):
                raise ScenarioError(f"override {key}: {_show(parts)} is not an item of a list")
            node[last] = copy.deepcopy(value)
        else:
            if not isinstance(node, dict):
                raise ScenarioError(f"override {key}: {_show(parts[:-1]) or 'the scenario'} is not a mapping")
            node[last] = copy.deepcopy(value)
    return out


def _show(parts: list[str | int]) -> str:
    s = ""
    for p in parts:
        s += f"[{p}]" if isinstance(p, int) else (f".{p}" if s else p)
    return s


def numbers(value: object, where: str) -> object:
    """``value`` (a value read from YAML) with the numbers YAML 1.1 leaves as strings
    (``1e300``, ``2.5e3``, ``inf``) read as floats, in lists and mappings too.

    Raises:
        ScenarioError: a number that is not finite (``1e400``, ``inf``, ``.nan``), naming ``where``.
    """
    if isinstance(value, str) and len(value) <= 64 and _NUMBER.fullmatch(value.strip()):
        number = float(value)
        if not math.isfinite(number):
            raise ScenarioError(f"{where}: must be a finite number, got {short(value)}")
        return number
    if isinstance(value, float) and not math.isfinite(value):
        raise ScenarioError(f"{where}: must be a finite number, got {value}")
    if isinstance(value, list):
        return [numbers(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, dict):
        return {k: numbers(v, f"{where}.{k[:40] if isinstance(k, str) else short(k, 40)}")
                for k, v in value.items()}
    return value


def parse_set(text: str) -> tuple[str, object]:
    """``"key.path=value"`` -> (key, value), the value read as YAML (``100``, ``[0, 1]``,
    ``{position: 900}``, ``true``, ``null``, strings as is) with :func:`numbers` (``1e300`` is
    a number; ``1e400`` and ``inf`` are refused)."""
    if not isinstance(text, str) or "=" not in text:
        raise ScenarioError(f"--set {short(text)}: expected key.path=value")
    key, _, value = text.partition("=")
    key = key.strip()
    split_path(key)
    raw = _yaml.safe_load(value, source=f"--set {short(key, 60)}", error=ScenarioError)
    return key, numbers(raw, key if len(key) <= 60 else short(key, 60))
