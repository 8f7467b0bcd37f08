"""The host side of the scanner, as on a real bench: real serial ports opened exclusively (``ports``),
the client of the scanner's line protocol (``client``), one fix through ``LOC`` with its reply parsed
(``locate``), the robot driven to a point with ``GOTO`` (``goto``), and a serial device served with
RFC 2217 on loopback (``rfc2217``). It talks to any pyserial port — a real UNO or the emulated one —
and imports nothing of the emulator.
"""
