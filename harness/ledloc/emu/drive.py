"""The robot's wheels on the emulated bench, reached as ``bench.drive``.

Two ``servo`` parts (emulator/parts/servo.c, one per wheel) on the robot board read the pulses on the
board file's ``servo_left`` / ``servo_right`` pins and turn them into shaft speeds; a ``drive`` part
(emulator/parts/drive.c) integrates the robot's pose from them, and the LDR part follows that pose
(emulator/src/motion.c), so the robot's sensors see the floor from where it has driven to.

:meth:`Drive.wire` configures all three from the board file's ``[robot.drive]``; afterwards the pose,
each wheel's speeds and the last pulse widths can be read at the robot board's present, and slip and
mismatch are settable physical properties. Coordinates as in :mod:`ledloc.emu.light`: LED pitches from
LED (0, 0), heading in degrees counter-clockwise from +x.
"""

from __future__ import annotations

import math
from ctypes import POINTER, c_char_p, c_double, c_int, c_void_p
from typing import TYPE_CHECKING

from . import capi as emu

if TYPE_CHECKING:
    from ledloc.board.description import Board
    from ledloc.board.description import Drive as DriveSpec
    from ledloc.emu.bench import Bench

DRIVE_PART = "drive"
SERVO_PARTS = ("servo_left", "servo_right")  # the wheels, as the board file's pins are named
ROBOT = "robot"
SERVO_SPEED, SERVO_TARGET, SERVO_PULSE = 0, 1, 2  # lle_servo_speed's readings

emu.declare({
    "lle_drive_link": (c_int, [c_void_p, c_char_p, c_char_p, c_char_p, c_char_p]),
    "lle_drive_set_pose": (c_int, [c_void_p, c_char_p, c_double, c_double, c_double]),
    "lle_drive_pose": (c_int, [c_void_p, c_char_p, POINTER(c_double)]),
    "lle_drive_wheel_speed": (c_double, [c_void_p, c_char_p, c_int]),
    "lle_servo_speed": (c_double, [c_void_p, c_char_p, c_int]),
})

SERVO_KEYS = ("neutral_us", "dead_band_us", "full_speed_offset_us", "pulse_min_us", "pulse_max_us",
              "frame_min_us", "frame_max_us", "no_load_rpm", "tau_ms")


def servo_config(drive: DriveSpec) -> str:
    """The ``servo`` part's config words: the board file's servo figures, every one."""
    return " ".join(f"{key}={float(getattr(drive, key))!r}" for key in SERVO_KEYS)


def drive_config(drive: DriveSpec) -> str:
    return f"wheel_diameter_mm={drive.wheel_diameter_mm!r} wheel_base_mm={drive.wheel_base_mm!r}"


class Drive:
    """The wheels and the body's pose on a bench: wiring, readings, slip and mismatch."""

    def __init__(self, bench: Bench):
        self._bench = bench
        self.board: Board | None = None

    @classmethod
    def attach(cls, bench: Bench, board: Board, robot: str = ROBOT, pins: bool = True,
               ldr: str | None = "ldr") -> Drive:
        """A Drive wired on the bench from the board file, attached as bench.drive. pins: the servos
        read the robot's servo pins (False: nothing drives them but the caller, through
        ``servo_left.PWM``); ldr: the LDR part that follows the pose (None: none)."""
        drive = cls(bench)
        drive.wire(board, robot, pins, ldr)
        bench.attach("drive", drive)
        return drive

    def wire(self, board: Board, robot: str = ROBOT, pins: bool = True, ldr: str | None = "ldr") -> None:
        spec = board.drive
        for servo in SERVO_PARTS:
            self._bench.add_part(robot, "servo", servo, servo_config(spec))
            if pins:
                self._bench.connect(f"{robot}.{board.robot.pins[servo]}", f"{servo}.PWM")
        self._bench.add_part(robot, "drive", DRIVE_PART, drive_config(spec))
        lib = emu.library()
        self._bench._check(lib.lle_drive_link(self._bench._h, DRIVE_PART.encode(), SERVO_PARTS[0].encode(),
                                              SERVO_PARTS[1].encode(), ldr.encode() if ldr else None))
        self.board = board

    # -- readings at the robot board's present ---------------------------------------------------
    @property
    def pitch_mm(self) -> float:
        if self.board is None:
            raise RuntimeError("this Drive is not wired: Drive.attach(bench, board) wires it")
        return self.board.matrix.pitch_mm

    def pose_mm(self) -> tuple[float, float, float]:
        """(x mm, y mm, heading deg) now."""
        out = (c_double * 3)()
        self._bench._check(emu.library().lle_drive_pose(self._bench._h, DRIVE_PART.encode(), out))
        return out[0], out[1], out[2]

    @property
    def pose(self) -> tuple[float, float, float]:
        """(x, y, heading) now: LED pitches and degrees (as bench.light.pose)."""
        x, y, heading = self.pose_mm()
        return x / self.pitch_mm, y / self.pitch_mm, heading

    def set_pose(self, x_pitch: float, y_pitch: float, heading_deg: float) -> None:
        """Put the robot there now (the LDRs follow; the wheels keep turning)."""
        pitch = self.pitch_mm
        rc = emu.library().lle_drive_set_pose(self._bench._h, DRIVE_PART.encode(), x_pitch * pitch,
                                              y_pitch * pitch, heading_deg)
        self._bench._check(rc)

    def wheel_speed(self, wheel: int) -> float:
        """Wheel 0 (left) or 1 (right): ground speed now, m/s, forward positive."""
        return self._read(emu.library().lle_drive_wheel_speed, DRIVE_PART, wheel)

    def shaft_speed(self, wheel: int) -> float:
        """Servo ``wheel``'s shaft speed now, rad/s, counter-clockwise seen from the shaft end positive."""
        return self._read(emu.library().lle_servo_speed, SERVO_PARTS[wheel], SERVO_SPEED)

    def shaft_target(self, wheel: int) -> float:
        """The speed servo ``wheel``'s shaft is heading for (its last pulse, or 0 unpowered), rad/s."""
        return self._read(emu.library().lle_servo_speed, SERVO_PARTS[wheel], SERVO_TARGET)

    def last_pulse_us(self, wheel: int) -> float:
        """The width of servo ``wheel``'s last whole pulse, us (0 before the first)."""
        return self._read(emu.library().lle_servo_speed, SERVO_PARTS[wheel], SERVO_PULSE)

    # -- physical properties ---------------------------------------------------------------------
    def set_slip(self, mean: float, sigma: float = 0.0, period_ms: float | None = None) -> None:
        """Each wheel's slip (ground = (1 - slip) x rim speed): the mean, and with sigma > 0 redrawn every
        period_ms from the bench seed."""
        words: dict[str, float] = {"slip": mean, "slip_sigma": sigma}
        if period_ms is not None:
            words["slip_period_ms"] = period_ms
        self._bench.set_part(DRIVE_PART, **words)

    def set_mismatch(self, mismatch: float) -> None:
        """The right wheel's effective radius r (1 + m/2), the left one's r (1 - m/2)."""
        self._bench.set_part(DRIVE_PART, mismatch=mismatch)

    def _read(self, fn, name: str, what: int) -> float:  # noqa: ANN001 - a ctypes function
        value = fn(self._bench._h, name.encode(), what)
        if math.isnan(value):
            self._bench._check(emu.LLE_ERR_ARG)
        return value
