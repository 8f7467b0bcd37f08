"""MCU facts (pins, fixed-function pins, ADC inputs, memories, speed grades) loaded by name.

The facts live in data files beside this module (``mcus/<name>.toml``), each citing its datasheet, so
the board loader and the header generator never hard-code a pin or a limit.
"""

from __future__ import annotations

import functools
import itertools
import tomllib
from dataclasses import dataclass
from importlib import resources
from typing import Any

__all__ = ["Mcu", "McuError", "Package", "SpeedGrade", "load_mcu", "mcu_names"]


class McuError(ValueError):
    """An MCU name that has no data file, or a data file that cannot be read."""


@dataclass(frozen=True)
class SpeedGrade:
    """One corner of the safe operating area: at ``vcc_mv`` the MCU runs up to ``max_f_cpu_hz``."""

    vcc_mv: int
    max_f_cpu_hz: int


@dataclass(frozen=True)
class Package:
    """The pins a board can use in one package: digital port pins and analog-only ADC inputs."""

    name: str
    io: tuple[str, ...]
    analog_only: tuple[str, ...]


@dataclass(frozen=True)
class Mcu:
    name: str
    flash_bytes: int
    boot_section_bytes: tuple[int, ...]
    """The sizes a boot section (a bootloader at the top of the flash) can have."""
    sram_bytes: int
    vcc_min_mv: int
    vcc_max_mv: int
    speed_grades: tuple[SpeedGrade, ...]
    adc_inputs: tuple[str, ...]
    """ADC input names in channel order: ``adc_inputs[n]`` is channel n."""
    adc_port_pins: dict[str, str]
    """ADC inputs that share a digital port pin, e.g. ``ADC0 -> PC0``."""
    avcc_vcc_tolerance_mv: int
    aref_min_mv: int
    functions: dict[str, str]
    """Fixed-function pins, e.g. ``RXD -> PD0``."""
    packages: dict[str, Package]

    def max_f_cpu_hz(self, vcc_mv: int) -> int:
        """Highest F_CPU at ``vcc_mv``: straight lines between the speed-grade corners, 0 below the first."""
        grades = self.speed_grades
        if vcc_mv < grades[0].vcc_mv:
            return 0
        for low, high in itertools.pairwise(grades):
            if vcc_mv < high.vcc_mv:
                rise = (high.max_f_cpu_hz - low.max_f_cpu_hz) * (vcc_mv - low.vcc_mv)
                return low.max_f_cpu_hz + rise // (high.vcc_mv - low.vcc_mv)
        return grades[-1].max_f_cpu_hz

    def pin_names(self, package: str) -> tuple[str, ...]:
        """Every name a board may use in ``package``: port pins, then the ADC inputs available there."""
        pkg = self.packages[package]
        shared = tuple(adc for adc, port in self.adc_port_pins.items() if port in pkg.io)
        return pkg.io + shared + pkg.analog_only

    def physical_pin(self, pin: str) -> str:
        """The pin a name refers to: ``ADC3`` and ``PC3`` are the same pin."""
        return self.adc_port_pins.get(pin, pin)

    def adc_channel(self, pin: str) -> int | None:
        """ADC channel of an input named ``ADCn`` or of the port pin it shares; None if not ADC-capable."""
        name = next((adc for adc, port in self.adc_port_pins.items() if port == pin), pin)
        return self.adc_inputs.index(name) if name in self.adc_inputs else None


def mcu_names() -> list[str]:
    """Names of the MCUs that have a data file."""
    return sorted(
        entry.name.removesuffix(".toml")
        for entry in resources.files(__package__).joinpath("mcus").iterdir()
        if entry.name.endswith(".toml")
    )


@functools.cache
def load_mcu(name: str) -> Mcu:
    """The facts for MCU ``name`` (e.g. ``"atmega328p"``); McuError if there is no such MCU."""
    known = mcu_names()
    if name not in known:
        raise McuError(f"unknown MCU {name!r} (known: {', '.join(known)})")
    source = resources.files(__package__).joinpath("mcus", f"{name}.toml")
    try:
        return _parse(_data(name))
    except (tomllib.TOMLDecodeError, KeyError, TypeError) as exc:
        raise McuError(f"{source}: malformed MCU data: {exc!r}") from exc


def _data(name: str) -> dict[str, Any]:
    """An MCU's data file; one with ``based_on`` is that MCU's data with its own keys in their place
    (a smaller sibling of the same datasheet says only what differs)."""
    data = tomllib.loads(resources.files(__package__).joinpath("mcus", f"{name}.toml").read_text("utf-8"))
    base = data.pop("based_on", None)
    return {**_data(base), **data} if base else data


def _parse(data: dict[str, Any]) -> Mcu:
    adc = data["adc"]
    return Mcu(
        name=data["name"],
        flash_bytes=data["flash_bytes"],
        boot_section_bytes=tuple(data["boot_section_bytes"]),
        sram_bytes=data["sram_bytes"],
        vcc_min_mv=data["vcc_min_mv"],
        vcc_max_mv=data["vcc_max_mv"],
        speed_grades=tuple(
            SpeedGrade(grade["vcc_mv"], grade["max_f_cpu_hz"])
            for grade in sorted(data["speed_grades"], key=lambda grade: grade["vcc_mv"])
        ),
        adc_inputs=tuple(adc["inputs"]),
        adc_port_pins=dict(adc["port_pins"]),
        avcc_vcc_tolerance_mv=adc["avcc_vcc_tolerance_mv"],
        aref_min_mv=adc["aref_min_mv"],
        functions=dict(data["functions"]),
        packages={
            name: Package(name, tuple(pkg["io"]), tuple(pkg["analog_only"]))
            for name, pkg in data["packages"].items()
        },
    )
