"""Plant perturbations (hydraulics/uncertainty.py) and their check in the native loop."""

import numpy as np
import pytest

from roadsim.hydraulics import ROAD_SIMULATOR_ACTUATOR as P
from roadsim.hydraulics import uncertainty as unc


def test_factors_scale_exactly_the_named_parameters():
    q = unc.perturbed(P, {"bulk_modulus": 0.5, "flow_coefficient": 1.15, "friction": 2.0})
    assert q.bulk_modulus == pytest.approx(0.5 * P.bulk_modulus)
    np.testing.assert_allclose(q.valve.cv, 1.15 * np.array(P.valve.cv))  # C_v = G_v K_v (Eq 4.4)
    assert q.friction.coulomb_up == pytest.approx(2.0 * P.friction.coulomb_up)
    assert q.friction.smoothing == P.friction.smoothing  # a shape parameter, not a force
    assert q.leakage_internal == P.leakage_internal and q.supply_pressure == P.supply_pressure
    assert unc.friction_ratio(P.friction, q.friction) == pytest.approx(0.5)


def test_draws_stay_in_their_ranges_and_repeat_with_the_seed():
    draws = [unc.draw(np.random.default_rng(s), unc.THESIS_RANGES) for s in range(200)]
    for name, width in unc.THESIS_RANGES.items():
        values = np.array([d[name] for d in draws])
        assert values.min() >= max(1 - width, 0.0) and values.max() <= 1 + width
    assert unc.draw(np.random.default_rng(7), unc.THESIS_RANGES) == unc.draw(np.random.default_rng(7), unc.THESIS_RANGES)


def test_bad_perturbations_name_the_parameter():
    with pytest.raises(ValueError, match="mass"):
        unc.perturbed(P, {"mass": 1.1})
    with pytest.raises(ValueError, match="bulk_modulus"):
        unc.perturbed(P, {"bulk_modulus": -1.0})
    with pytest.raises(ValueError, match="p_S"):
        unc.perturbed(P, {"supply_pressure": 1e-3})
