"""Protocol v3's authentication (docs/radio-protocol.md "Version 3"): a hostile transmitter on the
python-can bus (ledloc.emu.canbus.AirBus) sends forged packets — the right addresses and the chip's
CRC valid, guessed tags, tags under another key, bit flips of genuine packets, version 2 packets with a
valid CRC-16; SAMPLE, CALIBRATE and DRIVE requests — and replays genuine ones (a DRIVE among them)
before and after each board's reset. None may be acted on: the robot answers only genuine requests
(every packet it sends is checked here, with an independent SipHash, as the reply to a request the
scanner made), fixes in between stay right, the robot's calibration does not move, its servo pins
make no pulse for a forged or replayed DRIVE, and replayed replies never become the scanner's
result."""

from __future__ import annotations

import dataclasses
import random
import struct
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import pytest

from ledloc.emu import radio_auth as auth
from ledloc.emu.air import AirRecord, Packet
from ledloc.emu.canbus import AirBus, message_of
from ledloc.emu.pairing import bench_key, counter
from ledloc.emu.wiring import RADIO_OF
from ledloc.host.locate import locate
from ledloc.reference.geometry import Pose
from ledloc.runs.bringup import emulated_bench, scanner_client
from tests.conftest import calibrate, radio_timeout_s
from tests.firmware.test_watchdog import check_position
from tests.radio.test_drive import Pins
from tests.radio.test_radio_link import radio_addresses
from tests.radio.test_robot_reset import crc16_ccitt_false

pytestmark = pytest.mark.emulator_only

POSE = Pose(7.3, 8.6, 30.0)
STRATEGY = "gray"
ROUNDS = 3
BURST = 3000             # forged requests to the idle robot per round ...
BURST_GAP_S = 0.002      # ... one per 2 ms: the robot checks each (a MAC: ~1.3 ms) before the next
DURING_FIX_GAP_S = 0.005  # during a fix, to either board
FORGED_MIN = 10_000
FORGED_DRIVE_MIN = 500  # of them DRIVE requests, the kind that would move the robot (about 1 in 12 sent)
FORGED_ESTIMATE_MIN = 100  # and ESTIMATE_REPLYs to the scanner, the kind that would move the position
BOOT_S = 0.2             # a reset board is back (the robot's radio, the scanner's UART) well within this
HEADER_LEN = auth.OFF_EPOCH + 2  # a request's header: version, type, session, sequence, epoch
DRIVE_MS = 100           # the genuine DRIVE recorded for replay
# Replayed replies to a SAMPLE in flight, one per 2 ms: a 32-byte packet is ~0.33 ms on the air, so at
# one per 1 ms a third of the air is taken and the robot's reply (or the scanner's ACK of it) collides
# often enough, with the robot's ARD, that a whole exchange can fail; the test is about the tag.
REPLAY_GAP_S = 0.002


@contextmanager
def hostile_rig(board, firmware) -> Iterator[tuple]:  # noqa: ANN001
    """A booted bench and its scanner client, the radio models not strict: a hostile transmitter uses
    the air in ways the nRF24L01+ model does not model (a packet at the scanner's address while the
    robot's radio waits for its ACK there: the model takes it for the ACK, as the chip would)."""
    with emulated_bench(board, firmware, strict=False) as bench:
        client = scanner_client(bench, board)
        client.wait_ready()
        yield bench, client


def genuine_requests(bench) -> list[AirRecord]:  # noqa: ANN001
    return [r for r in bench.air.records() if r.sender == RADIO_OF["scanner"] and not r.packet.ack
            and auth.is_request(r.packet.payload)]


def robot_sent(bench, first: int = 0) -> list[AirRecord]:  # noqa: ANN001
    return [r for r in bench.air.records(first) if r.sender == RADIO_OF["robot"] and not r.packet.ack]


def acted_on(bench, first: int) -> list[AirRecord]:  # noqa: ANN001
    """What the robot answered from record `first` on with a sample or a calibration: an EPOCH_REPLY
    (to a genuine request for an older epoch) acts on nothing."""
    return [r for r in robot_sent(bench, first) if r.packet.payload[auth.OFF_TYPE] != auth.EPOCH_REPLY]


def assert_robot_answered_only_the_scanner(bench, key: bytes) -> int:  # noqa: ANN001
    """Every packet the robot sent is an authentic reply to a request the scanner sent before it: a
    sample or calibration to one of the scanner's latest, an EPOCH_REPLY maybe to one replayed."""
    requests = genuine_requests(bench)
    replies = robot_sent(bench)
    for reply in replies:
        before = [auth.request_numbers(r.packet.payload) for r in requests if r.start_ns < reply.start_ns]
        if reply.packet.payload[auth.OFF_TYPE] != auth.EPOCH_REPLY:
            before = before[-8:]
        assert any(auth.authentic(key, reply.packet.payload, s, q) for s, q, _ in before), (
            f"robot packet #{reply.number} answers no request of the scanner: {reply.packet.payload.hex()}")
    return len(replies)


class Forger:
    """Hostile packets, from genuine templates on the air (addresses, channel, rate) and a seeded RNG."""

    def __init__(self, bench, board, seed: int):  # noqa: ANN001
        self.bench = bench
        self.rng = random.Random(seed)
        self.bus = AirBus(bench, addresses=radio_addresses(board), rate_kbps=board.radio.data_rate_kbps)
        self.scanner_address, self.robot_address = radio_addresses(board)
        self.sent = 0
        self.kinds: dict[int, int] = {}  # forged requests by type
        self.replies = 0  # forged ESTIMATE_REPLYs
        self.pid = 0
        self.other_key = bench_key(bench.seed + 1)

    def send(self, template: Packet, payload: bytes, address: bytes) -> None:
        self.pid = (self.pid + 1) & 3  # the chip drops a repeated PID + CRC as a retransmission
        packet = dataclasses.replace(template, payload=payload, address=address, pid=self.pid)
        self.bus.send(message_of(AirRecord(0, 0, 0, "", 0, packet)))
        self.sent += 1

    def request(self, latest: bytes) -> bytes:
        """A request the robot would take but for its tag: the pair's numbers, newer than the latest."""
        session, seq, epoch = auth.request_numbers(latest)
        kind = self.rng.choice(auth.REQUESTS)
        self.kinds[kind] = self.kinds.get(kind, 0) + 1
        header = bytearray(latest[:HEADER_LEN])
        header[auth.OFF_TYPE] = kind
        newer = (seq + self.rng.randint(1, 1000)) & 0xFFFF
        header[auth.OFF_SEQ:auth.OFF_SEQ + 2] = newer.to_bytes(2, "little")
        value = self.rng.randbytes(auth.LENGTHS[kind] - HEADER_LEN - auth.TAG_LEN)  # DRIVE: left, right, ms
        return self.tagged(bytes(header) + value, session, seq)

    def tagged(self, body: bytes, session: int, seq: int) -> bytes:
        """body + a guessed tag: random, all zeros, or right for another pair's key."""
        how = self.rng.randrange(3)
        if how == 0:
            return body + self.rng.randbytes(auth.TAG_LEN)
        if how == 1:
            return body + bytes(auth.TAG_LEN)
        return auth.seal(self.other_key, body, session, seq)

    def bit_flip(self, genuine: bytes) -> bytes:
        i = self.rng.randrange(len(genuine) * 8)
        flipped = bytearray(genuine)
        flipped[i // 8] ^= 1 << (i % 8)
        return bytes(flipped)

    def version_2(self, latest: bytes) -> bytes:
        """The request as protocol version 2 had it, its CRC-16 right: anyone could compute that."""
        session, seq, _ = auth.request_numbers(latest)
        body = bytes([2, self.rng.choice(auth.REQUESTS)]) + session.to_bytes(2, "little") + (
            (seq + 1) & 0xFFFF).to_bytes(2, "little") + self.rng.randbytes(2)
        check = crc16_ccitt_false(self.scanner_address + self.robot_address + body)
        return body + check.to_bytes(2, "little")

    def reply(self, genuine: bytes) -> bytes:
        """A plausible SAMPLE_REPLY (every field valid) with a guessed tag."""
        body = bytearray(genuine[:-auth.TAG_LEN])
        for k in range(8):
            at = 7 + 2 * k
            body[at:at + 2] = self.rng.randrange(1024).to_bytes(2, "little")
        body[6] = self.rng.randrange(256)  # lit bits
        return self.tagged(bytes(body), 0, 0)

    def estimate_reply(self) -> bytes:
        """A plausible ESTIMATE_REPLY (status ok, a heading, a pose far from the true one) with a
        guessed tag: taken, it would move the reported position."""
        self.replies += 1
        pose = struct.pack("<5f", self.rng.uniform(0, 15), self.rng.uniform(0, 15), self.rng.uniform(0, 360),
                           2.25, 0.0)
        return self.tagged(bytes([auth.VERSION, auth.ESTIMATE_REPLY, 0x80, 0xFF]) + pose, 0, 0)

    def to_robot(self, template: AirRecord) -> None:
        """A forgery of the genuine request `template` (the pair's latest numbers: taken only as a
        template, not looked up per packet)."""
        latest = template.packet.payload
        choice = self.rng.randrange(4)
        payload = (self.request(latest) if choice < 2 else self.version_2(latest) if choice == 2
                   else self.bit_flip(latest))
        self.send(template.packet, payload, self.robot_address)

    def to_scanner(self, template: AirRecord) -> None:
        genuine = template.packet.payload
        choice = self.rng.randrange(3)
        payload = (self.reply(genuine) if choice == 0 else self.estimate_reply() if choice == 1
                   else self.bit_flip(genuine))
        self.send(template.packet, payload, self.scanner_address)


def schedule(bench, count: int, gap_s: float, action: Callable[[], None], what: str) -> None:  # noqa: ANN001
    start = bench.now_ns
    for i in range(count):
        bench.at(start + round((i + 1) * gap_s * 1e9), action, what)


def test_forged_packets_are_never_acted_on(board, firmware) -> None:  # noqa: ANN001
    with hostile_rig(board, firmware) as (bench, client):
        key = bench_key(bench.seed)
        pins = Pins(bench, board)  # no genuine DRIVE here: any pulse is a forged one acted on
        calibrate(client, board)
        calibrated = client.require("SAMPLE", timeout=radio_timeout_s(board)).fields["cal"]
        bench.light.set_pose(POSE.x, POSE.y, POSE.heading_deg)
        first = locate(client, board, STRATEGY)
        check_position(board, POSE, first)
        scan_s = bench.now  # an upper bound on one fix from here
        forger = Forger(bench, board, seed=17)
        for _ in range(ROUNDS):
            request = genuine_requests(bench)[-1]  # the pair's latest numbers
            reply = [r for r in robot_sent(bench) if r.packet.payload[auth.OFF_TYPE] == auth.SAMPLE_REPLY][-1]

            def to_robot(request: AirRecord = request) -> None:
                forger.to_robot(request)

            def either(request: AirRecord = request, reply: AirRecord = reply) -> None:
                if forger.rng.randrange(2):
                    forger.to_robot(request)
                else:
                    forger.to_scanner(reply)

            quiet_from = len(bench.air.records())
            schedule(bench, BURST, BURST_GAP_S, to_robot, "forged request")
            bench.run_for(BURST * BURST_GAP_S + 0.05)
            assert not robot_sent(bench, quiet_from), "the idle robot answered a forged request"
            schedule(bench, int(scan_s / DURING_FIX_GAP_S), DURING_FIX_GAP_S, either, "forged, during a fix")
            fix = locate(client, board, STRATEGY)
            check_position(board, POSE, fix)
            assert fix.recal == 0, "a recalibration: the robot's references moved"
            bench.run_for(scan_s)  # what is left of the schedule, if the fix was quick
        forger.bus.shutdown()
        assert forger.sent >= FORGED_MIN
        assert forger.kinds.get(auth.DRIVE, 0) >= FORGED_DRIVE_MIN, forger.kinds
        assert forger.replies >= FORGED_ESTIMATE_MIN, forger.replies
        assert not pins.pulses(0) and not pins.pulses(1), "a forged DRIVE moved the robot"
        answered = assert_robot_answered_only_the_scanner(bench, key)
        print(f"{forger.sent} forged packets ({forger.kinds.get(auth.DRIVE, 0)} DRIVE requests, "
              f"{forger.replies} ESTIMATE_REPLYs), 0 acted on; "
              f"the robot sent {answered} genuine replies")
        # The robot's calibration is the one CAL set: a dark floor reads dark, a lit one lit.
        client.require("SHOW NONE")
        bench.run_for(0.3)
        dark = client.require("SAMPLE", timeout=radio_timeout_s(board))
        assert (dark.fields["bits"], dark.fields["cal"]) == ("00", calibrated), dark.terminal
        radio = client.require("RADIO", timeout=radio_timeout_s(board))  # a long line: > 10 ms on the wire
        assert int(radio.fields["rejected"]) > 0, "no forged reply reached the scanner while it listened"


def replay(forger: Forger, records: list[AirRecord], address: bytes) -> None:
    for r in records:
        forger.send(r.packet, r.packet.payload, address)
        forger.bench.run_for(BURST_GAP_S)


def sample_while_replaying(bench, board, client, forger: Forger, replies: list[AirRecord]):  # noqa: ANN001, ANN201
    """SAMPLE on a dark floor while recorded (lit) replies are replayed to the scanner every 2 ms. The
    SAMPLE asks for the recorded replies' frame number, so that their frame echo fits: only the tag
    can tell them from the robot's answer."""
    client.require("SHOW NONE")
    bench.run_for(0.3)
    frame = int.from_bytes(replies[0].packet.payload[2:4], "little")  # SAMPLE_REPLY's frame echo
    replies = [r for r in replies if int.from_bytes(r.packet.payload[2:4], "little") == frame]
    gap = REPLAY_GAP_S
    count = int(radio_timeout_s(board) / gap)
    schedule(bench, count, gap, lambda: forger.send(replies[forger.sent % len(replies)].packet,
                                                     replies[forger.sent % len(replies)].packet.payload,
                                                     forger.scanner_address), "replayed reply")
    reply = client.require(f"SAMPLE {frame}", timeout=radio_timeout_s(board))
    bench.run_for(count * gap)
    return reply


def lit_samples(bench, client, board, n: int = 3):  # noqa: ANN001, ANN201
    """n SAMPLEs on a fully lit floor: the requests and the replies (all LDRs lit) they put on the air."""
    client.require("SHOW ALL")
    bench.run_for(0.3)
    start = len(bench.air.records())
    for _ in range(n):
        assert client.require("SAMPLE", timeout=radio_timeout_s(board)).fields["bits"] == "FF"
    requests = [r for r in genuine_requests(bench) if r.number > start]
    replies = [r for r in robot_sent(bench, start) if r.packet.payload[auth.OFF_TYPE] == auth.SAMPLE_REPLY]
    return requests, replies


def pulse_count(pins: Pins) -> int:
    return len(pins.pulses(0)) + len(pins.pulses(1))


def recorded_drive(bench, board, client, pins: Pins) -> list[AirRecord]:  # noqa: ANN001
    """A genuine DRIVE (forward, DRIVE_MS) and what it put on the air; it has run out and the robot
    stands still when this returns."""
    start = len(bench.air.records())
    d = board.drive
    width = d.neutral_us + d.full_speed_offset_us // 2
    client.require(f"DRIVE {width} {width} {DRIVE_MS}", timeout=radio_timeout_s(board))
    bench.run_for(DRIVE_MS / 1000 + 0.1)
    drives = [r for r in genuine_requests(bench)
              if r.number > start and r.packet.payload[auth.OFF_TYPE] == auth.DRIVE]
    assert drives and pulse_count(pins) > 0, "the genuine DRIVE did not drive"
    replies = [r for r in robot_sent(bench, start) if r.packet.payload[auth.OFF_TYPE] == auth.DRIVE_REPLY]
    assert replies, "no DRIVE_REPLY to the genuine DRIVE"
    return drives


def test_replays_before_and_after_each_boards_reset_are_refused(board, firmware) -> None:  # noqa: ANN001
    with hostile_rig(board, firmware) as (bench, client):
        key = bench_key(bench.seed)
        pins = Pins(bench, board)
        drives = recorded_drive(bench, board, client, pins)
        bench.drive.set_pose(POSE.x, POSE.y, POSE.heading_deg)  # every LDR over the floor
        driven = pulse_count(pins)
        cal_from = len(bench.air.records())
        calibrate(client, board)
        cal_requests = [r for r in genuine_requests(bench) if r.number > cal_from]
        assert any(r.packet.payload[auth.OFF_TYPE] == auth.CALIBRATE for r in cal_requests)
        requests, replies = lit_samples(bench, client, board)
        forger = Forger(bench, board, seed=5)
        old = drives + cal_requests + requests

        # Before any reset: replayed requests are stale, replayed replies answer nothing.
        before = len(bench.air.records())
        replay(forger, old, forger.robot_address)
        assert not acted_on(bench, before), "the robot acted on a replayed request"
        assert sample_while_replaying(bench, board, client, forger, replies).fields["bits"] == "00"

        # The scanner resets (power cycle): its session moves on in EEPROM; old requests stay stale,
        # old replies check under none of its new requests.
        session = counter(bench, "scanner")
        bench.reset_board("scanner", "power-on")
        bench.run_for(BOOT_S)
        client.wait_ready()
        assert counter(bench, "scanner") == session + 1, "the session is kept in EEPROM over a power cycle"
        before = len(bench.air.records())
        replay(forger, old, forger.robot_address)
        assert not acted_on(bench, before), "the robot acted on a request replayed after the scanner reset"
        assert sample_while_replaying(bench, board, client, forger, replies).fields["bits"] == "00"
        newer_requests, newer_replies = lit_samples(bench, client, board)

        # The robot resets (power cycle): its epoch moves on; every recorded request, CALIBRATE
        # included, gets at most an EPOCH_REPLY and changes nothing: the robot stays uncalibrated.
        epoch = counter(bench, "robot")
        bench.reset_board("robot", "power-on")
        bench.run_for(BOOT_S)
        assert counter(bench, "robot") == epoch + 1
        before = len(bench.air.records())
        replay(forger, old + newer_requests, forger.robot_address)
        assert not acted_on(bench, before), "the robot acted on a request replayed after its reset"
        dark = sample_while_replaying(bench, board, client, forger, replies + newer_replies)
        assert (dark.fields["bits"], dark.fields["cal"]) == ("00", "0"), "a replayed CALIBRATE took effect"
        assert_robot_answered_only_the_scanner(bench, key)
        assert pulse_count(pins) == driven, "a replayed DRIVE moved the robot"
        forger.bus.shutdown()
        print(f"{forger.sent} replayed packets, 0 acted on")

        calibrate(client, board)
        check_position(board, POSE, locate(client, board, STRATEGY))


def test_forged_and_replayed_requests_do_not_keep_a_drive_going(board, firmware) -> None:  # noqa: ANN001
    """The silence timeout restarts only on an accepted request: a 10 s DRIVE, then for 1 s nothing
    from the scanner but forged requests and replays of that DRIVE every 5 ms, and the pulses end
    within the timeout of the DRIVE as if the air were quiet (tests/radio/test_drive.py's bound)."""
    with hostile_rig(board, firmware) as (bench, client):
        d = board.drive
        pins = Pins(bench, board)
        start = len(bench.air.records())
        width = d.neutral_us + 300
        client.require(f"DRIVE {width} {width} 10000", timeout=radio_timeout_s(board))
        request = [r for r in genuine_requests(bench) if r.number > start][-1]
        assert request.packet.payload[auth.OFF_TYPE] == auth.DRIVE
        forger = Forger(bench, board, seed=23)

        def hostile(request: AirRecord = request) -> None:
            if forger.rng.randrange(2):
                forger.to_robot(request)
            else:  # the DRIVE itself, replayed
                forger.send(request.packet, request.packet.payload, forger.robot_address)

        schedule(bench, int(1.0 / DURING_FIX_GAP_S), DURING_FIX_GAP_S, hostile, "hostile, while driving")
        bench.run_for(1.05)
        forger.bus.shutdown()
        pulses = pins.pulses(0)
        driven = pulses[-1][0] - pulses[0][0] + d.frame_us * 1e-6
        assert driven <= d.silence_timeout_ms / 1000 + 2e-6, f"hostile packets kept it driving {driven:.3f} s"
        assert abs(bench.drive.wheel_speed(0)) < 1e-9 and abs(bench.drive.wheel_speed(1)) < 1e-9
