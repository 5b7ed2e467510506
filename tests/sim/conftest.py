from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

import armdyn  # noqa: E402


@pytest.fixture(scope="session")
def itech() -> armdyn.Robot:
    return armdyn.load_robot("itech")


@pytest.fixture(scope="session")
def itech_no_gravity(itech: armdyn.Robot) -> armdyn.Robot:
    return itech.with_model(itech.model.with_changes(gravity=[0.0, 0.0, 0.0]))
