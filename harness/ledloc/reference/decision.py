"""How soon a frame can be decided, soundly, for a board's LDR: the reference's model of fast decisions.

Today the scanner holds every frame for the worst case (``Model.frame_hold_s``, firmware/scanner/
frame_hold.h) and the robot then decides lit/dark from one sample against a conductance threshold. This
module asks how early the robot's own samples, taken while the frame is shown, prove the answer, under
the same physics as :mod:`ledloc.reference.optics` and with the board's sensor noise:

- the LDR's conductance under the multiplexed floor, stepped exactly one display phase at a time
  (``optics.Ldr.step``: first-order lag, tau_rise while the phase's target lies above G, tau_decay
  otherwise), so the period average follows tau_avg near its steady state and tau_decay far above it
  without that being assumed;
- the robot's samples: back to back, each over exactly one refresh period, the mean of ``rounds``
  conversions per LDR (one round converts every LDR once; :class:`Sampling`), taken here as the
  period's mean conductance (G at the phase ends) read through the divider
  with Gaussian noise of ``noise_mv`` per conversion and the ADC's floor quantisation, averaged and
  rounded as the firmware does; the robot turns the count back into conductance (s = 1024 / shade - 1)
  and knows the sample's standard deviation in conductance from its own count (1024 / (R_fixed shade^2)
  per count: the divider's resolution, coarse at high G);
- rules that decide an LDR lit (1) or dark (0) as soon as the evidence allows at a per-test false rate
  (one-sided Gaussian quantile z; a frame's tests are union-bounded), falling back to today's hold and
  threshold where it stays ambiguous.

Soundness is the frame hold's guarantee: an LDR whose light is outside the decision band
[T / b, T b] decides right; inside it either answer is right. In conductance the band's edges are
``lo``/``hi`` of :class:`Limits`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np

from ledloc.reference.optics import ADC_FULL_SCALE_DATASHEET, ADC_MAX, MS_PER_S, Model

__all__ = [
    "CLASSES",
    "PAIR_DARK",
    "RULES",
    "Evidence",
    "Verdict",
    "FrameRun",
    "Limits",
    "Sampling",
    "Sensor",
    "bound_s",
    "class_table",
    "frame_light",
    "judge",
    "predict_interval",
    "run_frames",
    "settle",
    "steady_conductance",
    "truth",
    "z_of",
]

US_PER_S = 1e6


def z_of(p: float) -> float:
    """The one-sided standard normal quantile: P(N(0, 1) > z) = p."""
    if not 0 < p < 0.5:
        raise ValueError(f"a false-decision probability must be in (0, 0.5), got {p}")
    return NormalDist().inv_cdf(1.0 - p)


@dataclass(frozen=True)
class Sampling:
    """The robot's sampling while a frame is shown: back-to-back samples, each spanning exactly one
    refresh period of the floor, of ``rounds`` round-robin conversions per LDR (one round converts every
    LDR once; as many rounds as fit in the period, at least one).

    Today robot/ldr.c takes ceil(period / round) rounds (rev-a: 3 in 2.5 ms) once per frame; a window of
    exactly one period is what makes the samples of a moving LDR monotone (below), so the fast rules need
    the robot to pace its rounds over one refresh period."""

    conversion_us: int
    ldr_count: int
    refresh_hz: float
    noise_mv: float

    @property
    def rounds(self) -> int:
        round_us = self.ldr_count * self.conversion_us
        return max(1, int(US_PER_S // self.refresh_hz) // round_us)

    @property
    def period_s(self) -> float:
        return 1.0 / self.refresh_hz


@dataclass(frozen=True)
class Limits:
    """The device's decision in conductance (S): the dark reference, the band's edges and the threshold."""

    off: float
    lo: float
    thr: float
    hi: float

    @classmethod
    def of(cls, model: Model) -> Limits:
        off = float(model.ldr.conductance(model.ambient_lux))
        lo, thr, hi = model.step_edges()
        return cls(off, off + lo, off + thr, off + hi)


class Sensor:
    """One board's LDRs as the robot sees them: the exact multiplexed lag and the noisy samples."""

    def __init__(self, model: Model, sampling: Sampling, refresh_hz: float):
        if model.divider.kind not in ("ldr-to-gnd", "ldr-to-avcc"):
            raise ValueError(f"unknown divider {model.divider.kind!r}")
        self.model, self.sampling = model, sampling
        self.phases = model.phases
        self.phase_s = 1.0 / (refresh_hz * model.phases)
        # A sample spans one refresh period: its conversions are taken as G at the phase ends (the mean
        # over a whole period: the multiplex ripple cancels, and the window means of successive periods
        # move monotonically towards their steady value, as G at any one phase of the period does).
        self.window = model.phases
        self.sample_s = self.window * self.phase_s
        self.limits = Limits.of(model)
        self.r_fixed = model.divider.r_fixed_ohm
        # Per conversion, in counts: the noise (AVCC = AREF on every board here) and the floor's 1/12.
        self.count_sigma = math.hypot(sampling.noise_mv * ADC_FULL_SCALE_DATASHEET / model.vref_mv,
                                      math.sqrt(1.0 / 12.0))
        self.mean_sigma = self.count_sigma / math.sqrt(sampling.rounds)
        ldr = model.ldr
        self.tau_lo, self.tau_hi = sorted((ldr.tau_rise_s, ldr.tau_decay_s))

    # ---------------------------------------------------------------- the lag

    def advance(self, g: np.ndarray, targets: np.ndarray, phase0: int,
                count: int) -> tuple[np.ndarray, np.ndarray]:
        """Step G through ``count`` display phases from phase index ``phase0``; ``targets`` (phases, then g's
        shape) is the steady conductance of each phase's light. Returns (G at the end, the mean of G at
        the phase ends: one sample's conversions)."""
        total = np.zeros_like(g)
        for i in range(count):
            g = self.model.ldr.step(g, targets[(phase0 + i) % self.phases], self.phase_s)
            total += g
        return g, total / count

    # ---------------------------------------------------------------- what the robot reads

    def shade(self, g: np.ndarray) -> np.ndarray:
        """The level's distance (counts, continuous) from the no-light rail: 1024 / (1 + R_fixed G)."""
        return ADC_FULL_SCALE_DATASHEET / (1.0 + self.r_fixed * np.asarray(g, dtype=float))

    def conductance_of_shade(self, shade: np.ndarray) -> np.ndarray:
        shade = np.clip(shade, 0.5, ADC_MAX)
        return (ADC_FULL_SCALE_DATASHEET / shade - 1.0) / self.r_fixed

    def sigma_of_shade(self, shade: np.ndarray) -> np.ndarray:
        """One sample's standard deviation in conductance at this shade: dG / dshade times the noise."""
        shade = np.clip(shade, 0.5, ADC_MAX)
        return self.mean_sigma * ADC_FULL_SCALE_DATASHEET / (self.r_fixed * shade**2)

    def read(self, g_mean: np.ndarray, rng: np.random.Generator | None) -> tuple[np.ndarray, np.ndarray]:
        """One sample of LDRs whose mean conductance over the window is ``g_mean``: (G as the robot
        computes it, its standard deviation). rng None: the noise-free reading (no noise, no rounding)."""
        shade = self.shade(g_mean)
        if rng is not None:
            # The level the ADC converts (ldr-to-avcc reads 1024 - shade), floored, clipped, averaged
            # over the rounds and rounded as robot/ldr.c does; back to a shade.
            flip = self.model.divider.kind == "ldr-to-avcc"
            level = ADC_FULL_SCALE_DATASHEET - shade if flip else shade
            noise = rng.normal(0.0, self.sampling.noise_mv * ADC_FULL_SCALE_DATASHEET / self.model.vref_mv,
                               (self.sampling.rounds, *np.shape(level)))
            conv = np.clip(np.floor(level + noise), 0, ADC_MAX)
            level = np.floor(conv.mean(axis=0) + 0.5)
            shade = ADC_FULL_SCALE_DATASHEET - level if flip else level
        return self.conductance_of_shade(shade), self.sigma_of_shade(shade)

    def targets(self, on_lux: np.ndarray) -> np.ndarray:
        """Steady conductance of each phase's light: ``on_lux`` (phases, ...) lx from the LEDs lit then."""
        return self.model.ldr.conductance(self.model.ambient_lux + np.asarray(on_lux, dtype=float))

    def hold_samples(self) -> int:
        """Today: the frame hold, then one sample."""
        return math.ceil(self.model.frame_hold_s() / self.sample_s - 1e-9) + 1


def steady_conductance(sensor: Sensor, targets: np.ndarray) -> np.ndarray:
    """The period-averaged fixed point under per-phase targets (phases, ...): the G where the phases'
    pulls cancel, sum_p (g_p - G) / tau_p(G) = 0 (tau_p rise if g_p > G); the pull falls with G, so
    bisection between the smallest and the largest target finds it."""
    ldr = sensor.model.ldr
    lo, hi = targets.min(axis=0), targets.max(axis=0)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        tau = np.where(targets > mid, ldr.tau_rise_s, ldr.tau_decay_s)
        up = ((targets - mid) / tau).sum(axis=0) > 0
        lo, hi = np.where(up, mid, lo), np.where(up, hi, mid)
    return 0.5 * (lo + hi)


def settle(sensor: Sensor, targets: np.ndarray, g0: np.ndarray | None = None) -> np.ndarray:
    """G after the light ``targets`` has been shown for 20 slow time constants (the periodic state, at
    a phase boundary), from ``g0`` (default: the fixed point)."""
    g = steady_conductance(sensor, targets) if g0 is None else g0
    periods = math.ceil(20 * sensor.tau_hi / (sensor.phase_s * sensor.phases))
    return sensor.advance(g, targets, 0, periods * sensor.phases)[0]


# -------------------------------------------------------------------------------- the rules


@dataclass
class Evidence:
    """What the robot knows of each LDR in the present frame (arrays of one shape): the frame's first
    and latest samples and their sigmas; ``n`` samples so far; the previous frame's first and last
    samples and bit (for the frame/complement rule)."""

    n: np.ndarray
    first: np.ndarray
    first_s: np.ndarray
    last: np.ndarray
    last_s: np.ndarray
    a_first: np.ndarray
    a_first_s: np.ndarray
    a_last: np.ndarray
    a_last_s: np.ndarray
    a_bit: np.ndarray
    complement: np.ndarray  # this frame is the second of a frame/complement pair


Rule = Callable[[Sensor, Evidence, float], np.ndarray]
# A rule's answer: -1 undecided, 0 dark, 1 lit, PAIR_DARK dark because the frame/complement rule found
# this frame the dimmer of the pair (reported as dark; FrameRun.pair_dark keeps which).
PAIR_DARK = 2


def _undecided(shape: tuple[int, ...]) -> np.ndarray:
    return np.full(shape, -1, dtype=int)


def _choose(lit: np.ndarray, dark: np.ndarray, lean_lit: np.ndarray) -> np.ndarray:
    out = _undecided(lit.shape)
    out[dark] = 0
    out[lit] = 1
    both = lit & dark  # inside the band: either is right, the threshold's side
    out[both] = np.where(lean_lit[both], 1, 0)
    return out


def rule_hold(sensor: Sensor, ev: Evidence, z: float) -> np.ndarray:
    """(a) Today: nothing before the hold (the fallback decides)."""
    return _undecided(ev.last.shape)


def rule_monotone(sensor: Sensor, ev: Evidence, z: float) -> np.ndarray:
    """(b) Tau-free, sound for any first-order lag: G moves monotonically towards its target, so falling
    and below the band's upper edge means the target is below it (dark is right); rising and above the
    lower edge means the target is above that (lit is right)."""
    lim = sensor.limits
    d, sd = ev.last - ev.first, np.hypot(ev.last_s, ev.first_s)
    valid = ev.n >= 2
    falling, rising = valid & (-d > z * sd), valid & (d > z * sd)
    dark = falling & (ev.last + z * ev.last_s < lim.hi)
    lit = rising & (ev.last - z * ev.last_s > lim.lo)
    return _choose(lit, dark, ev.last >= lim.thr)


def predict_interval(sensor: Sensor, ev: Evidence, z: float) -> tuple[np.ndarray, np.ndarray]:
    """Where the target can be, from the first and latest samples: the distance to the target shrinks by
    rho = exp(-dt / tau) with tau anywhere in [tau_lo, tau_hi] (the period-averaged pull is a mix of the
    two), so the target lies between P(rho) = G_n + (G_n - G_1) rho / (1 - rho) at both ends, widened by
    z sigma of P."""
    dt = np.maximum(ev.n - 1, 1) * sensor.sample_s
    d = ev.last - ev.first
    ends_lo, ends_hi = [], []
    for tau in (sensor.tau_lo, sensor.tau_hi):
        rho = np.exp(-dt / tau)
        r = rho / (1.0 - rho)
        p = ev.last + d * r
        s = np.hypot(ev.last_s * (1.0 + r), ev.first_s * r)
        ends_lo.append(p - z * s)
        ends_hi.append(p + z * s)
    return np.minimum(*ends_lo), np.maximum(*ends_hi)


def rule_predict(sensor: Sensor, ev: Evidence, z: float) -> np.ndarray:
    """(c) Two-sample prediction of the steady state with the board's tau range."""
    lim = sensor.limits
    low, high = predict_interval(sensor, ev, z)
    valid = ev.n >= 2
    return _choose(valid & (low > lim.lo), valid & (high < lim.hi), 0.5 * (low + high) >= lim.thr)


def rule_differential(sensor: Sensor, ev: Evidence, z: float) -> np.ndarray:
    """(d) The absolute rules (c) and (b), and in the complement frame of a pair, for an LDR that the
    first frame decided lit: dark (this frame is the dimmer of the two) as soon as G is proven to have
    risen through the first frame (its target lies above G at the switch) and to fall in this one (its
    target lies below G at the switch). Tau-free, sound for any first-order lag, like (b).

    A lit first frame with a provably weaker second one reads as the trit 1, as the Gray decode's
    calibrated rule (search.c gray_feed) already treats an LDR lit in both frames but clearly brighter
    in one; :class:`Verdict` counts those apart."""
    out = rule_predict(sensor, ev, z)
    out = np.where(out < 0, rule_monotone(sensor, ev, z), out)
    a_rose = ev.a_last - ev.a_first > z * np.hypot(ev.a_last_s, ev.a_first_s)
    b_falls = ev.first - ev.last > z * np.hypot(ev.last_s, ev.first_s)
    dimmer = ev.complement & (ev.a_bit == 1) & (ev.n >= 2) & a_rose & b_falls
    return np.where((out < 0) & dimmer, PAIR_DARK, out)


RULES: dict[str, Rule] = {
    "hold": rule_hold,
    "monotone": rule_monotone,
    "predict": rule_predict,
    "differential": rule_differential,
}


# -------------------------------------------------------------------------------- running frames


@dataclass
class FrameRun:
    """The outcome of a frame sequence: per frame and LDR the bit (1 lit, 0 dark) and how it was decided
    (``fallback``: by today's hold and threshold); per frame and batch item the frame time (s, from the
    switch to the decision of its last LDR)."""

    bits: np.ndarray
    fallback: np.ndarray
    frame_s: np.ndarray
    pair_dark: np.ndarray


def run_frames(sensor: Sensor, rule: Rule, targets: np.ndarray, g0: np.ndarray, p_false: float,
               rng: np.random.Generator | None = None, exchange_s: float = 0.0,
               pairs: bool = True) -> FrameRun:
    """Show frames back to back, each until the rule (or the fallback) has decided every LDR of its
    batch item, then kept lit for ``exchange_s`` (the radio exchange; whole samples) before the next.

    ``targets`` (frames, phases, batch..., ldrs): each phase's steady conductance; ``g0`` (batch..., ldrs):
    the conductance at the start. ``p_false``: the allowed false-decision probability per LDR-frame;
    each sample's test gets p_false / (2 x the tests a frame can take) (level and slope, union bound).
    ``pairs``: frames 2i, 2i + 1 are a frame and its complement (the Gray search, the check frames)."""
    frames = targets.shape[0]
    shape = g0.shape
    batch = shape[:-1]
    if not batch:
        raise ValueError("g0 must have a batch dimension before the LDRs' (shape (..., ldrs))")
    hold_n = sensor.hold_samples()
    z = z_of(p_false / (2.0 * hold_n))
    exchange_n = math.ceil(exchange_s / sensor.sample_s - 1e-9)
    bits = np.zeros((frames, *shape), dtype=int)
    fallback = np.zeros((frames, *shape), dtype=bool)
    pair_dark = np.zeros((frames, *shape), dtype=bool)
    frame_s = np.zeros((frames, *batch))
    frame = np.zeros(batch, dtype=int)
    wait = np.zeros(batch, dtype=int)  # samples of the radio exchange still to go
    nan = np.full(shape, np.nan)
    ev = Evidence(np.zeros(shape, dtype=int), *(nan.copy() for _ in range(8)),
                  np.full(shape, -1, dtype=int), np.zeros(shape, dtype=bool))
    dec = _undecided(shape)
    g, phase = g0.astype(float), 0
    index = tuple(np.indices(batch))
    while (frame < frames).any():
        f = np.minimum(frame, frames - 1)
        # each batch item's own frame: (phases, *batch, ldrs)
        here = np.moveaxis(targets[(f, slice(None), *index)], len(batch), 0)
        g, mean = sensor.advance(g, here, phase, sensor.window)
        phase = (phase + sensor.window) % sensor.phases
        showing = (frame < frames) & (wait == 0)
        wait = np.where((frame < frames) & (wait > 0), wait - 1, wait)
        value, sigma = sensor.read(mean, rng)
        s = np.broadcast_to(showing[..., None], shape)
        first = s & (ev.n == 0)
        ev.first, ev.first_s = np.where(first, value, ev.first), np.where(first, sigma, ev.first_s)
        ev.last, ev.last_s = np.where(s, value, ev.last), np.where(s, sigma, ev.last_s)
        ev.n = np.where(s, ev.n + 1, ev.n)
        ev.complement = s & pairs & (f[..., None] % 2 == 1)
        new = rule(sensor, ev, z)
        dec = np.where(s & (dec < 0) & (new >= 0), new, dec)
        late = s & (dec < 0) & (ev.n >= hold_n)
        dec = np.where(late, (ev.last >= sensor.limits.thr).astype(int), dec)
        done = showing & (dec >= 0).all(axis=-1)
        if not done.any():
            continue
        item = tuple(i[done] for i in index)
        where = (f[done], *item)
        bit = np.where(dec == PAIR_DARK, 0, dec)
        bits[where], pair_dark[where] = bit[done], (dec == PAIR_DARK)[done]
        fallback[where] = late[done]
        frame_s[where] = ev.n[done].max(axis=-1) * sensor.sample_s
        keep = np.broadcast_to(done[..., None], shape)
        ev.a_first = np.where(keep, ev.first, ev.a_first)
        ev.a_first_s = np.where(keep, ev.first_s, ev.a_first_s)
        ev.a_last, ev.a_last_s = np.where(keep, ev.last, ev.a_last), np.where(keep, ev.last_s, ev.a_last_s)
        ev.a_bit = np.where(keep, bit, ev.a_bit)
        ev.n = np.where(keep, 0, ev.n)
        dec = np.where(keep, -1, dec)
        wait = np.where(done, exchange_n, wait)
        frame = np.where(done, frame + 1, frame)
    return FrameRun(bits, fallback, frame_s, pair_dark)


# -------------------------------------------------------------------------------- per transition class

CLASSES = {
    "from": ("dark", "saturated", "near-threshold"),
    "to": ("dark", "lit", "in-band"),
}


def _class_lux(model: Model) -> dict[str, float]:
    """One LED's on-lux (in its own phase) for each light level of the classes: the worst cases of the
    guarantee (the band's edges), the threshold, and an LED right under the LDR."""
    t, b = model.threshold_on_lux, model.decision_band
    return {"dark": t / b, "lit": t * b, "in-band": t, "near-threshold": t,
            "saturated": float(model.optics.lux_at(0.0)), "off": 0.0}


def _one_led(sensor: Sensor, on_lux: float) -> np.ndarray:
    """Targets (phases, 1, 1) of one LED in phase 0 giving ``on_lux`` while on."""
    lux = np.zeros((sensor.phases, 1, 1))
    lux[0] = on_lux
    return sensor.targets(lux)


def class_table(sensor: Sensor, p_false: float, exchange_s: float = 0.0) -> dict[str, dict[str, float]]:
    """Per rule and transition class ("from->to"), the decision time (ms) of the frame after the change,
    noise-free samples with the rule's z-sigma margins (its median decision time at that false rate);
    plus "bound": the information bound (:func:`bound_s`). The previous frame lights the "from" level
    (dark: nothing) and has been shown long enough to settle; for the differential rule it is the first
    frame of a pair, so the pair rule may apply."""
    lux = _class_lux(sensor.model)
    out: dict[str, dict[str, float]] = {}
    z_bound = z_of(p_false)
    for src in CLASSES["from"]:
        before = _one_led(sensor, 0.0 if src == "dark" else lux[src])
        g0 = settle(sensor, before)
        for dst in CLASSES["to"]:
            after = _one_led(sensor, lux[dst])
            row = {}
            for name, rule in RULES.items():
                run = run_frames(sensor, rule, np.stack([before, after]), g0, p_false, None, exchange_s)
                row[name] = float(run.frame_s[1, 0]) * MS_PER_S
            row["bound"] = bound_s(sensor, g0, after, dst, z_bound) * MS_PER_S
            out[f"{src}->{dst}"] = row
    return out


def bound_s(sensor: Sensor, g0: np.ndarray, after: np.ndarray, dst: str, z: float) -> float:
    """The earliest time any rule could decide, knowing the LDR's state and tau exactly: the first sample
    at which the samples seen (noise-free, the true light ``after``) are z sigma away, in the
    accumulated signal-to-noise sum_i ((x_i - y_i) / sigma_i)^2, from those of the nearest light that
    needs the other answer (the band edge across: lit needs the lower edge ruled out, dark the upper);
    in band, the nearer of the two answers. A lower bound: a real rule knows neither."""
    lux = _class_lux(sensor.model)
    rivals = {"dark": ("lit",), "lit": ("dark",), "in-band": ("dark", "lit")}[dst]
    best = math.inf
    for rival in rivals:
        alt = _one_led(sensor, lux[rival])
        g, h, total = g0.copy(), g0.copy(), 0.0
        for n in range(1, 8 * sensor.hold_samples()):
            g, x = sensor.advance(g, after, (n - 1) * sensor.window, sensor.window)
            h, y = sensor.advance(h, alt, (n - 1) * sensor.window, sensor.window)
            total += float(np.sum(((x - y) / sensor.read(x, None)[1]) ** 2))
            if math.sqrt(total) >= z:
                best = min(best, n * sensor.sample_s)
                break
    return best


# -------------------------------------------------------------------------------- frames over poses


def frame_light(sensor: Sensor, tables: np.ndarray, masks: np.ndarray, led_phase: np.ndarray) -> np.ndarray:
    """Each phase's steady conductance per frame, pose and LDR (frames, phases, poses, ldrs), from the
    illuminance each LED alone gives each LDR (``tables``: poses, ldrs, LEDs), the frames' lit LEDs
    (``masks``: frames, LEDs, bool) and the decoder phase each LED is lit in (``led_phase``: LEDs)."""
    phase_of = np.arange(sensor.phases)[:, None] == np.asarray(led_phase)[None, :]  # (phases, LEDs)
    lit = np.asarray(masks, dtype=float)[:, None, :] * phase_of[None, :, :]  # (frames, phases, LEDs)
    return sensor.targets(np.einsum("fpl,nsl->fpns", lit, tables))


def truth(sensor: Sensor, tables: np.ndarray, masks: np.ndarray) -> np.ndarray:
    """What each LDR must report per frame (frames, poses, ldrs): 1 lit, 0 dark, -1 either, as
    ``Model.decisions`` defines it (one LED alone at least the band's upper edge; all lit LEDs' summed
    increments at most its lower edge)."""
    model = sensor.model
    inc = model.increment(tables)  # (poses, ldrs, LEDs)
    lo, _, hi = model.step_edges()
    on = inc[None] * np.asarray(masks, dtype=bool)[:, None, None, :]
    return np.where((on >= hi).any(axis=-1), 1, np.where(on.sum(axis=-1) <= lo, 0, -1))


@dataclass(frozen=True)
class Verdict:
    """A run judged against the truth: false decisions (a sure-lit LDR reported dark or a sure-dark one
    lit), and the frame/complement rule's darks on an LDR lit for sure in both frames of the pair but
    provably dimmer in the second ("collapsed": the Gray decode's calibrated convention turns such a
    mixed bit into a single one; counted apart, not as false). A pair dark on a sure-lit LDR that is
    not dimmer than the first frame is false."""

    false: np.ndarray
    collapsed: np.ndarray


def judge(sensor: Sensor, run: FrameRun, must: np.ndarray, targets: np.ndarray) -> Verdict:
    steady = steady_conductance(sensor, np.moveaxis(targets, 1, 0))  # (frames, poses, ldrs)
    dimmer = np.zeros_like(run.pair_dark)
    dimmer[1:] = steady[1:] < steady[:-1]
    wrong = ((run.bits == 1) & (must == 0)) | ((run.bits == 0) & (must == 1))
    collapsed = run.pair_dark & (must == 1) & dimmer
    return Verdict(wrong & ~collapsed, collapsed)
