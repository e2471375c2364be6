"""The replication's identification and iteration on linear toy plants whose answers are
known: H1 recovers a 4x4 FIR system, the multiple coherence is 1 without noise and the
signal's share with it, the regularized inverse inverts, and the iteration converges at
the rate its gain predicts."""

import numpy as np
import pytest

from roadsim.controllers import frf, replication
from roadsim.metrics.replication import Target

RATE = 200.0
BAND = (2.0, 40.0)


def _system(seed=0):
    """A 4x4 FIR plant, taps (3 lags, outputs, inputs): a well-conditioned static coupling
    and small delayed couplings, so that its inverse decays within a few taps."""
    rng = np.random.default_rng(seed)
    m0 = np.eye(4) + 0.3 * rng.standard_normal((4, 4))
    return np.stack([m0, 0.2 * rng.standard_normal((4, 4)), 0.1 * rng.standard_normal((4, 4))])


def _plant(taps, gain=1.0):
    def run(x):
        y = np.zeros((x.shape[0], taps.shape[1]))
        for lag, m in enumerate(taps):
            y[lag:] += x[:x.shape[0] - lag] @ m.T
        return gain * y
    return run


def _exact(taps, nperseg):
    """The plant's exact H on the Welch grid as cross-spectra (S_xx = I, S_yx = H)."""
    h = np.fft.rfft(taps, nperseg, axis=0)  # (f, outputs, inputs)
    f = np.fft.rfftfreq(nperseg, 1 / RATE)
    eye = np.broadcast_to(np.eye(4), h.shape).astype(complex)
    return frf.Spectra(f, eye, h, np.einsum("fij,fij->fi", h, h.conj()).real, 1)


def test_h1_recovers_a_mimo_fir_system_with_unit_coherence():
    taps = _system()
    x = np.random.default_rng(1).standard_normal((60_000, 4))
    model = frf.FRF.from_spectra(frf.spectra(x, _plant(taps)(x), RATE, 256))
    exact = np.fft.rfft(taps, 256, axis=0)
    # Hann-window leakage of a 3-tap system over 256 samples: a few 1e-3 of |H|
    assert np.max(np.abs(model.h - exact)) < 0.01 * np.max(np.abs(exact))
    assert np.min(model.coherence[1:]) > 0.999  # above DC, which each segment's mean removal empties


def test_coherence_is_the_signal_share_under_output_noise():
    """White noise of the response's own variance on output 0: gamma^2 = S_yy / (S_yy +
    S_nn), about 1/2 where the response's spectrum sits at its mean level."""
    taps = _system()
    rng = np.random.default_rng(2)
    x = rng.standard_normal((200_000, 4))
    y = _plant(taps)(x)
    noise_var = np.var(y[:, 0])
    y[:, 0] += np.sqrt(noise_var) * rng.standard_normal(y.shape[0])
    s = frf.spectra(x, y, RATE, 256)
    model = frf.FRF.from_spectra(s)
    clean = np.abs(np.fft.rfft(taps, 256, axis=0)[:, 0, :]) ** 2 @ np.ones(4)  # S_yy of the response / S_xx
    predicted = clean / (clean + noise_var)
    inner = slice(5, -5)
    assert np.max(np.abs(model.coherence[inner, 0] - predicted[inner])) < 0.05
    assert np.min(model.coherence[1:, 1:]) > 0.999
    exact = np.fft.rfft(taps, 256, axis=0)
    assert np.max(np.abs(model.h[:, 0] - exact[:, 0])) < 0.1 * np.max(np.abs(exact))  # H1: unbiased by output noise


def test_regularized_inverse():
    rng = np.random.default_rng(3)
    h = rng.standard_normal((5, 4, 4)) + 1j * rng.standard_normal((5, 4, 4))
    assert np.allclose(frf.regularized_inverse(h, "tsvd", 1e-6) @ h, np.eye(4), atol=1e-9)
    assert np.allclose(frf.regularized_inverse(h, "tikhonov", 1e-6) @ h, np.eye(4), atol=1e-6)
    # a singular value below the threshold is dropped: the inverse of diag(1, 1, 1, 1e-3)
    d = np.diag([1.0, 1.0, 1.0, 1e-3]).astype(complex)[None]
    assert np.allclose(frf.regularized_inverse(d, "tsvd", 0.01)[0], np.diag([1.0, 1.0, 1.0, 0.0]))
    # Tikhonov: s / (s^2 + lambda^2) with lambda = threshold s_max
    assert frf.regularized_inverse(d, "tikhonov", 0.01)[0, 3, 3] == pytest.approx(1e-3 / (1e-6 + 1e-4))
    with pytest.raises(ValueError, match="method = 'pinv'"):
        frf.regularized_inverse(d, "pinv", 0.01)


def _toy_replication(gain_error, start_at_zero, beta=0.8, iterations=6):
    taps = _system()
    nperseg = 512
    target = _plant(taps)(replication.excitation(8000, RATE, (4.0, 30.0), 4, seed=4))
    names = [f"y{i}" for i in range(4)]
    evaluate = Target(target, names, RATE, BAND, skip_s=3.0).metrics
    return replication.replicate(_plant(taps, gain_error), target, _exact(taps, nperseg), RATE,
                                 replication.InverseDesign(band_hz=BAND, gain=(beta,), threshold=1e-3), evaluate,
                                 iterations=iterations, start=np.zeros((8000, 4)) if start_at_zero else None)


def test_iteration_with_an_exact_model_shrinks_the_error_by_one_minus_beta():
    """From a zero drive with H exact: e_k = (1 - beta)^k e_0, here 0.2 per iteration."""
    result = _toy_replication(1.0, start_at_zero=True, iterations=4)
    errors = np.array([[h["rms_error_pct"][c] for c in h["rms_error_pct"]] for h in result.history])
    assert errors[0] == pytest.approx(100.0, rel=1e-6)
    ratios = errors[1:] / errors[:-1]
    assert np.allclose(ratios[:3], 0.2, rtol=0.02), ratios


def test_iteration_converges_in_the_steps_its_gain_predicts():
    """A plant 0.7 times the model: x_0 = H^-1 y leaves e_0 = 0.3 y, each correction
    multiplies it by 1 - 0.8 * 0.7 = 0.44, so 5 % is reached at k = ceil(log(5/30) /
    log(0.44)) = 3, where the damage ratio (1 - 0.3 * 0.44^3)^5 = 0.88 is within 0.8-1.25."""
    result = _toy_replication(0.7, start_at_zero=False)
    errors = np.array([max(h["rms_error_pct"].values()) for h in result.history])
    predicted = 30.0 * 0.44 ** np.arange(errors.size)
    assert np.allclose(errors, predicted, rtol=0.03), errors
    assert result.converged_iteration == int(np.ceil(np.log(5 / 30) / np.log(0.44))) == 3
    assert result.stop == "converged"
    assert min(result.history[-1]["damage_ratio"].values()) == pytest.approx((1 - 0.3 * 0.44**3) ** 5, rel=0.02)


def test_frequency_dependent_gain_and_bad_designs():
    design = replication.InverseDesign(gain=(0.8, 0.4), gain_frequencies_hz=(5.0, 25.0))
    assert design.beta(np.array([1.0, 15.0, 40.0])) == pytest.approx([0.8, 0.6, 0.4])
    with pytest.raises(ValueError, match="gain_frequencies_hz"):
        replication.InverseDesign(gain=(0.8, 0.4))
    with pytest.raises(ValueError, match="gain = "):
        replication.InverseDesign(gain=(1.6,))  # above MAX_GAIN
    with pytest.raises(ValueError, match="gain = "):
        replication.InverseDesign(gain=(-0.1,))


def _orthonormal(rows, cols, rng):
    """A (rows, cols) complex matrix with orthonormal columns."""
    q, _ = np.linalg.qr(rng.standard_normal((rows, cols)) + 1j * rng.standard_normal((rows, cols)))
    return q


@pytest.mark.parametrize("outputs", [7, 3])
def test_the_inverse_of_a_rectangular_h_is_the_least_squares_one(outputs):
    """More responses than posts: the drive minimizing the squared response error (lstsq);
    fewer: the least-norm drive reproducing them (lstsq's answer too), per frequency."""
    rng = np.random.default_rng(5)
    h = rng.standard_normal((6, outputs, 4)) + 1j * rng.standard_normal((6, outputs, 4))
    y = rng.standard_normal((6, outputs)) + 1j * rng.standard_normal((6, outputs))
    inverse = frf.regularized_inverse(h, "tsvd", 1e-9)
    assert inverse.shape == (6, 4, outputs)
    for k in range(6):
        np.testing.assert_allclose(inverse[k] @ y[k], np.linalg.lstsq(h[k], y[k], rcond=None)[0], atol=1e-10)
        np.testing.assert_allclose(inverse[k], np.linalg.pinv(h[k]), atol=1e-10)
    assert frf.singular_values_kept(h, 1e-9).tolist() == [min(outputs, 4)] * 6


def test_svd_truncation_drops_exactly_the_singular_values_below_the_threshold():
    """H = U diag(1, 0.5, 2e-3, 5e-4) V^H (7 responses, 4 posts): at a threshold of 1e-3
    the inverse is V diag(1, 2, 500, 0) U^H, below 5e-4 all four are kept."""
    rng = np.random.default_rng(6)
    u, v = _orthonormal(7, 4, rng), _orthonormal(4, 4, rng)
    s = np.array([1.0, 0.5, 2e-3, 5e-4])
    h = (u * s) @ v.conj().T
    expected = (v * np.array([1.0, 2.0, 500.0, 0.0])) @ u.conj().T
    np.testing.assert_allclose(frf.regularized_inverse(h[None], "tsvd", 1e-3)[0], expected, atol=1e-9)
    assert frf.singular_values_kept(h[None], 1e-3).tolist() == [3]
    assert frf.singular_values_kept(h[None], 4.9e-4).tolist() == [4]
    design = replication.InverseDesign(band_hz=(1.0, 2.0), method="tsvd", threshold=1e-3)
    model = frf.FRF(np.array([0.0, 1.0, 2.0]), np.stack([h] * 3), np.ones((3, 7)))
    assert design.summary(model) == {"lines": 2, "excluded_lines": 0, "singular_values": 4,
                                     "singular_values_kept": {"min": 3, "median": 3.0, "max": 3}}


def test_coherence_exclusion_leaves_the_drive_unchanged_at_the_excluded_lines():
    """Lines 20-40 with one response's coherence below coherence_min: the correction's
    filter is 0 there (its Hann taper spreads each line over its two neighbours, so
    exactly 0 where both are excluded too), the first drive's is not, and one correction
    of the toy plant leaves the drive's spectrum there as it was."""
    taps = _system()
    nperseg = 512
    spectra = _exact(taps, nperseg)
    model = frf.FRF.from_spectra(spectra)
    low = np.zeros(model.f.size, bool)
    low[20:41] = True
    coherence = np.where(low[:, None] & (np.arange(4) == 2), 0.5, 1.0)
    model = frf.FRF(model.f, model.h, coherence)
    design = replication.InverseDesign(band_hz=BAND, threshold=1e-3, coherence_min=0.6)
    initial, update = design.filters(model)
    response = np.abs(np.fft.rfft(update, axis=0))  # (f, posts, responses)
    inner = np.flatnonzero(low)[1:-1]
    assert np.max(response[inner]) < 1e-12 * np.max(response)
    assert np.min(np.abs(np.fft.rfft(initial, axis=0))[inner].max(axis=(1, 2))) > 0.1 * np.max(response)
    assert design.summary(model)["excluded_lines"] == 21
    assert design.coherent(model).tolist() == (~low).tolist()
    # the same through a correction of a drive: its spectrum (Hann-windowed, so that the
    # record's ends leak little) holds next to nothing inside the excluded lines
    error = replication.excitation(nperseg * 16, RATE, BAND, 4, seed=7)
    step = frf.apply(update, error)
    spectrum = np.abs(np.fft.rfft(step[:, 0] * np.hanning(step.shape[0])))
    fine = np.fft.rfftfreq(step.shape[0], 1 / RATE)
    interior = (fine > model.f[24]) & (fine < model.f[36])
    passed = (fine > BAND[0]) & (fine < BAND[1]) & ~((fine > model.f[18]) & (fine < model.f[42]))
    assert np.sqrt(np.mean(spectrum[interior] ** 2)) < 1e-3 * np.sqrt(np.mean(spectrum[passed] ** 2))
    with pytest.raises(ValueError, match="coherence_min = 1.5"):
        replication.InverseDesign(coherence_min=1.5)


def test_an_identification_file_round_trips_and_refuses_another_run(tmp_path):
    rng = np.random.default_rng(8)
    x, y = rng.standard_normal((4000, 4)), rng.standard_normal((4000, 7))
    spectra = frf.spectra(x, y, RATE, 64)
    posts, responses = ("post_FL", "post_FR", "post_RR", "post_RL"), tuple(f"y{i}" for i in range(7))
    kept = frf.Identification(spectra, posts, responses, RATE, {"identified_by": {"seed": 3}, "faults": {}})
    path = tmp_path / "h.npz"
    path.write_bytes(kept.to_bytes())
    read = frf.Identification.read(path)
    for name in ("f", "sxx", "syx", "syy"):
        assert np.array_equal(getattr(read.spectra, name), getattr(spectra, name))
    assert (read.spectra.segments, read.inputs, read.outputs, read.rate_hz, read.provenance) == \
        (spectra.segments, posts, responses, RATE, kept.provenance)
    with np.load(path) as z:  # H and the coherence for other tools, those of the spectra
        model = frf.FRF.from_spectra(spectra)
        assert np.array_equal(z["h"], model.h) and np.array_equal(z["coherence"], model.coherence)
    read.require_fits(path, posts, responses, RATE, spectra.f)
    for args, match in [((posts[:3], responses, RATE, spectra.f), "inputs post_FL post_FR post_RR post_RL; this "
                                                                   "run's: post_FL post_FR post_RR"),
                        ((posts, responses[::-1], RATE, spectra.f), "outputs y0 y1"),
                        ((posts, responses, 2 * RATE, spectra.f), "rate 200 Hz; this run's: 400 Hz"),
                        ((posts, responses, RATE, np.fft.rfftfreq(128, 1 / RATE)), "33 lines 0-100 Hz by 3.125 Hz; "
                                                                                     "this run's: 65 lines")]:
        with pytest.raises(ValueError, match=f"FRF file {path}: {match}"):
            read.require_fits(path, *args)
    (tmp_path / "bad.npz").write_text("not a zip")
    with pytest.raises(ValueError, match="not a NumPy .npz file"):
        frf.Identification.read(tmp_path / "bad.npz")
    np.savez(tmp_path / "other.npz", f=spectra.f)
    with pytest.raises(ValueError, match="no sxx, syx"):
        frf.Identification.read(tmp_path / "other.npz")
