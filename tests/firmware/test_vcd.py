"""A VCD of one display refresh: written from the bench, read back as a waveform viewer would, with
the signals and edges the refresh sequence of docs/architecture.md prescribes."""

from __future__ import annotations

import pytest

from ledloc.emu.vcd import VcdRecorder, read_vcd
from ledloc.emu.wiring import display_signals

pytestmark = pytest.mark.emulator_only


def _edges(changes, rising=True):
    return [t for t, v in changes if v == int(rising)]


def test_one_refresh_in_vcd(bench, scanner, board, tmp_path):
    m = board.matrix
    scanner.require("SHOW ALL")
    signals = display_signals(board)
    recorder = VcdRecorder(bench, signals)
    refresh_s = 1 / m.refresh_hz
    bench.run_for(2.5 * refresh_s)
    widths, changes = read_vcd(recorder.write(tmp_path / "refresh.vcd"))

    assert widths == {s.name: s.width for s in signals}
    assert widths["bus"] == 8 and widths["address"] == len(m.decoder_address_bus_bits)
    enables = _edges(changes["E3"])
    window = enables[: m.decoder_phases + 1]  # one whole refresh: every phase enabled once
    assert len(window) == m.decoder_phases + 1
    for k in range(len(m.latches)):
        clocks = [t for t in _edges(changes[f"CP{k}"]) if window[0] <= t < window[-1]]
        assert len(clocks) == m.decoder_phases, f"CP{k}: one load a phase"

    def value_at(name, t):
        v = None
        for tc, val in changes[name]:
            if tc > t:
                break
            v = val
        return v

    for t in window[:-1]:
        phase = value_at("address", t)
        assert [value_at(f"Y{j}", t) for j in range(m.decoder_phases)] == [
            int(j != phase) for j in range(m.decoder_phases)], "only Y[address] low while enabled"
        # Every latch clock of this phase came before the enable (blanked while loading).
        before = [value_at(f"CP{k}", t) for k in range(len(m.latches))]
        assert before == [0] * len(m.latches)
    phases_seen = {value_at("address", t) for t in window[:-1]}
    assert phases_seen == set(range(m.decoder_phases))
