"""OpenCRG roads (``roadsim.roads.crg``): files of known surfaces, written here with pycrg in
a binary and a text data format, give the tracks the surface has at +-track / 2, on the
command line (``road info``) and on the rig."""

import json

import numpy as np
import pytest

pycrg = pytest.importorskip("pycrg")

from roadsim import cli  # noqa: E402
from roadsim.roads import crg, spec  # noqa: E402

WAVE_M, AMPLITUDE_M, CROSS_SLOPE = 8.0, 0.004, 0.003
"""The surface z(u, v) = A sin(2 pi u / L) (1 + v / 2 m) + s v: a wave whose amplitude grows
to the left, on a cross slope s [m/m], so the left and right tracks differ."""


def surface(u, v):
    return AMPLITUDE_M * np.sin(2 * np.pi * u / WAVE_M) * (1 + v / 2.0) + CROSS_SLOPE * v


@pytest.fixture(scope="module", params=["KDBI", "LDFI"])
def crg_file(request, tmp_path_factory):
    u = np.arange(0.0, 296.0 + 1e-9, 0.05)  # 37 whole waves: each track's mean is its offset
    v = np.linspace(-1.5, 1.5, 13)
    path = tmp_path_factory.mktemp("crg") / f"wave_{request.param}.crg"
    pycrg.write(str(path), surface(u[:, None], v[None, :]), 0.05, v, fmt=request.param)
    return path


def test_the_tracks_are_the_surface_at_plus_minus_half_the_track(crg_file):
    profile = crg.tracks(crg_file, 1.6)
    x = profile.x
    # v = +-0.8 lies between the long sections at +-0.75 and +-1.0: the library interpolates
    # linearly across v, and the surface is linear in v at every u, so exactly
    np.testing.assert_allclose(profile.left, surface(x, 0.8) - surface(0.0, 0.0), atol=2e-7)
    np.testing.assert_allclose(profile.right, surface(x, -0.8) - surface(0.0, 0.0), atol=2e-7)
    assert profile.spacing == pytest.approx(0.05) and profile.length == pytest.approx(296.0)


def test_road_info_of_a_crg_file(crg_file, tmp_path):
    out = tmp_path / "road.json"
    assert cli.main(["road", "info", str(crg_file), "--track-m", "1.6", "--json", str(out),
                     "--plot-dir", str(tmp_path)]) == 0
    info = json.loads(out.read_text())
    assert info["width_m"] == pytest.approx(3.0) and info["length_m"] == pytest.approx(296.0)
    left, right = info["tracks"]["left"], info["tracks"]["right"]
    assert (left["lateral_m"], right["lateral_m"]) == (0.8, -0.8)
    # the left wave's amplitude A (1 + 0.4), the right's A (1 - 0.4), each about the cross slope's offset
    assert left["max_m"] - left["min_m"] == pytest.approx(2 * AMPLITUDE_M * 1.4, rel=1e-3)
    assert right["max_m"] - right["min_m"] == pytest.approx(2 * AMPLITUDE_M * 0.6, rel=1e-3)
    assert left["mean_m"] == pytest.approx(CROSS_SLOPE * 0.8, abs=1e-5)
    assert left["iri_m_per_km"] / right["iri_m_per_km"] == pytest.approx(1.4 / 0.6, rel=0.02)  # IRI is linear
    assert info["iri_left_m_per_km"] == left["iri_m_per_km"]
    assert (tmp_path / f"road_{crg_file.stem}.png").stat().st_size > 1000


def test_a_track_beyond_the_surface_is_refused_in_one_line(crg_file, capsys):
    assert cli.main(["road", "info", str(crg_file), "--track-m", "4"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "track_m = 4.0: the tracks at v = +-2 m lie beyond" in err


def test_the_car_plays_a_crg_road_with_its_own_track(crg_file):
    """``--road FILE.crg``: the car's wheels (track 1.596 m) on the surface; its posts follow
    the tracks, the left ones the larger wave."""
    from roadsim.experiments import road

    settings = road.Settings(controller="nlc_valve", vehicle="car", road=str(crg_file), road_seconds=3.0)
    played = settings.played_road()
    half = 0.5 * spec.front_track_m(settings.model_vehicle())
    np.testing.assert_allclose(played.source.left, surface(played.source.x, half) - surface(0.0, 0.0), atol=2e-7)
    result = road.run(settings, progress=False)
    assert max(result["euclidean_position_error_mm"].values()) < 0.05
    assert result["road"] == str(crg_file)
