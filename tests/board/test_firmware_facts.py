"""ledloc.board.firmware: the firmware's constants read from its sources, never copied by hand.
Each reader on files of the test's own (a path outside the repository is taken as it is), and the
values the Python side uses seen to follow an edit of the C side."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from ledloc.board import firmware
from ledloc.host import locate
from ledloc.paths import REPO_ROOT

HEADER = """
#ifndef X_H
#define X_H
#define BASE 4u /* a comment */
#define SCALED ((unsigned)BASE * 2u + 0x10)
#define SHIFTED (SCALED << 1)
#define FLOATY (BASE * 1.5)
#define CLOG2(n) ((n) <= 1 ? 0 : (n) <= 2 ? 1 : (n) <= 4 ? 2 : (n) <= 8 ? 3 : 4)
#define BITS CLOG2(SIDE)
typedef enum { A_FIRST = 0, A_SECOND, A_COUNT } a_t;
#endif
"""
TABLE = """
static const char name_one[] PROGMEM = "one";
static const char name_two[] PROGMEM = "two";
static const char *const names[A_COUNT] PROGMEM = {
    [A_SECOND] = name_two,
    [A_FIRST] = name_one,
};
"""


@pytest.fixture
def sources(tmp_path: Path) -> Path:
    (tmp_path / "x.h").write_text(HEADER)
    (tmp_path / "x.c").write_text(TABLE)
    return tmp_path


def test_integer_expressions_of_other_macros_are_evaluated(sources: Path) -> None:
    assert firmware.define(str(sources / "x.h"), "SCALED") == 24
    assert firmware.define(str(sources / "x.h"), "SHIFTED") == 48


@pytest.mark.parametrize(("name", "reason"), [("FLOATY", "does not evaluate"), ("MISSING", "no #define"),
                                              ("BITS", "does not evaluate")])
def test_what_is_not_plain_integer_c_is_refused_by_name(sources: Path, name: str, reason: str) -> None:
    with pytest.raises(firmware.FirmwareFactError, match=name):
        firmware.define(str(sources / "x.h"), name)


def test_enums_and_progmem_name_tables_in_enum_order(sources: Path) -> None:
    assert firmware.enum_value(str(sources / "x.h"), "A_COUNT") == 2
    assert firmware.name_table(str(sources / "x.c"), "names", str(sources / "x.h")) == ("one", "two")


def test_the_c_compiler_works_out_what_only_c_can(sources: Path) -> None:
    for side, bits in ((1, 0), (3, 2), (16, 4)):
        assert firmware.evaluated(str(sources / "x.h"), ("BITS",), (("SIDE", side),)) == {"BITS": bits}
    with pytest.raises(firmware.FirmwareFactError, match="BITS"):
        firmware.evaluated(str(sources / "x.h"), ("BITS",), ())  # SIDE not given


def test_the_python_side_follows_an_edit_of_the_firmware(tmp_path: Path) -> None:
    """A copy of verify.h and search.h with other values: what the readers give changes with them
    (nothing on the Python side is a copy that could go stale)."""
    verify = tmp_path / "verify.h"
    verify.write_text((REPO_ROOT / "firmware/scanner/verify.h").read_text()
                      .replace("#define VERIFY_MAX_ITEMS 32", "#define VERIFY_MAX_ITEMS 31"))
    assert locate.VERIFY_MAX_ITEMS == 32
    assert firmware.define(str(verify), "VERIFY_MAX_ITEMS") == 31
    search = tmp_path / "search.h"
    shutil.copy(REPO_ROOT / "firmware/scanner/search.h", search)
    text = search.read_text().replace("(2u * SEARCH_COL_BITS + 2u * SEARCH_ROW_BITS)",
                                      "(2u * SEARCH_COL_BITS + 2u * SEARCH_ROW_BITS + 1u)")
    search.write_text(text)
    grid = (("FRAME_ROWS", 16), ("FRAME_COLS", 16), ("FRAME_LEDS", 256))
    assert firmware.evaluated(str(search), ("SEARCH_GRAY_FRAMES",), grid) == {"SEARCH_GRAY_FRAMES": 17}
    assert locate.worst_case_frames("gray", 16, 16) == 16


def test_the_worst_cases_are_the_paper_s_and_the_codes_counts() -> None:
    """search.h's formulas against the strategies' definitions (docs/geometry.md): a full halving
    tree over the columns, then over each column's rows; two Gray planes (and complements) per bit
    of each axis; one frame per LED."""
    for rows, cols in ((16, 16), (12, 10), (1, 1)):
        assert locate.worst_case_frames("paper", rows, cols) == 2 * (cols - 1) + cols * 2 * (rows - 1)
        assert locate.worst_case_frames("gray", rows, cols) == 2 * (cols - 1).bit_length() + \
            2 * (rows - 1).bit_length()
        assert locate.worst_case_frames("raster", rows, cols) == rows * cols
