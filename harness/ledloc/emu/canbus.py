"""The bench's air as a python-can bus (interface "ledloc"), so python-can's loggers (ASC, BLF),
Notifier and viewer record the radio traffic, and send() injects packets.

    bus = can.Bus(interface="ledloc", channel=bench.id)       # or AirBus(bench)

Every packet that goes on the air becomes one CAN FD message when the bench has run past it:
- timestamp: simulated seconds at the packet's last bit;
- channel: the RF channel (2400 + n MHz);
- arbitration_id (29-bit extended): bits 0..23 the first three address bytes (LSByte first, as in
  TX_ADDR), bits 24..25 the PID, bit 26 NO_ACK, bit 27 "an auto-ACK", bit 28 "CRC bad" (corrupted);
- data: the payload's length (one byte), the payload (≤ 32 bytes), then zeros up to the next CAN FD
  data length (0..8, 12, 16, 20, 24, 32, 48: an nRF24 payload of 10 or 30 bytes is none of them), so
  every message has data (a zero-length one would read back from an ASC log as a remote frame) and
  python-can's readers take it back without a length mismatch;
- error_state_indicator: the fault plan kept it from every receiver (dropped).
send() maps a message back to a packet (its first data byte the payload length): the remaining
address bytes are those of the bench's radio addresses (`addresses=`) that share the first three,
so an injected ID with unknown low bytes makes a packet no radio of the bench accepts.
"""

from __future__ import annotations

import queue
import threading
from pathlib import Path
from typing import Any

import can
from can.util import dlc2len, len2dlc

from ledloc.emu.air import MAX_PAYLOAD, AirRecord, Packet
from ledloc.emu.bench import Bench

ADDRESS_ID_BYTES = 3
LENGTH_BYTES = 1  # data[0]: the payload's true length
PID_SHIFT, NO_ACK_BIT, ACK_BIT, CRC_BAD_BIT = 24, 26, 27, 28
DEFAULT_RATE_KBPS = 1000


def message_of(record: AirRecord) -> can.Message:
    p = record.packet
    ident = int.from_bytes(p.address[:ADDRESS_ID_BYTES], "little") | (p.pid & 3) << PID_SHIFT
    ident |= int(p.no_ack) << NO_ACK_BIT | int(p.ack) << ACK_BIT | int(not p.crc_ok) << CRC_BAD_BIT
    data = bytes([len(p.payload)]) + p.payload
    data += bytes(dlc2len(len2dlc(len(data))) - len(data))
    return can.Message(timestamp=record.end_ns / 1e9, arbitration_id=ident, is_extended_id=True, is_fd=True,
                       data=data, channel=p.channel, error_state_indicator=record.dropped, is_rx=True)


def payload_of(msg: can.Message) -> bytes:
    """The packet's payload in a message of message_of's mapping."""
    data = bytes(msg.data)
    if not data or data[0] > min(len(data) - LENGTH_BYTES, MAX_PAYLOAD):
        raise ValueError(f"message {msg.arbitration_id:#x}: its first data byte is the payload's length, "
                         f"at most {MAX_PAYLOAD} and the bytes that follow it (data: {data.hex() or 'none'})")
    return data[LENGTH_BYTES:LENGTH_BYTES + data[0]]


def packet_of(msg: can.Message, addresses: list[bytes], rate_kbps: int) -> Packet:
    ident = msg.arbitration_id
    low = (ident & 0xFFFFFF).to_bytes(ADDRESS_ID_BYTES, "little")
    address = next((a for a in addresses if a[:ADDRESS_ID_BYTES] == low), low)
    return Packet(channel=int(msg.channel or 0), rate_kbps=rate_kbps, address=address,
                  payload=payload_of(msg), pid=ident >> PID_SHIFT & 3, no_ack=bool(ident >> NO_ACK_BIT & 1),
                  ack=bool(ident >> ACK_BIT & 1), crc_ok=not (ident >> CRC_BAD_BIT & 1))


def write_log(path: Path, messages: list[can.Message], note: str) -> int:
    """A python-can log (its writer by the suffix: ASC, BLF) of the messages whose first event, the
    note, is at 0: the bench's start, so its times are simulated seconds as the VCD's. Returns the
    messages written."""
    logger = can.Logger(str(path))
    try:
        logger.log_event(note, 0.0)  # the first event sets the log's origin
        for msg in messages:
            logger(msg)
    finally:
        logger.stop()
    return len(messages)


class AirBus(can.BusABC):
    """python-can's view of a bench's air. Messages appear as the bench runs (in whatever thread
    runs it); send() injects at the bench's present, or at its next run if another thread runs it."""

    def __init__(self, channel: Bench | int | str, addresses: list[bytes] | None = None,
                 rate_kbps: int = DEFAULT_RATE_KBPS, **kwargs: Any):
        self.bench = channel if isinstance(channel, Bench) else Bench.by_id(int(channel))
        self.addresses = list(addresses or [])
        self.rate_kbps = rate_kbps
        self._inbox: queue.Queue[can.Message] = queue.Queue()
        self._owner = threading.get_ident()
        self.channel_info = f"ledloc air of bench {self.bench.id}"
        self.bench.air.subscribe(self._deliver)
        super().__init__(channel=str(self.bench.id), **kwargs)

    def _deliver(self, record: AirRecord) -> None:
        self._inbox.put(message_of(record))

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        try:
            return self._inbox.get(timeout=timeout) if timeout else self._inbox.get_nowait(), False
        except queue.Empty:
            return None, False

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        packet = packet_of(msg, self.addresses, self.rate_kbps)
        if threading.get_ident() == self._owner:
            self.bench.air.inject(packet)
        else:
            self.bench.air.inject_later(packet)

    def shutdown(self) -> None:
        self.bench.air.unsubscribe(self._deliver)
        super().shutdown()
