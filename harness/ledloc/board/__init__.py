"""Board data: the board files (``fixtures/boards/*.toml``, the single source of truth for pins,
wiring, geometry, optics, radio and timing), the MCUs' datasheet facts, the display chips' limits,
the firmware's own constants as the Python side needs them (parsed from the firmware's headers),
the header generator that hands the board to the firmware build, and the LED matrix's wiring as
pure maps. Plain data and arithmetic: nothing here touches the emulator or a serial port.
"""

from .description import Board, BoardError, board_names, load_board

__all__ = ["Board", "BoardError", "board_names", "load_board"]
