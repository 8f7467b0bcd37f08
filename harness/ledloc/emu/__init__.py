"""The emulated bench: both boards' firmware under simavr in one simulated clock (the C library in
``emulator/``, bound with ctypes in ``capi``), and the Python faces of its parts — the display chips
wired from the board file (``wiring``), the LEDs' light and the robot's LDRs (``light``), the
radios' air (``air``, and ``canbus`` as a python-can bus), what the floor showed (``display``), VCD
traces (``vcd``, the SPI pins rebuilt from the bytes by ``spi``) and each board's UART as a pyserial
port (``serial``). Subsystems attach to a bench (``Light.attach``, ``Air.attach``); the bench itself
knows none of them.
"""
