"""Lockstep causality: an event crosses boards at the sender's timestamp plus the link latency —
never earlier, at every quantum the bench allows — even to a receiver asleep with no timers, which
the bench lets fall behind."""

from __future__ import annotations

import bisect

import pytest

from ledloc.emu.bench import BenchError

LATENCY_NS = 16_000
QUANTA_NS = [1_000, 2_000, 4_000, 8_000, 16_000]  # from the smallest the bench allows to the link's latency
RUN_S = 0.05
ISR_LATENCY_CYCLES = 100  # wake-up from power-down, INT0 vector, prologue and the copy


@pytest.mark.parametrize("quantum_ns", QUANTA_NS)
def test_receiver_never_sees_an_edge_before_the_sender_made_it(image_bench, test_pins, quantum_ns):
    bench = image_bench(quantum_ns=quantum_ns, tx="lockstep_tx", rx="lockstep_rx")
    out, inp = test_pins["signal_out"], test_pins["signal_in"]
    bench.link_pin("tx", out, "rx", inp, LATENCY_NS)
    sent_watch = bench.watch_pin("tx", out)
    echo_watch = bench.watch_pin("rx", out)
    bench.run_for(RUN_S)

    sent = [t for t, _ in bench.watch_trace(sent_watch)]
    deliveries = bench.link_trace()
    echoes = bench.watch_trace(echo_watch)
    cycle_ns = 1e9 / bench.frequency("rx")

    assert len(sent) > 100, "the sender must produce many edges for the test to mean anything"
    in_flight = sum(1 for t in sent if t + LATENCY_NS > bench.board_now_ns("rx"))
    assert len(deliveries) == len(sent) - in_flight
    for (t_sent, t_got), t_edge in zip(deliveries, sent, strict=False):
        assert t_sent == t_edge
        assert t_got >= t_sent + LATENCY_NS, "delivered before the sender's time + latency"
        # At the first cycle at or after the due time; simavr ends a sleep step one cycle after the
        # timer that wakes it, so an asleep receiver may see it one cycle later still.
        assert t_got - (t_sent + LATENCY_NS) < 2 * cycle_ns, "delivered late"

    # The receiver's own reaction (its INT0 ISR copying the level to its output) follows a delivery
    # within the ISR's latency, never precedes it. Its first edge is its own start-up, not a reaction.
    got = [t for _, t in deliveries]
    reactions = [t for t, _ in echoes if t >= got[0]]
    assert len(reactions) > 100
    for t_echo in reactions:
        latest = bisect.bisect_right(got, t_echo) - 1
        assert 0 <= t_echo - got[latest] < ISR_LATENCY_CYCLES * cycle_ns


def test_quantum_above_the_link_latency_is_refused(image_bench, test_pins):
    bench = image_bench(tx="lockstep_tx", rx="lockstep_rx")
    bench.link_pin("tx", test_pins["signal_out"], "rx", test_pins["signal_in"], LATENCY_NS)
    with pytest.raises(BenchError, match="exceeds the smallest cross-board latency"):
        bench.set_quantum_ns(LATENCY_NS + 1)


def test_quantum_below_twice_the_slice_overshoot_is_refused(image_bench):
    """A board may pass its slice end by a few cycles (one instruction, simavr's sleep step): a
    smaller quantum could not keep the lockstep's promise."""
    bench = image_bench(tx="lockstep_tx", rx="lockstep_rx")
    with pytest.raises(BenchError, match="below twice what board"):
        bench.set_quantum_ns(QUANTA_NS[0] // 2)


def test_link_faster_than_the_quantum_is_refused(image_bench, test_pins):
    bench = image_bench(quantum_ns=8_000, tx="lockstep_tx", rx="lockstep_rx")
    with pytest.raises(BenchError, match="below the lockstep quantum"):
        bench.link_pin("tx", test_pins["signal_out"], "rx", test_pins["signal_in"], 4_000)
