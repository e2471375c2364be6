"""Measures of vibration and fatigue that replication reports, each after its standard.

``iso2631``: the frequency weightings Wk and Wd of ISO 2631-1:1997 built from their filter
definition (Annex A), the weighted rms acceleration (Clause 6.1) and the fourth-power
vibration dose value (Clause 6.3.2). ``fatigue``: relative pseudo-damage from rainflow
counting (ASTM E1049-85, Clause 5.4.4) and Basquin's law.

A library package: it imports nothing from ``roadsim.experiments``.
"""
