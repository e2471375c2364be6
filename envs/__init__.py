"""Environments and what they drive the rig with: road profiles (``road_profile``),
ISO 8608 synthesis (``iso8608``) and the International Roughness Index (``iri``)."""
