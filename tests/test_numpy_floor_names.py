"""The code and the tests run on the oldest numpy pyproject.toml allows (1.26, checked by CI's
floor job): neither calls a numpy name that only numpy 2 has (np.trapezoid is np.trapz in 1.26,
np.concat is np.concatenate, ...)."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: top-level numpy names added in numpy 2.0 / 2.1 / 2.2 (the array-API aliases among them)
NUMPY2_ONLY = {"trapezoid", "concat", "unstack", "cumulative_sum", "cumulative_prod",
               "permute_dims", "matrix_transpose", "vecdot", "matvec", "vecmat", "isdtype",
               "bitwise_count", "acos", "asin", "atan", "acosh", "asinh", "atanh", "atan2",
               "pow", "bitwise_left_shift", "bitwise_right_shift", "bitwise_invert", "astype",
               "unique_values", "unique_counts", "unique_inverse", "unique_all", "long", "ulong"}
#: np.linalg names added in numpy 2.0
LINALG2_ONLY = {"matrix_norm", "vector_norm", "svdvals", "vecdot", "diagonal", "trace", "outer",
                "cross", "matrix_transpose", "tensordot"}
NUMPY = {"np", "numpy"}


def _numpy2_names(path: Path, root: Path = ROOT) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Attribute):
            continue
        base = node.value
        if isinstance(base, ast.Name) and base.id in NUMPY and node.attr in NUMPY2_ONLY:
            found.append(f"{path.relative_to(root)}:{node.lineno} np.{node.attr}")
        elif (isinstance(base, ast.Attribute) and base.attr == "linalg"
              and isinstance(base.value, ast.Name) and base.value.id in NUMPY
              and node.attr in LINALG2_ONLY):
            found.append(f"{path.relative_to(root)}:{node.lineno} np.linalg.{node.attr}")
    return sorted(found)


def test_no_numpy2_only_names_in_src_or_tests() -> None:
    files = sorted((ROOT / "src").rglob("*.py")) + sorted((ROOT / "tests").rglob("*.py"))
    assert len(files) > 100
    found = [hit for path in files for hit in _numpy2_names(path)]
    assert found == [], "numpy 2 only (absent in numpy 1.26): " + ", ".join(found)


def test_the_check_sees_numpy2_names(tmp_path: Path) -> None:
    code = tmp_path / "mod.py"
    code.write_text("import numpy as np\nnp.trapezoid([1], [2])\nnp.linalg.vector_norm(x)\n"
                    "np.trapz(y)\nnp.linalg.norm(x)\n")
    assert _numpy2_names(code, tmp_path) == ["mod.py:2 np.trapezoid",
                                             "mod.py:3 np.linalg.vector_norm"]
