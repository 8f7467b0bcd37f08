"""The independent reference: geometry, search strategies and estimators, the light/LDR/ADC model
(optics) and how soon a frame's decision can be proven from it (decision), written from the paper's
equations and the datasheets, not from the firmware or the emulator's C models, for tests to compare
the device's output with. numpy only: it imports nothing else of ledloc (a board description is read
through its attributes).
"""
