"""armdyn._yaml: bounded YAML reading (alias bombs, depth, duplicates, files that are not files)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from work_bounds import bounded_work  # noqa: E402

from armdyn._yaml import MAX_DEPTH, MAX_NODES, read_text, safe_load


class _Err(ValueError):
    pass


def _bomb(levels: int = 9, width: int = 9) -> str:
    lines = ["a0: &a0 [" + ", ".join(["lol"] * width) + "]"]
    for k in range(1, levels):
        lines.append(f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * width) + "]")
    return "\n".join(lines) + "\n"


def test_plain_documents_load_as_yaml_safe_load_does() -> None:
    text = "name: x\njoints:\n  - {a: 1.0, b: [1, 2, 3]}\nbase: &b {x: 1}\nother:\n  <<: *b\n  y: 2\n"
    assert safe_load(text, source="f.yaml", error=_Err) == yaml.safe_load(text)
    assert safe_load("", source="f.yaml", error=_Err) is None


def test_alias_bomb_is_refused_quickly_with_bounded_memory() -> None:
    text = _bomb()
    assert len(text) < 1200
    with bounded_work(max_calls=30_000, max_megabytes=5.0):
        with pytest.raises(_Err, match=f"f.yaml: .*more than {MAX_NODES} nodes"):
            safe_load(text, source="f.yaml", error=_Err)
    # a few aliases are fine
    assert safe_load(_bomb(levels=3, width=3), source="f.yaml", error=_Err)["a2"][2][2][2] == "lol"


@pytest.mark.parametrize("text", ["[" * 5000, "{a: " * 5000, "- " * 5000 + "x"])
def test_deep_nesting_is_one_error_not_recursion(text: str) -> None:
    with pytest.raises(_Err, match=f"deeper than {MAX_DEPTH}"):
        safe_load(text, source="deep.yaml", error=_Err)


def test_duplicate_keys_and_recursive_aliases_are_refused() -> None:
    with pytest.raises(_Err, match="duplicate key 'a' at line 3"):
        safe_load("a: 1\nb: 2\na: 3\n", source="d.yaml", error=_Err)
    with pytest.raises(_Err, match="duplicate key"):
        safe_load("x: {k: 1, k: 1}\n", source="d.yaml", error=_Err)
    with pytest.raises(_Err, match="refers to itself"):
        safe_load("a: &a [1, *a]\n", source="r.yaml", error=_Err)


@pytest.mark.parametrize("text, match", [
    ("a: [1, 2\n", "invalid YAML at line 2"),
    ("\x00", "invalid YAML"),
    ("d: 2021-02-30\n", "invalid YAML value"),
    ("i: " + "1" * 5000 + "\n", "invalid YAML value"),
    ("{[1, 2]: 3}\n", "not a plain value"),
    ("a: !!python/object:os.system x\n", "invalid YAML"),
])
def test_other_bad_documents(text: str, match: str) -> None:
    with pytest.raises(_Err, match=match):
        safe_load(text, source="b.yaml", error=_Err)


def test_read_text_wants_a_regular_bounded_utf8_file(tmp_path: Path) -> None:
    good = tmp_path / "ok.yaml"
    good.write_text("a: 1\n", encoding="utf-8")
    assert read_text(good, error=_Err) == "a: 1\n"
    z = tmp_path / "z.yaml"
    os.symlink("/dev/zero", z)
    with pytest.raises(_Err, match="z.yaml: robot file must be a regular file"):
        read_text(z, error=_Err, what="robot file")
    with pytest.raises(_Err, match="must be a regular file"):
        read_text(tmp_path, error=_Err)
    with pytest.raises(_Err, match="missing.yaml: cannot read"):
        read_text(tmp_path / "missing.yaml", error=_Err)
    big = tmp_path / "big.yaml"
    big.write_bytes(b"#" * 2000)
    with pytest.raises(_Err, match="big.yaml: .*at most 1000"):
        read_text(big, error=_Err, max_bytes=1000)
    latin = tmp_path / "latin.yaml"
    latin.write_bytes(b"name: caf\xe9\n")
    with pytest.raises(_Err, match=r"latin.yaml: .*not UTF-8.*0xE9"):
        read_text(latin, error=_Err)
    with pytest.raises(_Err, match="cannot read"):
        read_text(tmp_path / ("n" * 5000 + ".yaml"), error=_Err)
