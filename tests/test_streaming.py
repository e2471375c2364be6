"""Running metrics fed chunk by chunk equal the same metrics of the whole record."""

import numpy as np
import pytest
from scipy import signal

from roadsim.runs.streaming import MeanSquare, Welch


@pytest.mark.parametrize("n, nperseg, chunk", [(50_000, 16384, 2500), (9_999, 1024, 777), (6_000, 1_001, 100)])
def test_streaming_welch_equals_scipy_welch_on_the_whole_record(n, nperseg, chunk):
    rng = np.random.default_rng(3)
    x = np.cumsum(rng.normal(size=n)) * 1e-3 + np.sin(np.arange(n) * 0.01)
    skip = 123
    f_ref, p_ref = signal.welch(x[skip:], fs=5000.0, nperseg=nperseg)
    w = Welch(5000.0, nperseg, skip=skip)
    for k in range(0, n, chunk):
        w.add(x[k:k + chunk])
    f, p = w.psd()
    assert np.array_equal(f, f_ref)
    assert np.allclose(p, p_ref, rtol=1e-10, atol=0)


def test_running_rms_equals_the_rms_of_the_record_after_the_skip():
    x = np.random.default_rng(0).normal(size=(10_000, 3))
    m = MeanSquare(3, skip=2_500)
    for k in range(0, 10_000, 999):
        m.add(x[k:k + 999])
    assert np.allclose(m.rms(), np.sqrt(np.mean(x[2_500:] ** 2, axis=0)), rtol=1e-12)
