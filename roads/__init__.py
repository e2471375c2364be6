"""The rig's input signals: road profiles and what they become on the posts.

``road_profile`` (longitudinal profiles, their readers and units, the wheels' inputs),
``iso8608`` (synthesis from a class's displacement PSD), ``iri`` (the International
Roughness Index, ASTM E1926), ``default_road`` (the bundled IRI-170 road, ``data/``),
``spec`` (a road named on the command line or in an env, parsed once: ``default``,
``iso8608:<class>``, a profile or a drive file), ``drive`` (a profile prepared for the
rig: high-passed, faded, checked against the rig's limits) and ``time_history`` (RPC III
and CSV time-history files). Nothing here runs the rig: it imports only ``hydraulics``,
``controllers`` and ``assets``.
"""
