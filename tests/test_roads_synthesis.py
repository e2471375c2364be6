"""ISO 8608 synthesis by the chirp-z transform: the same sum as the harmonics added one by
one, and the same bits whatever the FFT's thread count."""

import numpy as np
import scipy.fft

from roadsim.roads import iso8608


def _direct(x, n, amp, phase):
    """sum_k amp_k cos(2 pi n_k x + phase_k), harmonic by harmonic (the definition)."""
    z = np.zeros_like(x)
    for nk, ak, pk in zip(n, amp, phase):
        z += ak * np.cos(2 * np.pi * nk * x + pk)
    return z


def test_czt_synthesis_equals_the_direct_harmonic_sum():
    gd, spacing, harmonics, n_min, n_max, width = iso8608.class_psd("D"), 0.05, 300, 0.01, 10.0, 2.1
    x, left, right = iso8608.synthesize(60.0, spacing, gd, seed=5, track_width=width, harmonics=harmonics)
    # the same draws as synthesize: left phases, then the right track's independent phases
    rng = np.random.default_rng(5)
    edges = np.linspace(n_min, n_max, harmonics + 1)
    n = 0.5 * (edges[1:] + edges[:-1])
    amp = np.sqrt(2 * iso8608.psd(n, gd) * (edges[1] - edges[0]))
    phase_l, phase_i = rng.uniform(0, 2 * np.pi, harmonics), rng.uniform(0, 2 * np.pi, harmonics)
    g = iso8608.coherence(n, width)
    assert np.allclose(x, np.arange(x.size) * spacing, rtol=0, atol=1e-12)
    assert np.max(np.abs(left - _direct(x, n, amp, phase_l))) < 1e-10
    right_direct = _direct(x, n, amp * g, phase_l) + _direct(x, n, amp * np.sqrt(1 - g**2), phase_i)
    assert np.max(np.abs(right - right_direct)) < 1e-10
    assert np.std(left) > 1e-3  # a road, not a zero the comparison would pass on


def test_synthesis_is_the_same_bits_on_more_fft_threads():
    one = iso8608.synthesize(300.0, 0.05, iso8608.class_psd("C"), seed=2, track_width=2.1, harmonics=800)
    with scipy.fft.set_workers(2):
        two = iso8608.synthesize(300.0, 0.05, iso8608.class_psd("C"), seed=2, track_width=2.1, harmonics=800)
    for a, b in zip(one, two):
        assert a.tobytes() == b.tobytes()
