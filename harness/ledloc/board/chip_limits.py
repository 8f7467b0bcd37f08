"""Datasheet limits of the display chips, kept apart from the board files (which say how many and how
they are wired) and from the emulator parts (which model their logic).

74HC574 (TI CD74HC574, SCHS183E, §5.1 Absolute Maximum Ratings): DC output source or sink current
per output pin +-35 mA; DC VCC or ground current +-70 mA (the whole package).
"""

from __future__ import annotations

HC574_OUTPUT_MAX_MA = 35.0
HC574_PACKAGE_MAX_MA = 70.0
HC574_OUTPUTS = 8
