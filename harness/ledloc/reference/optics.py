"""Reference light, LDR and ADC model: what an LDR of the robot should read, computed with numpy from
the physics and the data sheets, independently of the emulator's C model (emulator/parts/ldr.c), so
a test can compare the emulated (or real) device with it.

Sources: docs/parts.md ("ldr") and docs/simavr.md ("ADC"),
docs/geometry.md ("Optics and LDR model"), the ATmega328P data sheet (Atmel-8271) §24.

Coordinates here are millimetres in the floor plane (LED (row 0, col 0) at the origin, x along the
columns, y along the rows; LED (r, c) at (c * pitch, r * pitch)), headings in degrees counter-clockwise
from +x; :meth:`Optics.lux_model` gives the per-LED illuminance in the pitch coordinates that
:mod:`ledloc.reference.geometry` uses.

The model, in full:

- LED (white 5 mm, ~5 cd, half-angle 30 deg): a point source with a cos^m beam,
  I(theta) = I0 cos^m(theta), m = -ln 2 / ln cos(half angle) (half intensity at the half angle).
- LDR facing down at height h: E = I0 (h/d)^(m+1) / d^2 lx (I0 in cd, d in metres, d^2 = r^2 + h^2 for
  a lateral offset r), summed over the LEDs lit at the instant, plus the ambient illuminance.
- GL5528: G(E) = 1/R(E) + 1/R_dark, R(E) = R10 (E / 10 lx)^-gamma (E = 0: G = 1/R_dark). G follows a
  first-order lag towards G(E), tau_rise while brightening (G(E) > G), tau_decay while darkening.
- Divider: ldr-to-gnd V = AVCC R / (R + R_fixed); ldr-to-avcc V = AVCC R_fixed / (R + R_fixed).
- ADC: see :func:`adc_count` (the data sheet, a real chip) and :func:`device_adc_count` (what the
  emulated chip shows).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ledloc.board.description import Board

__all__ = [
    "ADC_FULL_SCALE_DATASHEET",
    "ADC_FULL_SCALE_SIMAVR",
    "ADC_MAX",
    "Divider",
    "Ldr",
    "Model",
    "Optics",
    "adc_count",
    "beam_exponent",
    "device_adc_count",
    "led_positions_mm",
    "sensor_positions_mm",
]

MM_PER_M = 1000.0
MS_PER_S = 1000.0
R10_LUX = 10.0  # GL5528 data sheet: the light resistance is specified at 10 lx
# ATmega328P data sheet §24.7 "ADC Conversion Result": ADC = V_in * 1024 / V_ref, 10 bits.
ADC_FULL_SCALE_DATASHEET = 1024
ADC_MAX = 1023
# simavr 1.6 avr_adc.c, avr_adc_read_l: reg = (mV * 0x3ff) / vref, clipped to 0x3ff.
ADC_FULL_SCALE_SIMAVR = 0x3FF
DIVIDERS = ("ldr-to-gnd", "ldr-to-avcc")

ArrayLike = float | Sequence[float] | np.ndarray


# ------------------------------------------------------------------------------------ geometry


def led_positions_mm(rows: int, cols: int, pitch_mm: float) -> np.ndarray:
    """(x, y) in mm of every LED in index order (LED k = row * cols + col), shape (rows * cols, 2)."""
    row, col = np.divmod(np.arange(rows * cols), cols)
    return np.column_stack([col * pitch_mm, row * pitch_mm]).astype(float)


def sensor_positions_mm(x_mm: float, y_mm: float, heading_deg: float, radius_mm: float, count: int,
                        angle0_deg: float = 0.0) -> np.ndarray:
    """(x, y) in mm of the LDRs for a pose, shape (count, 2): LDR k on the ring of radius ``radius_mm``
    at angle heading + angle0 + k * 360 / count."""
    angles = np.radians(heading_deg + angle0_deg + np.arange(count) * 360.0 / count)
    return np.column_stack([x_mm + radius_mm * np.cos(angles), y_mm + radius_mm * np.sin(angles)])


# ------------------------------------------------------------------------------------ light


def beam_exponent(half_angle_deg: float) -> float:
    """m of the cos^m beam whose intensity halves at ``half_angle_deg``: m = -ln 2 / ln cos(half angle)."""
    if not 0 < half_angle_deg < 90:
        raise ValueError(f"the half angle must be strictly between 0 and 90 degrees, got {half_angle_deg}")
    return -math.log(2.0) / math.log(math.cos(math.radians(half_angle_deg)))


@dataclass(frozen=True)
class Optics:
    """LEDs of the floor seen by downward-facing LDRs ``height_mm`` above the LED plane."""

    intensity_cd: float
    half_angle_deg: float
    height_mm: float

    @classmethod
    def from_board(cls, board: Board) -> Optics:
        optics = board.optics
        return cls(optics.led_intensity_cd, optics.led_half_angle_deg, board.robot.sensor_height_mm)

    @property
    def m(self) -> float:
        return beam_exponent(self.half_angle_deg)

    def lux_at(self, lateral_mm: ArrayLike) -> np.ndarray:
        """Illuminance (lx) from one lit LED at a lateral offset (mm) in the floor plane:
        E = I0 (h/d)^(m+1) / d^2 with d^2 = r^2 + h^2 in metres."""
        r_m = np.asarray(lateral_mm, dtype=float) / MM_PER_M
        h_m = self.height_mm / MM_PER_M
        d2 = r_m**2 + h_m**2
        return self.intensity_cd * (h_m**2 / d2) ** ((self.m + 1.0) / 2.0) / d2

    def lateral_for_lux(self, lux: float) -> float:
        """The lateral offset (mm) at which one LED gives exactly ``lux``; 0 when even the on-axis
        illuminance I0 / h^2 is below it. E falls monotonically with the offset, so a point gives at
        least ``lux`` exactly when its offset is at most this. Closed form: E = I0 h^(m+1) / d^(m+3)."""
        if lux <= 0:
            raise ValueError(f"the illuminance must be > 0 lx, got {lux}")
        h_m = self.height_mm / MM_PER_M
        d_m = (self.intensity_cd * h_m ** (self.m + 1.0) / lux) ** (1.0 / (self.m + 3.0))
        return math.sqrt(max(d_m**2 - h_m**2, 0.0)) * MM_PER_M

    def table(self, sensors_mm: np.ndarray, leds_mm: np.ndarray) -> np.ndarray:
        """Illuminance at each sensor from each LED alone, shape (sensors, LEDs)."""
        sensors_mm, leds_mm = np.atleast_2d(sensors_mm), np.atleast_2d(leds_mm)
        lateral = np.linalg.norm(sensors_mm[:, None, :] - leds_mm[None, :, :], axis=-1)
        return self.lux_at(lateral)

    def illuminance(self, sensors_mm: np.ndarray, leds_mm: np.ndarray, lit: ArrayLike,
                    ambient_lux: float = 0.0) -> np.ndarray:
        """Illuminance at each sensor (lx) for lit set(s) ``lit``: bool of shape (LEDs,) -> (sensors,),
        or (T, LEDs) -> (T, sensors); plus the ambient illuminance."""
        lit = np.asarray(lit, dtype=float)
        return lit @ self.table(sensors_mm, leds_mm).T + ambient_lux

    def lux_model(self, pitch_mm: float) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
        """A :data:`ledloc.reference.geometry.LuxModel`: (sensor_xy, led_xy) in pitches -> (N, M) lx."""

        def lux(sensor_xy: np.ndarray, led_xy: np.ndarray) -> np.ndarray:
            return self.table(np.asarray(sensor_xy) * pitch_mm, np.asarray(led_xy) * pitch_mm)

        return lux


# ------------------------------------------------------------------------------------ LDR


@dataclass(frozen=True)
class Ldr:
    """A GL5528-class LDR: steady-state G(E) and its first-order dynamics on conductance."""

    r10_ohm: float
    gamma: float
    r_dark_ohm: float
    tau_rise_s: float
    tau_decay_s: float

    @classmethod
    def from_board(cls, board: Board) -> Ldr:
        ldr = board.ldr
        return cls(ldr.r10_ohm, ldr.gamma, ldr.r_dark_ohm, ldr.tau_rise_ms / MS_PER_S,
                   ldr.tau_decay_ms / MS_PER_S)

    def conductance(self, lux: ArrayLike) -> np.ndarray:
        """Steady-state conductance (S): G(E) = (E / 10 lx)^gamma / R10 + 1 / R_dark."""
        lux = np.asarray(lux, dtype=float)
        light = np.where(lux > 0, np.maximum(lux, 0.0) / R10_LUX, 0.0) ** self.gamma / self.r10_ohm
        return light + 1.0 / self.r_dark_ohm

    def resistance(self, lux: ArrayLike) -> np.ndarray:
        """Steady-state resistance (ohm): R10 (E / 10 lx)^-gamma in parallel with R_dark."""
        return 1.0 / self.conductance(lux)

    def response(self, t_s: ArrayLike, lux: ArrayLike, g0: ArrayLike, at_s: ArrayLike) -> np.ndarray:
        """The exact conductance (S) at the instants ``at_s`` for a piecewise-constant illuminance.

        ``t_s`` (n,): increasing start times of the segments; ``lux`` (n,) or (n, sensors): the
        illuminance from t_s[i] until t_s[i+1] (the last segment lasts for ever); ``g0``: the conductance
        at t_s[0] (scalar or (sensors,)); ``at_s`` (k,): instants >= t_s[0], in any order. Returns (k,) or
        (k, sensors).

        Within a segment G moves monotonically towards the same target G(E), never across it, so one
        time constant applies to the whole segment (tau_rise if G(E) > G at its start, else tau_decay)
        and G(t) = G(E) + (G_start - G(E)) exp(-(t - t_start) / tau) holds exactly on it.
        """
        t = np.asarray(t_s, dtype=float)
        targets = self.conductance(lux)
        at = np.asarray(at_s, dtype=float)
        if t.ndim != 1 or len(t) == 0 or np.any(np.diff(t) < 0):
            raise ValueError("t_s must be a non-empty increasing sequence of segment start times")
        if len(targets) != len(t):
            raise ValueError(f"{len(t)} segment times but {len(targets)} illuminance values")
        if np.any(at < t[0]):
            raise ValueError("every instant must be at or after the first segment's start")
        segment = np.searchsorted(t, at, side="right") - 1
        g_start = np.broadcast_to(np.asarray(g0, dtype=float), targets.shape[1:]).astype(float)
        out = np.empty((len(at), *targets.shape[1:]))
        for i in range(len(t)):
            here = segment == i
            if np.any(here):
                out[here] = self.step(g_start, targets[i], at[here, None] - t[i] if targets.ndim > 1
                                       else at[here] - t[i])
            if i + 1 < len(t):
                g_start = self.step(g_start, targets[i], t[i + 1] - t[i])
        return out

    def step(self, g: ArrayLike, target: ArrayLike, dt: ArrayLike) -> np.ndarray:
        """The exact first-order step from conductance ``g`` towards a constant ``target`` over ``dt`` s:
        tau_rise if the target lies above ``g``, else tau_decay (elementwise)."""
        g, target = np.asarray(g, dtype=float), np.asarray(target, dtype=float)
        tau = np.where(target > g, self.tau_rise_s, self.tau_decay_s)
        return target + (g - target) * np.exp(-np.asarray(dt) / tau)


# ------------------------------------------------------------------------------------ divider, ADC


@dataclass(frozen=True)
class Divider:
    """The LDR with a fixed resistor across AVCC, its middle on the ADC pin."""

    kind: str
    r_fixed_ohm: float
    avcc_mv: float

    def __post_init__(self) -> None:
        if self.kind not in DIVIDERS:
            raise ValueError(f"divider must be one of {DIVIDERS}, got {self.kind!r}")

    @classmethod
    def from_board(cls, board: Board) -> Divider:
        return cls(board.ldr.divider, board.ldr.r_fixed_ohm, board.robot.avcc_mv)

    def voltage_mv(self, r_ohm: ArrayLike) -> np.ndarray:
        """ldr-to-gnd: AVCC R / (R + R_fixed); ldr-to-avcc: AVCC R_fixed / (R + R_fixed)."""
        r = np.asarray(r_ohm, dtype=float)
        low_side = r if self.kind == "ldr-to-gnd" else self.r_fixed_ohm
        return self.avcc_mv * low_side / (r + self.r_fixed_ohm)


def adc_count(v_mv: ArrayLike, vref_mv: float) -> np.ndarray:
    """The conversion result of a real ATmega328P (data sheet §24.7): ADC = floor(V_in * 1024 / V_ref),
    at most 1023 (and at least 0). The docs/parts.md figures (1013 dark, 610 at 10 lx ...) are these."""
    v = np.asarray(v_mv, dtype=float)
    counts = np.floor(v * ADC_FULL_SCALE_DATASHEET / vref_mv)
    return np.clip(counts, 0, ADC_MAX).astype(int)


def device_adc_count(v_mv: ArrayLike, vref_mv: float) -> np.ndarray:
    """What the *emulated* ATmega328P reads: use this, not :func:`adc_count`, against an emulated bench.

    The ldr part raises the divider voltage rounded to whole millivolts (simavr's ADC input IRQ
    carries integer mV) at the instant the conversion starts, and simavr 1.6 (avr_adc.c,
    avr_adc_read_l) converts it with integer arithmetic as ``(mV * 0x3ff) / vref_mV``: floor, scaled
    by 1023 instead of the data sheet's 1024, clipped to 1023. With AVCC = V_ref = 5 V the emulated
    count is 0..1 (at most ~1.1 before flooring) below the data sheet's for the same voltage, so a
    +-2-count oracle must compare the emulated device with this function and a real chip with
    :func:`adc_count`.
    """
    mv = np.floor(np.asarray(v_mv, dtype=float) + 0.5)  # the part's lround for V >= 0
    counts = np.floor(np.maximum(mv, 0) * ADC_FULL_SCALE_SIMAVR / vref_mv)
    return np.clip(counts, 0, ADC_MAX).astype(int)


# ------------------------------------------------------------------------------------ a whole board


@dataclass(frozen=True)
class Model:
    """The reference for one board file: floor, robot ring, optics, LDR, divider, ADC reference."""

    rows: int
    cols: int
    pitch_mm: float
    sensors: int
    radius_mm: float
    angle0_deg: float
    optics: Optics
    ldr: Ldr
    divider: Divider
    vref_mv: float
    ambient_lux: float
    detect_threshold_lux: float
    phases: int
    decision_band: float
    # The ambient light the device's lit threshold was designed for (the board file's); None: the
    # same as ambient_lux. See with_environment.
    design_ambient_lux: float | None = None

    @classmethod
    def from_board(cls, board: Board) -> Model:
        r, m = board.robot, board.matrix
        return cls(rows=m.rows, cols=m.cols, pitch_mm=m.pitch_mm, sensors=r.sensor_count,
                   radius_mm=r.sensor_radius_mm, angle0_deg=r.sensor0_angle_deg,
                   optics=Optics.from_board(board), ldr=Ldr.from_board(board),
                   divider=Divider.from_board(board),
                   vref_mv=r.aref_mv, ambient_lux=board.optics.ambient_lux,
                   detect_threshold_lux=board.optics.detect_threshold_lux, phases=m.decoder_phases,
                   decision_band=board.optics.decision_band)

    def with_environment(self, ambient_lux: float | None = None, height_mm: float | None = None) -> Model:
        """The same board under other physics: ambient light and the LDRs' height above the LEDs (so
        another sensing range). The device's lit step stays what the board file designed it for."""
        design = self.ambient_lux if self.design_ambient_lux is None else self.design_ambient_lux
        optics = self.optics if height_mm is None else replace(self.optics, height_mm=height_mm)
        return replace(self, optics=optics, design_ambient_lux=design,
                       ambient_lux=self.ambient_lux if ambient_lux is None else ambient_lux)

    def led_positions_mm(self) -> np.ndarray:
        return led_positions_mm(self.rows, self.cols, self.pitch_mm)

    def sensor_positions_mm(self, x_pitch: float, y_pitch: float, heading_deg: float) -> np.ndarray:
        """LDR positions (mm) for a pose given, like the host protocol, in pitches and degrees."""
        return sensor_positions_mm(x_pitch * self.pitch_mm, y_pitch * self.pitch_mm, heading_deg,
                                   self.radius_mm, self.sensors, self.angle0_deg)

    def illuminance(self, x_pitch: float, y_pitch: float, heading_deg: float, lit: ArrayLike,
                    ambient_lux: float | None = None) -> np.ndarray:
        """Illuminance (lx) at each LDR for a pose and lit set(s) (bool per LED, index order)."""
        ambient = self.ambient_lux if ambient_lux is None else ambient_lux
        return self.optics.illuminance(self.sensor_positions_mm(x_pitch, y_pitch, heading_deg),
                                       self.led_positions_mm(), lit, ambient)

    def counts(self, lux: ArrayLike, device: bool = True) -> np.ndarray:
        """Steady-state ADC counts at an illuminance: the emulated device's (default) or the data sheet's."""
        mv = self.divider.voltage_mv(self.ldr.resistance(lux))
        return device_adc_count(mv, self.vref_mv) if device else adc_count(mv, self.vref_mv)

    def sensing_range_mm(self, duty: float | None = None) -> float:
        """The sensing range: the largest lateral offset (mm, LDR to LED in the floor plane) at which one
        LED alone, shown by the display at ``duty`` (default 1 / decoder phases: an LED is lit only in
        its own phase), gives an LDR a refresh-average illuminance ``duty * E(r)`` of at least
        detect_threshold_lux — the quantity the board file defines that threshold on. No ambient light,
        no other LED. E falls monotonically with the offset, so the LDR sees the LED exactly when it is
        within this range. 0 when even the on-axis LED stays below the threshold."""
        duty = 1.0 / self.phases if duty is None else duty
        if not 0 < duty <= 1:
            raise ValueError(f"duty must be in (0, 1], got {duty}")
        return self.optics.lateral_for_lux(self.detect_threshold_lux / duty)

    def sensing_range_pitch(self, duty: float | None = None) -> float:
        return self.sensing_range_mm(duty) / self.pitch_mm

    # ---------------------------------------------------------------- deciding light under the display

    @property
    def duty(self) -> float:
        """The share of the time an LED is on while the display multiplexes (1 / decoder phases)."""
        return 1.0 / self.phases

    @property
    def threshold_on_lux(self) -> float:
        """The illuminance an LED must give *while on* for its refresh average to reach the threshold."""
        return self.detect_threshold_lux / self.duty

    def _weights(self) -> tuple[float, float]:
        return self.duty / self.ldr.tau_rise_s, (1.0 - self.duty) / self.ldr.tau_decay_s

    def average_conductance(self, on_lux: ArrayLike, ambient_lux: float | None = None) -> np.ndarray:
        """The LDR's periodic-average conductance (S) under light that is ``on_lux`` during the duty and
        ambient otherwise: in the periodic steady state (refresh period << tau) the on and off stretches
        pull equally, duty (G_on - G) / tau_rise = (1 - duty) (G - G_off) / tau_decay."""
        ambient = self.ambient_lux if ambient_lux is None else ambient_lux
        w_on, w_off = self._weights()
        g_on = self.ldr.conductance(ambient + np.asarray(on_lux, dtype=float))
        g_off = self.ldr.conductance(ambient)
        return (w_on * g_on + w_off * g_off) / (w_on + w_off)

    def increment(self, on_lux: ArrayLike) -> np.ndarray:
        """The average conductance (S) an LED giving ``on_lux`` while on adds above the ambient's."""
        return self.average_conductance(on_lux) - self.ldr.conductance(self.ambient_lux)

    def step_edges(self) -> tuple[float, float, float]:
        """The device's lit step and the decision band's edges, as conductance increments (S) over the
        dark reference: (threshold / band, threshold, threshold x band), each the increment of one LED
        at that illuminance while on, at the ambient light the board file designed the step for
        (robot/ldr.h: the device decides on this step in conductance, whatever the ambient)."""
        ambient = self.ambient_lux if self.design_ambient_lux is None else self.design_ambient_lux
        g_off = float(self.ldr.conductance(ambient))
        on = self.threshold_on_lux * np.array([1 / self.decision_band, 1.0, self.decision_band])
        lo, thr, hi = (self.average_conductance(on, ambient) - g_off).tolist()
        return lo, thr, hi

    def step_q12(self) -> int:
        """The device's default lit step: R_fixed x the threshold's increment, in Q12 (robot/ldr.c)."""
        return int(math.floor(self.step_edges()[1] * self.divider.r_fixed_ohm * 4096 + 0.5))

    def frame_hold_s(self) -> float:
        """How long a frame must be held so that an LDR decides right whatever it saw before, whenever
        its light is outside [threshold / band, threshold x band] (firmware/common/frame_hold.h gives
        the derivation); whole milliseconds, rounded up, as the firmware holds it."""
        w_on, w_off = self._weights()
        tau_avg = 1.0 / (w_on + w_off)
        tau_down = max(self.ldr.tau_decay_s, tau_avg)
        g = self.average_conductance
        g_off, g_thr = float(g(0.0)), float(g(self.threshold_on_lux))
        g_max = float(g(self.optics.lux_at(0.0)))
        g_lo = float(g(self.threshold_on_lux / self.decision_band))
        g_hi = float(g(self.threshold_on_lux * self.decision_band))
        darken = tau_down * math.log((g_max - g_lo) / (g_thr - g_lo))
        brighten = tau_avg * math.log((g_hi - g_off) / (g_hi - g_thr))
        return (math.floor(max(darken, brighten) * MS_PER_S) + 1) / MS_PER_S

    def dark_settle_s(self) -> float:
        """How long the floor must stay dark before a dark reference is right to one ADC count, from an
        LDR that had an LED right under it (firmware/scanner/recalibrate.h gives the derivation): the
        conductance's excess over dark decays with tau_down, and one count near dark is worth
        (1 + s)^2 / (1024 R_fixed) of conductance (s = R_fixed G_off). Whole milliseconds, rounded up."""
        w_on, w_off = self._weights()
        tau_down = max(self.ldr.tau_decay_s, 1.0 / (w_on + w_off))
        g = self.average_conductance
        g_off, g_max = float(g(0.0)), float(g(self.optics.lux_at(0.0)))
        r_fixed = self.divider.r_fixed_ohm
        per_count = (1.0 + r_fixed * g_off) ** 2 / (ADC_FULL_SCALE_DATASHEET * r_fixed)
        return (math.floor(tau_down * math.log((g_max - g_off) / per_count) * MS_PER_S) + 1) / MS_PER_S

    def _pose_table(self, x_pitch: float, y_pitch: float, heading_deg: float) -> np.ndarray:
        """Illuminance at each LDR of the robot at this pose from each LED alone, (sensors, LEDs)."""
        sensors = self.sensor_positions_mm(x_pitch, y_pitch, heading_deg)
        return self.optics.table(sensors, self.led_positions_mm())

    def decisions(self, x_pitch: float, y_pitch: float, heading_deg: float, lit: ArrayLike) -> np.ndarray:
        """What each LDR must report for a frame lighting ``lit`` (bool per LED): 1 lit, 0 dark, -1
        either (its light lies in the decision band).

        In conductance increments over the dark reference, as the device decides (step_edges). Lit for
        sure: one LED alone adds at least the band's upper edge. Dark for sure: even the lit LEDs'
        increments summed stay at most its lower edge -- a bound whatever the phases they share: the
        LDR's G(E) is concave, so increments of light that share a phase add less than their separate
        increments."""
        increments = self.increment(self._pose_table(x_pitch, y_pitch, heading_deg))
        on = increments[:, np.asarray(lit, dtype=bool)]
        lo, _, hi = self.step_edges()
        if not on.size:
            return np.zeros(len(increments), dtype=int)
        sure_lit = (on >= hi).any(axis=1)
        sure_dark = on.sum(axis=1) <= lo
        return np.where(sure_lit, 1, np.where(sure_dark, 0, -1))

    def pose_increments(self, x_pitch: float, y_pitch: float, heading_deg: float) -> np.ndarray:
        """Per LDR and LED, the conductance increment that LED alone adds (sensors, LEDs)."""
        return self.increment(self._pose_table(x_pitch, y_pitch, heading_deg))

    def threshold_decisions(self, increments: np.ndarray, lit: ArrayLike) -> np.ndarray:
        """Each LDR's bit (bool) for a frame lighting ``lit``, given :meth:`pose_increments`: lit for
        sure or dark for sure as :meth:`decisions` says, and inside the decision band the threshold's
        call on the lit LEDs' summed increments (one deterministic answer where the device may give
        either)."""
        on = increments[:, np.asarray(lit, dtype=bool)]
        lo, thr, hi = self.step_edges()
        total = on.sum(axis=1)
        return (on >= hi).any(axis=1) | ((total > lo) & (total >= thr))

    def visibility(self, x_pitch: float, y_pitch: float, heading_deg: float) -> tuple[np.ndarray, np.ndarray]:
        """Per LDR and LED, whether that LED alone is seen for sure (``sure``: it adds at least the
        band's upper edge) and whether it may be (``maybe``: more than its lower edge), shape (sensors,
        LEDs) each."""
        increments = self.increment(self._pose_table(x_pitch, y_pitch, heading_deg))
        lo, _, hi = self.step_edges()
        return increments >= hi, increments > lo
