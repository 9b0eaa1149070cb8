"""The public headers (cpp/include/hpso) declare the library's interface; helpers shared only
inside the core and with its C++ tests are declared in internal headers under cpp/src."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PUBLIC = ROOT / "cpp" / "include" / "hpso"

#: Internal header: the functions it alone declares.
INTERNAL = {
    "distance_map.hpp": (
        "distance_map",
        "distance_map_reference",
        "distance_map_exact_in_float",
        "distance_map_by_rows",
        "distance_map_rows",
    ),
    "segment_on_map.hpp": ("require_on_map",),
}


def _declares(text: str, name: str) -> bool:
    return re.search(rf"\b{name}\s*\(", text) is not None


@pytest.mark.parametrize("header", sorted(INTERNAL))
def test_internal_helpers_are_declared_under_cpp_src_only(header: str) -> None:
    internal = (ROOT / "cpp" / "src" / header).read_text()
    public = {path.name: path.read_text() for path in sorted(PUBLIC.glob("*.hpp"))}
    assert public, PUBLIC
    for name in INTERNAL[header]:
        assert _declares(internal, name), (header, name)
        assert [file for file, text in public.items() if _declares(text, name)] == [], name
