"""The bundled default road: 500 m, left and right tracks with IRI 170 in/mi each.

The measured road of the thesis (ref. [96]) is not public; this is its stand-in
(docs/roads.md): an ISO 8608 profile (w = 2) with left/right coherence for a 2.1 m track width,
seeded, each track then scaled so that its IRI is 170 in/mi (2.683 m/km) -- IRI is linear
in amplitude, and scaling keeps the coherence. Regenerate with
``python -m roadsim.roads.default_road PATH``.
"""

from __future__ import annotations

import sys

from roadsim.roads import iso8608
from roadsim.roads.iri import IN_PER_MI, iri
from roadsim.roads.road_profile import DEFAULT_ROAD, RoadProfile

TARGET_IRI = 170 * IN_PER_MI  # m/km
LENGTH, SPACING, TRACK_WIDTH, SEED = 500.0, 0.1, 2.1, 170
GD_N0 = (TARGET_IRI / 543.0) ** 2  # m^3, from IRI ~ 543 sqrt(G_d(n0)) (tests/test_roads.py)


def generate() -> RoadProfile:
    x, left, right = iso8608.synthesize(LENGTH, SPACING, GD_N0, seed=SEED,
                                        track_width=TRACK_WIDTH)
    left = left * TARGET_IRI / iri(left, SPACING)
    right = right * TARGET_IRI / iri(right, SPACING)
    return RoadProfile(x, left, right, name="default_iri170")


if __name__ == "__main__":
    generate().to_csv(sys.argv[1] if len(sys.argv) > 1 else DEFAULT_ROAD)
