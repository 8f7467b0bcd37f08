"""The radio protocol's authentication (version 3, docs/radio-protocol.md) on the Python side: a
reference SipHash-2-4, independent of the firmware's C (tests/radio/siphash24_vectors.txt checks
both), and the wire format's tag rule, for tests and benchmarks that forge, replay and verify packets
on the air. Sizes and offsets are read from firmware/common/radio_proto.h.
"""

from __future__ import annotations

from ledloc.board import firmware

PROTO_H = "firmware/common/radio_proto.h"
VERSION = firmware.define(PROTO_H, "RADIO_PROTO_VERSION")
TAG_LEN = firmware.define(PROTO_H, "RADIO_TAG_LEN")
OFF_TYPE = firmware.define(PROTO_H, "RADIO_OFF_TYPE")
OFF_SESSION = firmware.define(PROTO_H, "RADIO_OFF_SESSION")
OFF_SEQ = firmware.define(PROTO_H, "RADIO_OFF_SEQ")
OFF_EPOCH = firmware.define(PROTO_H, "RADIO_OFF_EPOCH")
SAMPLE_REQUEST = firmware.enum_value(PROTO_H, "RADIO_MSG_SAMPLE_REQUEST")
CALIBRATE = firmware.enum_value(PROTO_H, "RADIO_MSG_CALIBRATE")
SAMPLE_REPLY = firmware.enum_value(PROTO_H, "RADIO_MSG_SAMPLE_REPLY")
CAL_REPLY = firmware.enum_value(PROTO_H, "RADIO_MSG_CAL_REPLY")
EPOCH_REPLY = firmware.enum_value(PROTO_H, "RADIO_MSG_EPOCH_REPLY")
DRIVE = firmware.enum_value(PROTO_H, "RADIO_MSG_DRIVE")
DRIVE_REPLY = firmware.enum_value(PROTO_H, "RADIO_MSG_DRIVE_REPLY")
POINTS_LOW = firmware.enum_value(PROTO_H, "RADIO_MSG_POINTS_LOW")
POINTS_HIGH = firmware.enum_value(PROTO_H, "RADIO_MSG_POINTS_HIGH")
ESTIMATE = firmware.enum_value(PROTO_H, "RADIO_MSG_ESTIMATE")
POINTS_REPLY = firmware.enum_value(PROTO_H, "RADIO_MSG_POINTS_REPLY")
ESTIMATE_REPLY = firmware.enum_value(PROTO_H, "RADIO_MSG_ESTIMATE_REPLY")
GOTO_STEP = firmware.enum_value(PROTO_H, "RADIO_MSG_GOTO_STEP")
GOTO_REPLY = firmware.enum_value(PROTO_H, "RADIO_MSG_GOTO_REPLY")
TRACK_STEP = firmware.enum_value(PROTO_H, "RADIO_MSG_TRACK_STEP")
TRACK_REPLY = firmware.enum_value(PROTO_H, "RADIO_MSG_TRACK_REPLY")
DECIDE_REQUEST = firmware.enum_value(PROTO_H, "RADIO_MSG_DECIDE_REQUEST")
REQUESTS = (SAMPLE_REQUEST, CALIBRATE, DRIVE, POINTS_LOW, POINTS_HIGH, ESTIMATE, GOTO_STEP, TRACK_STEP,
            DECIDE_REQUEST)
LENGTHS = {t: firmware.define(PROTO_H, f"RADIO_LEN_{n}") for t, n in (
    (SAMPLE_REQUEST, "SAMPLE_REQUEST"), (CALIBRATE, "CALIBRATE"), (DRIVE, "DRIVE"),
    (POINTS_LOW, "POINTS"), (POINTS_HIGH, "POINTS"), (ESTIMATE, "ESTIMATE"),
    (SAMPLE_REPLY, "SAMPLE_REPLY"), (CAL_REPLY, "CAL_REPLY"), (EPOCH_REPLY, "EPOCH_REPLY"),
    (DRIVE_REPLY, "DRIVE_REPLY"), (POINTS_REPLY, "POINTS_REPLY"), (ESTIMATE_REPLY, "ESTIMATE_REPLY"),
    (GOTO_STEP, "GOTO_STEP"), (GOTO_REPLY, "GOTO_REPLY"),
    (TRACK_STEP, "TRACK_STEP"), (TRACK_REPLY, "TRACK_REPLY"), (DECIDE_REQUEST, "DECIDE_REQUEST"))}

_MASK = (1 << 64) - 1


def _rotl(x: int, r: int) -> int:
    return ((x << r) | (x >> (64 - r))) & _MASK


def _round(v: list[int]) -> None:
    v[0] = (v[0] + v[1]) & _MASK
    v[1] = _rotl(v[1], 13) ^ v[0]
    v[0] = _rotl(v[0], 32)
    v[2] = (v[2] + v[3]) & _MASK
    v[3] = _rotl(v[3], 16) ^ v[2]
    v[0] = (v[0] + v[3]) & _MASK
    v[3] = _rotl(v[3], 21) ^ v[0]
    v[2] = (v[2] + v[1]) & _MASK
    v[1] = _rotl(v[1], 17) ^ v[2]
    v[2] = _rotl(v[2], 32)


def siphash24(key: bytes, data: bytes) -> bytes:
    """SipHash-2-4 of data under a 16-byte key (Aumasson & Bernstein 2012), the 8 bytes little-endian."""
    k0, k1 = int.from_bytes(key[:8], "little"), int.from_bytes(key[8:16], "little")
    v = [k0 ^ 0x736F6D6570736575, k1 ^ 0x646F72616E646F6D, k0 ^ 0x6C7967656E657261, k1 ^ 0x7465646279746573]
    tail = len(data) % 8
    words = [int.from_bytes(data[i:i + 8], "little") for i in range(0, len(data) - tail, 8)]
    words.append(int.from_bytes(data[len(data) - tail:], "little") | ((len(data) & 0xFF) << 56))
    for m in words:
        v[3] ^= m
        _round(v)
        _round(v)
        v[0] ^= m
    v[2] ^= 0xFF
    for _ in range(4):
        _round(v)
    return (v[0] ^ v[1] ^ v[2] ^ v[3]).to_bytes(8, "little")


def is_request(payload: bytes) -> bool:
    return len(payload) > OFF_TYPE and payload[OFF_TYPE] in REQUESTS


def request_numbers(payload: bytes) -> tuple[int, int, int]:
    """(session, seq, epoch) of a request on the air."""
    def u16(off: int) -> int:
        return int.from_bytes(payload[off:off + 2], "little")
    return u16(OFF_SESSION), u16(OFF_SEQ), u16(OFF_EPOCH)


def tag(key: bytes, body: bytes, session: int = 0, seq: int = 0, reply: bool = False) -> bytes:
    """The tag of a message's bytes before the tag: a reply's covers (session, seq) of its request."""
    context = session.to_bytes(2, "little") + seq.to_bytes(2, "little") if reply else b""
    return siphash24(key, context + body)


def authentic(key: bytes, payload: bytes, session: int = 0, seq: int = 0) -> bool:
    """Does the payload's tag check under key (a reply's as the answer to request (session, seq))?"""
    if len(payload) < 2 + TAG_LEN:
        return False
    body, got = payload[:-TAG_LEN], payload[-TAG_LEN:]
    return tag(key, body, session, seq, reply=not is_request(payload)) == got


def seal(key: bytes, body: bytes, session: int = 0, seq: int = 0) -> bytes:
    """body + its tag (a reply's under its request's (session, seq))."""
    return body + tag(key, body, session, seq, reply=body[OFF_TYPE] not in REQUESTS)
