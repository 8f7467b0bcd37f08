"""Faults as data: seeded fault plans (``plan``) that install on an emulated bench and replay as they
ran, and what the reference says a hardware fault does to a scan (``effects``: which LEDs go dark or
stay lit, which LDR is broken, whether a pose can notice it).
"""
