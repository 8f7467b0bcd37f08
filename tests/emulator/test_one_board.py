"""Benches with one board (the scanner alone, the robot alone: the radio then talks to nobody), the
project's firmware beside a foreign image, and watches attached before the first instruction."""

from __future__ import annotations

import warnings

import pytest

from ledloc.build import build_firmware
from ledloc.emu.bench import BenchError, UntaggedImage
from ledloc.runs.bringup import BOOT_TIME_S, bench_images, make_bench, scanner_client

RUN_S = 0.05


def test_the_scanner_alone_answers_and_lights_the_floor(board):
    images = build_firmware(board)
    with make_bench(board, {"scanner": images["scanner"]}) as bench:
        assert list(bench.boards) == ["scanner"]
        client = scanner_client(bench, board)
        assert client.wait_ready().board == board.revision
        client.require("SHOW ALL")
        bench.run_for(0.01)
        _, bitmaps = bench.matrix_timeline()
        assert any(bitmaps[-1]), "SHOW ALL lit nothing"
        # the radio talks to nobody: a sample request goes on the air, unanswered, and is said so
        reply = client.command("SAMPLE", timeout=1.0)
        assert not reply.ok, reply.terminal
        records = bench.air.records()
        assert records and {r.sender for r in records} == {"scanner_radio"}


def test_the_robot_alone_runs_with_its_ldrs_in_ambient_light(board):
    images = build_firmware(board)
    with make_bench(board, {"robot": images["robot"]}) as bench:
        assert list(bench.boards) == ["robot"]
        bench.run_for(RUN_S)
        assert bench.light.illuminance(0) == pytest.approx(board.optics.ambient_lux)
        assert bench.resets("robot") == 0


def test_an_empty_slot_and_an_unknown_one_are_said(board):
    assert set(bench_images(board, {"robot": None})) == {"scanner"}
    with pytest.raises(BenchError, match="every slot is empty"):
        bench_images(board, {"robot": None, "scanner": None})
    with pytest.raises(BenchError, match="no slot 'printer'"):
        bench_images(board, {"printer": None})


def test_a_hex_image_runs_beside_the_projects_own(board):
    """The scanner's own build as Intel HEX (no tags: one warning) on the full bench, robot and all."""
    hex_file = build_firmware(board)["scanner"].with_suffix(".hex")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        bench = make_bench(board, bench_images(board, {"scanner": hex_file}))
    with bench:
        said = [str(w.message) for w in caught if issubclass(w.category, UntaggedImage)]
        assert len(said) == 1 and "scanner" in said[0], said
        assert scanner_client(bench, board).wait_ready().board == board.revision


def test_the_projects_own_images_load_without_a_warning(board):
    with warnings.catch_warnings():
        warnings.simplefilter("error", UntaggedImage)
        make_bench(board).close()


def test_watches_attached_before_boot_see_the_radio_set_up(board):
    """The scanner's driver talks to its radio in its first milliseconds: a watch attached in
    before_boot sees CSN fall then; one attached after the default boot would not."""
    csn = board.scanner.pins["radio_csn"]
    watches = []
    with make_bench(board, before_boot=lambda b: watches.append(b.watch_pin("scanner", csn))) as bench:
        falls = [t for t, v in bench.watch_trace(watches[0]) if v == 0]
        assert falls and falls[0] < BOOT_TIME_S * 1e9, falls[:3]
