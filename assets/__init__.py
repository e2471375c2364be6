"""Mechanics (MJCF) of roadsim's rigs and the models built from them.

MJCF files here hold mechanics only; the builders beside them add the hydraulics from
parameter records, so the plugin and the NumPy reference share one source of numbers.
``catalog`` lists the bundled vehicles, rigs and setups by name.
"""

from __future__ import annotations

import pathlib

ASSETS_DIR = pathlib.Path(__file__).parent


def asset_path(name: str) -> pathlib.Path:
    """Path of a bundled asset file."""
    return ASSETS_DIR / name
