"""Random track from a published irregularity spectrum (random-phase harmonic synthesis).

Each component x(s) (alignment, vertical level, cross-level angle, gauge) is the sum of
harmonics on the FFT grid ``Omega_k = 2 pi k / (n ds)`` inside the wavelength band::

    x(s) = sum_k sqrt(2 S(Omega_k) dOmega) cos(Omega_k s + phi_k),   dOmega = 2 pi / (n ds)

with independent uniform phases ``phi_k`` from ``numpy.random.default_rng(seed)``,
evaluated with an inverse real FFT.  Its variance is ``sum_k S(Omega_k) dOmega`` (the
one-sided PSD integrated over the band) and the periodogram equals S on every grid line
of the band.  The four components are independent; the rails are then

    y_l = a + g/2,  y_r = a - g/2,  z_l = v + b phi,  z_r = v - b phi

(b = half rail spacing of the spectrum, so z_l - z_r = 2 b phi).
"""
from __future__ import annotations

import numpy as np

from .psd import COMPONENTS, erri_spectrum
from .track import Track


def synthesize(level: str = "erri-low", length: float = 3000.0, seed: int = 1, ds: float = 0.25,
               wavelength_band: tuple[float, float] = (3.0, 150.0), fade_in: float = 20.0,
               rail_spacing: float = 1.5) -> Track:
    """Random track of ``length`` m with ERRI B176 spectra ``level`` ('erri-low'/'erri-high').

    Only wavelengths in ``wavelength_band`` (m) are generated.  The same ``seed`` gives
    bit-identical tracks.  The deviations are faded in with a (1 - cos)/2 ramp over the
    first ``fade_in`` m so that they join the ideal track before s = 0 without a step.
    """
    spectrum = erri_spectrum(level)
    lam_min, lam_max = wavelength_band
    if not 2 * ds < lam_min < lam_max:
        raise ValueError(f"wavelength_band {wavelength_band} must satisfy 2 ds = {2 * ds:g} m < min < max")
    n = int(round(length / ds)) + 1
    if lam_max > n * ds:
        raise ValueError(f"a synthetic track of {length:g} m is shorter than the longest wavelength of its "
                         f"irregularities, {lam_max:g} m (wavelength_band {wavelength_band}): make the track (the "
                         f"run) longer than that or narrow the band")

    d_omega = 2 * np.pi / (n * ds)
    omega = d_omega * np.arange(n // 2 + 1)
    in_band = (omega >= 2 * np.pi / lam_max) & (omega <= 2 * np.pi / lam_min)
    rng = np.random.default_rng(seed)
    phases = rng.uniform(0.0, 2 * np.pi, size=(len(COMPONENTS), in_band.sum()))

    series = {}
    for component, phase in zip(COMPONENTS, phases):
        amplitude = np.sqrt(2 * spectrum.psd(component, omega[in_band]) * d_omega)
        coefficients = np.zeros(omega.size, dtype=complex)
        coefficients[in_band] = 0.5 * n * amplitude * np.exp(1j * phase)
        series[component] = np.fft.irfft(coefficients, n=n)

    s = np.arange(n) * ds
    ramp = 0.5 * (1 - np.cos(np.pi * np.clip(s / fade_in, 0, 1))) if fade_in > 0 else np.ones(n)
    a, v, g = (ramp * series[c] for c in ("alignment", "vertical", "gauge"))
    dz_half = ramp * spectrum.b * series["cross_level_angle"]
    return Track(ds=ds, y_left=a + g / 2, y_right=a - g / 2, z_left=v + dz_half, z_right=v - dz_half,
                 rail_spacing=rail_spacing,
                 source=f"{level} (ERRI B176), seed {seed}, wavelengths {lam_min:g}-{lam_max:g} m")
