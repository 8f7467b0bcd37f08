"""The physics around a board that a fix runs in: ambient light, the LDRs' height above the LEDs (so
the sensing range) and sensor noise — what a bench can be given (ledloc.emu.light) and what the
reference needs to judge a fix made in it (ledloc.runs.oracle).
"""

from __future__ import annotations

from dataclasses import dataclass

from ledloc.board.description import Board


@dataclass(frozen=True)
class Environment:
    """Physics a bench can be given (ledloc.light): ambient lx, LDR height mm, noise mV (sigma)."""

    ambient_lux: float
    height_mm: float
    noise_mv: float

    def apply(self, light) -> None:  # noqa: ANN001 - a ledloc.light.Light
        light.ambient_lux = self.ambient_lux
        light.height_mm = self.height_mm
        light.noise_mv = self.noise_mv


def nominal_environment(board: Board) -> Environment:
    return Environment(board.optics.ambient_lux, board.robot.sensor_height_mm, 0.0)


# The ranges drawn. Ambient light up to a dim room's (the LDRs face the floor, shaded by the robot);
# heights from half the design (brighter on axis: the LDRs darken longest; the narrow beam shrinks
# the sensing range, rev-a 0.46 pitch) to twice it (the range grows past one pitch, where Gray
# decoding reports ambiguous LDRs instead of positions); noise up to the board's noise_max_mv, the
# largest the robot is specified for (its fast decisions take their margins from it, robot/decide.h:
# at 34 mV on rev-b, 1.7 times it, a sure-dark LDR was reported lit within a fix; a noisier sensor
# is the ldr-noise fault's matter).
AMBIENT_MAX_LUX = 20.0
HEIGHT_RANGE = (0.5, 2.0)  # times the board's sensor_height_mm
