"""Bundled scenario files and reading a scenario file safely (bounded YAML)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from armdyn import _yaml
from armdyn._fields import short
from armdyn.errors import ScenarioError

__all__ = ["bundled_scenario_path", "bundled_scenarios", "read_scenario_file", "resolve_source"]


def _scenario_dir() -> Path:
    return Path(str(resources.files("armdyn.experiments") / "scenarios"))


def bundled_scenarios() -> list[str]:
    """Names of the bundled scenarios (``circle``, ``pick-place``, ...)."""
    return sorted(p.stem for p in _scenario_dir().glob("*.yaml"))


def bundled_scenario_path(name: str) -> Path:
    """Path of the bundled scenario ``name``.

    Raises:
        ScenarioError: no such bundled scenario (the message lists the valid names).
    """
    if isinstance(name, str) and name in bundled_scenarios():
        return _scenario_dir() / f"{name}.yaml"
    valid = ", ".join(bundled_scenarios())
    raise ScenarioError(f"unknown scenario {short(name)}: not a file and not a bundled scenario ({valid})")


def resolve_source(source: str | Path) -> Path:
    """The file of ``source``: a path (anything with a ``.yaml``/``.yml`` suffix, a slash, or
    an existing file) or a bundled name."""
    text = str(source)
    if not text.strip():
        raise ScenarioError("scenario: expected a bundled name or a file, got ''")
    path = Path(text)
    try:
        exists = path.exists()
    except (OSError, ValueError) as exc:     # a name too long for the file system, a NUL byte
        raise ScenarioError(f"scenario {short(text, 100)}: not a usable file name "
                            f"({getattr(exc, 'strerror', None) or exc})") from None
    if path.suffix.lower() in (".yaml", ".yml") or "/" in text or exists:
        if not exists:
            raise ScenarioError(f"{short(text, 200)}: no such scenario file")
        return path
    return bundled_scenario_path(text)


def read_scenario_file(path: Path) -> object:
    """The parsed YAML of a scenario file (a regular file of bounded size; aliases, nesting and
    duplicate keys bounded or refused by :mod:`armdyn._yaml`)."""
    text = _yaml.read_text(path, error=ScenarioError, what="scenario file")
    return _yaml.safe_load(text, source=str(path), error=ScenarioError)
