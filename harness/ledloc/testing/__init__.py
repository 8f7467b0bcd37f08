"""Test support: the pytest plugin (``plugin``: options, fixtures, markers), hypothesis strategies for
poses and environments (``poses``) and for fault plans (``faults``), and example counts scaled by
the active hypothesis profile (``examples``), the ``dut`` fixture's UART expect (``dut``) and a
failed test's artefacts (``artefacts``). The only layer that imports pytest or hypothesis; nothing
below it may.
"""
