"""The error metrics of the built-in cases (sphwall.builtin), as plain numpy
functions of series and particle arrays, so that each is tested against a
synthetic input (tests/python/test_scores.py).

A metric is a `Score`: its value, the reference it is compared with, and a
status: "pass" or "fail" where the metric has a target (the issue's
acceptance bound, stated with the metric), "info" where it has none, "n/a"
where the run did not reach what the metric needs (too short: value NaN),
and (set by the suite) "failed" where the run blew up.
"""
from __future__ import annotations

import math
from typing import NamedTuple, Sequence

import numpy


class Score(NamedTuple):
    metric: str
    value: float
    reference: float  # NaN: none
    status: str  # pass, fail, info, n/a; failed (the suite: the run blew up before `until`)
    unit: str
    doc: str
    # [s] the simulated time the metric reads the series up to: a run that blew up
    # later still measured it (inf: it reads the whole run or its final state)
    until: float = math.inf


def judged(metric: str, value: float, reference: float, ok: bool | None, unit: str, doc: str,
           until: float = math.inf) -> Score:
    """A Score whose status is pass/fail by `ok` (None: info), "n/a" for a NaN value."""
    if value is None or not math.isfinite(value):
        return Score(metric, math.nan, reference, "n/a", unit, doc, until)
    status = "info" if ok is None else ("pass" if ok else "fail")
    return Score(metric, float(value), float(reference), status, unit, doc, until)


# ----------------------------------------------------------------------------
# hydrostatic


def hydrostatic_errors(y, p, near_wall, rho0: float, g: float, depth: float) -> tuple[float, float]:
    """(RMS over all particles, RMS over those with near_wall) of p - rho0 g (depth - y),
    as fractions of rho0 g depth. NaN for an empty set."""
    y, p = numpy.asarray(y, float), numpy.asarray(p, float)
    err = (p - rho0 * g * (depth - y)) / (rho0 * g * depth)

    def rms(e):
        return float(math.sqrt(numpy.mean(e * e))) if e.size else math.nan

    return rms(err), rms(err[numpy.asarray(near_wall, bool)])


# ----------------------------------------------------------------------------
# standing wave


def linear_wave_period(k: float, depth: float, g: float) -> float:
    """2 pi / omega with omega^2 = g k tanh(k H): small-amplitude gravity waves
    (Lamb 1932, Hydrodynamics, art. 228; the dispersion relation of linear theory)."""
    return 2.0 * math.pi / math.sqrt(g * k * math.tanh(k * depth))


def _crossings(t, s, rising: bool | None = None) -> numpy.ndarray:
    k = numpy.flatnonzero((s[:-1] < 0) != (s[1:] < 0))
    if rising is not None:
        k = k[(s[k] < 0) == rising]
    return t[k] - s[k] * (t[k + 1] - t[k]) / (s[k + 1] - s[k])


def zero_crossings(t, s, rising: bool | None = None) -> numpy.ndarray:
    """The times where s (its mean removed) changes sign (upward only: rising=True,
    downward only: False), linearly interpolated between samples."""
    t, s = numpy.asarray(t, float), numpy.asarray(s, float)
    keep = numpy.isfinite(s)
    return _crossings(t[keep], s[keep] - numpy.mean(s[keep]), rising)


def wave_period(t, s) -> tuple[float, float, int]:
    """(period [s], damping rate delta [1/s], half-periods seen) of an oscillating
    signal s(t), e.g. a surface height.

    Period: least-squares lines through the upward and through the downward
    zero crossings of s less its mean (t_k = t_0 + k T), averaged: a mean level
    that is off moves the upward crossings one way and the downward ones the
    other, more so as a damped signal decays, and the average cancels that to
    first order (one line through all crossings would not). Damping: the
    largest |s - mean| of each half-period between consecutive crossings, taken
    as A_0 exp(-delta t) at its time; delta is the slope of a line through
    log A (needs 3 half-periods; NaN otherwise). NaN period with fewer than 2
    crossings of each direction."""
    t, s = numpy.asarray(t, float), numpy.asarray(s, float)
    keep = numpy.isfinite(s)
    t, s = t[keep], s[keep] - numpy.mean(s[keep])
    tc = _crossings(t, s)
    up, down = _crossings(t, s, True), _crossings(t, s, False)
    if up.size < 2 or down.size < 2:
        return math.nan, math.nan, max(0, tc.size - 1)
    period = 0.5 * (numpy.polyfit(numpy.arange(up.size), up, 1)[0]
                    + numpy.polyfit(numpy.arange(down.size), down, 1)[0])
    peaks_t, peaks_a = [], []
    for a, b in zip(tc[:-1], tc[1:]):
        inside = (t > a) & (t < b)
        if inside.any():
            j = numpy.flatnonzero(inside)[numpy.argmax(numpy.abs(s[inside]))]
            peaks_t.append(t[j])
            peaks_a.append(abs(s[j]))
    delta = math.nan
    if len(peaks_a) >= 3 and min(peaks_a) > 0:
        delta = -float(numpy.polyfit(peaks_t, numpy.log(peaks_a), 1)[0])
    return float(period), delta, int(tc.size - 1)


def mode_amplitude(heights: Sequence, xs: Sequence[float], k1: float, modes: int = 1,
                   mode: int = 1) -> numpy.ndarray:
    """The amplitude of the standing mode cos(mode k1 x) from surface heights at
    xs (rows: time): least squares c(t) + sum_{j=1..modes} a_j(t) cos(j k1 x_i) =
    eta_i(t), which removes the mean level and the other modes fitted (needs
    len(xs) > modes)."""
    heights = numpy.atleast_2d(numpy.asarray(heights, float))
    xs = numpy.asarray(xs, float)
    if xs.size <= modes or not 1 <= mode <= modes:
        raise ValueError(f"modes = {modes}: needs fewer modes than the {xs.size} probes, and mode {mode} among them")
    basis = numpy.column_stack([numpy.ones(xs.size)] + [numpy.cos(j * k1 * xs) for j in range(1, modes + 1)])
    coef, *_ = numpy.linalg.lstsq(basis, heights.T, rcond=None)
    return coef[mode]


# ----------------------------------------------------------------------------
# Lobovsky et al. (2014) dam break


class Band(NamedTuple):
    """A measured pressure series: T = t sqrt(g/H) and p/(rho g H), its median and
    pointwise 2.5 % and 97.5 % percentiles over the repeated tests."""

    T: numpy.ndarray
    median: numpy.ndarray
    low: numpy.ndarray
    high: numpy.ndarray


def first_crossing(T, p, level: float) -> float:
    """The first T at which p reaches `level`, linearly interpolated; NaN if never."""
    T, p = numpy.asarray(T, float), numpy.nan_to_num(numpy.asarray(p, float), nan=0.0)
    k = numpy.flatnonzero(p >= level)
    if k.size == 0:
        return math.nan
    j = int(k[0])
    if j == 0:
        return float(T[0])
    return float(T[j - 1] + (level - p[j - 1]) * (T[j] - T[j - 1]) / (p[j] - p[j - 1]))


def peak_band(band: Band, T_lo: float, T_hi: float) -> tuple[float, float, float, float]:
    """(T of the median's peak, the median's peak, max of the 2.5 % curve, max of
    the 97.5 % curve) over T_lo <= T <= T_hi. The band of the peak is
    [max p_2.5, max p_97.5]: the peak of 95 % of the tests lies between them
    when the tests' series are ordered the same way all through the impact
    (our reading: the source gives the pointwise percentiles only)."""
    w = (band.T >= T_lo) & (band.T <= T_hi)
    j = int(numpy.argmax(band.median[w]))
    return float(band.T[w][j]), float(band.median[w][j]), float(band.low[w].max()), float(band.high[w].max())


def band_fraction(T, p, band: Band, T_lo: float, T_hi: float) -> float:
    """The fraction of the samples of p(T) with T_lo <= T <= T_hi that lie inside
    the measured [2.5 %, 97.5 %] band interpolated at their T (a dry sensor,
    NaN, reads 0). NaN when no sample is in the window."""
    T, p = numpy.asarray(T, float), numpy.nan_to_num(numpy.asarray(p, float), nan=0.0)
    w = (T >= max(T_lo, band.T[0])) & (T <= min(T_hi, band.T[-1]))
    if not w.any():
        return math.nan
    lo = numpy.interp(T[w], band.T, band.low)
    hi = numpy.interp(T[w], band.T, band.high)
    return float(numpy.mean((p[w] >= lo) & (p[w] <= hi)))


def front_rms(T_sim, X_sim, T_ref, X_ref, T_max: float) -> float:
    """RMS of X_sim - X_ref at the reference points with 0 < T_ref <= min(T_max,
    the run's last T), the simulated front interpolated linearly in T."""
    T_sim, X_sim = numpy.asarray(T_sim, float), numpy.asarray(X_sim, float)
    T_ref, X_ref = numpy.asarray(T_ref, float), numpy.asarray(X_ref, float)
    w = (T_ref > 0) & (T_ref <= min(T_max, T_sim[-1]))
    if not w.any():
        return math.nan
    d = numpy.interp(T_ref[w], T_sim, X_sim) - X_ref[w]
    return float(math.sqrt(numpy.mean(d * d)))


# ----------------------------------------------------------------------------
# Poiseuille and Couette flow (Morris, Fox & Zhu 1997)

SERIES_TERMS = 200  # terms of the series: the last one's weight is below 1e-7 of the first at t = 0


def poiseuille_velocity(y, t: float, F: float, nu: float, L: float, terms: int = SERIES_TERMS) -> numpy.ndarray:
    """u(y, t) of body-force-driven flow between plates at y = 0 and y = L, at
    rest at t = 0 (Morris, Fox & Zhu 1997, J. Comput. Phys. 136, Eq. 21):
    u = F/(2 nu) y (L - y) - sum_n 4 F L^2 / (nu pi^3 (2n+1)^3) sin(pi y (2n+1)/L)
    exp(-(2n+1)^2 pi^2 nu t / L^2). (The issue's copy of Eq. 21 writes
    F/(2nu) y (y - L) + sum: the same with the sign of u flipped.) t = inf: steady."""
    y = numpy.asarray(y, float)
    u = F / (2.0 * nu) * y * (L - y)
    if math.isinf(t):
        return u
    for n in range(terms):
        k = 2 * n + 1
        u = u - 4.0 * F * L * L / (nu * math.pi ** 3 * k ** 3) * numpy.sin(math.pi * y * k / L) * math.exp(
            -k * k * math.pi * math.pi * nu * t / (L * L))
    return u


def couette_velocity(y, t: float, u0: float, nu: float, L: float, terms: int = SERIES_TERMS) -> numpy.ndarray:
    """u(y, t) between a plate at rest at y = 0 and one sliding at u0 at y = L, the
    fluid at rest at t = 0 (Morris, Fox & Zhu 1997, Eq. 22):
    u = u0 y / L + sum_n 2 u0 (-1)^n / (n pi) sin(n pi y / L) exp(-nu n^2 pi^2 t / L^2)."""
    y = numpy.asarray(y, float)
    u = u0 * y / L
    if math.isinf(t):
        return u
    for n in range(1, terms + 1):
        u = u + 2.0 * u0 * (-1) ** n / (n * math.pi) * numpy.sin(n * math.pi * y / L) * math.exp(
            -nu * n * n * math.pi * math.pi * t / (L * L))
    return u


def profile_l2(u, reference, scale: float) -> float:
    """sqrt(mean (u - reference)^2) / scale: the L2 error of a velocity profile
    at its points, as a fraction of `scale` (u_max)."""
    u, reference = numpy.asarray(u, float), numpy.asarray(reference, float)
    if u.size == 0 or not numpy.all(numpy.isfinite(u)):
        return math.nan
    return float(math.sqrt(numpy.mean((u - reference) ** 2)) / scale)


def row_at(t, when: float) -> int | None:
    """The index of the first series row at or after time `when` (None if the series ends before it)."""
    t = numpy.asarray(t, float)
    k = numpy.flatnonzero(t >= when - 1e-12 * max(1.0, when))
    return int(k[0]) if k.size else None
