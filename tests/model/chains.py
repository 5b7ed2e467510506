"""Random, physically valid DH chains for the model front-end and exporter tests.

The generator lives in the library (:mod:`armdyn.model.random`) so benchmarks and users can
draw the same chains; this module keeps the tests' import path. Import it after putting this
folder on ``sys.path``.
"""

from __future__ import annotations

from armdyn.model.random import (random_dh_model, random_inertia, random_rotation,
                                 random_transform)

__all__ = ["random_dh_model", "random_inertia", "random_rotation", "random_transform"]
