"""The native layers: the plugin (hydraulics/plugin) is at the bottom and includes nothing of
the layers above it (envs/native), which may include the plugin's headers; each layer's
tables reach Python through its own generated module."""

import pathlib
import re

import pytest

SOURCE = pathlib.Path(__file__).resolve().parents[1]
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.MULTILINE)


def _includes(folder: str):
    for path in sorted((SOURCE / folder).glob("*.[ch]*")):
        for header in INCLUDE.findall(path.read_text()):
            yield path.name, header


@pytest.mark.skipif(not (SOURCE / "hydraulics" / "plugin").is_dir(), reason="needs the source tree")
def test_the_plugin_includes_only_its_own_headers():
    plugin = SOURCE / "hydraulics" / "plugin"
    foreign = [(name, header) for name, header in _includes("hydraulics/plugin") if not (plugin / header).is_file()]
    assert not foreign


@pytest.mark.skipif(not (SOURCE / "envs" / "native").is_dir(), reason="needs the source tree")
def test_the_task_step_includes_its_own_headers_and_the_plugins():
    known = (SOURCE / "envs" / "native", SOURCE / "hydraulics" / "plugin")
    unknown = [(name, header) for name, header in _includes("envs/native")
               if not any((folder / header).is_file() for folder in known)]
    assert not unknown


def test_each_layer_has_its_own_generated_module():
    from roadsim.envs import _task_step_schema
    from roadsim.hydraulics import _schema

    assert not [name for name in vars(_schema) if name.startswith("TASK")]
    assert _task_step_schema.SOURCES and _task_step_schema.REASONS and _task_step_schema.FIELDS
