"""`serial.serial_for_url("ledloc://<bench id>/<board>")`: a board's UART on an emulated bench."""

from ..serial import EmulatedSerial as Serial

__all__ = ["Serial"]
