"""Rig files (TOML, docs/rig.md): a post rig's actuators and plates, changed by name.

A rig file changes a ``PostRig`` (by default the setup's, ``ROAD_SIMULATOR``: the Table E-1
actuator on every post, 63.5 kg plates) by the names of the servo-actuator plugin's
attribute table (``hydraulics/plugin/servo_actuator_schema.h``, ``hydraulics.schema``):

```toml
plate_mass_kg = 63.5     # optional: m_p, every post's piston and load plate [kg]
[actuator]               # every post's actuator, by attribute name (SI)
valve_kv1 = 6.9042e-3
[posts.RL]               # one post's actuator, over [actuator]
stroke = 0.25
```

The table is one flat list whose names carry their group (``valve_kv1``, ``friction_coulomb_up``,
``supply1_length``, ``supply_accumulator_capacity``), so the file takes them verbatim in one
table per scope instead of nesting ``[valve]`` or ``[lines]`` tables that would strip and
restore those prefixes. A name is allowed where ``ServoActuatorParams.with_attributes``
has a field for it (``attribute_fields``): the lines' only on an actuator with lines;
never the inner loop's (``controller_*``, ``nominal_*``: ``setups.axle_controllers``) nor
what the rig sets at its equilibrium (``initial_load_pressure``, ``reset_spool``). Each
value is checked against its row (``schema.accepts``), each post's resulting actuator by
the plugin itself (its rules across attributes), each refusal one ``ValueError`` line
``FILE:LINE: KEY = VALUE: what is allowed``.
"""

from __future__ import annotations

import dataclasses
import difflib

from roadsim.assets import toml_file
from roadsim.assets.four_poster import PostRig
from roadsim.assets.single_actuator import SingleActuatorRig
from roadsim.hydraulics import schema
from roadsim.hydraulics.parameters import ServoActuatorParams, attribute_fields

TOP_KEYS = ("plate_mass_kg", "actuator", "posts")
SET_BY_RIG = {
    "initial_load_pressure": "set by the rig: each post starts with the load pressure that carries it at the "
                             "static equilibrium (PostRig.spec)",
    "reset_spool": "set by the rig: leakage_balance, the spool feeding the piston's leakage at rest (PostRig.spec)",
}
"""Attributes of ``ServoActuatorParams`` a rig file does not set, and why."""


def load(path, rig: PostRig | None = None) -> PostRig:
    """``rig`` (default ``PostRig()``: the bus on the Table E-1 rig) changed by the rig file
    at ``path``."""
    return parse(toml_file.read(path, "rig"), str(path), rig)


def parse(text: str, source: str = "<string>", rig: PostRig | None = None) -> PostRig:
    """``rig`` (default ``PostRig()``) changed by the text of a rig file (``source`` names
    it in errors): ``actuator`` with ``[actuator]``, a post with a ``[posts.NAME]`` table
    (or its own actuator already) its own actuator, ``[actuator]`` and then its table over
    its actuator, the plates' mass ``plate_mass_kg``. An empty file gives ``rig`` unchanged."""
    rig = PostRig() if rig is None else rig
    return _Reader(text, source).rig(toml_file.parse(text, source), rig)


def allowed_attributes(params: ServoActuatorParams) -> tuple[str, ...]:
    """The attribute names a rig file may set on an actuator ``params``."""
    return tuple(name for name in attribute_fields(params) if name not in SET_BY_RIG)


def _plugin_refusal(params: ServoActuatorParams) -> str | None:
    """What the servo-actuator plugin refuses in ``params`` (its rules across attributes,
    e.g. V_b > A_b stroke / 2, p_S > p_R), or None: one actuator built with them."""
    try:
        SingleActuatorRig(params=params).model()
    except ValueError as e:
        return str(e).strip().splitlines()[-1].split("': ", 1)[-1]
    return None


class _Reader(toml_file.Reader):
    """The rig file's tables, validated with the line of each key."""

    def rig(self, data: dict, rig: PostRig) -> PostRig:
        top = ()
        self.known(top, data, TOP_KEYS)
        plate_mass = self.number(top, data, "plate_mass_kg", "positive", "kg", rig.plate_mass)
        every = self.attributes(("actuator",), self.subtable(top, data, "actuator"), rig.actuator) \
            if "actuator" in data else {}
        posts = self.subtable(top, data, "posts") if "posts" in data else {}
        own = {}
        for w in posts:
            if w not in rig.wheels:
                raise self.fail(("posts", w), None, f"no such post: the vehicle's posts are {' '.join(rig.wheels)}")
            own[w] = self.attributes(("posts", w), self.subtable(("posts",), posts, w), rig.actuator_of(w))
        actuator = self.changed(("actuator",), rig.actuator, every)
        post_actuators = {w: self.changed(("posts", w) if w in own else ("actuator",), rig.actuator_of(w),
                                          {**every, **own.get(w, {})})
                          for w in rig.wheels if w in rig.post_actuators or w in own}
        return dataclasses.replace(rig, actuator=actuator, post_actuators=post_actuators, plate_mass=plate_mass)

    def attributes(self, table: tuple, data: dict, params: ServoActuatorParams) -> dict:
        """``data``'s attributes for the actuator ``params``, each checked against its row of
        the plugin's table (numbers as floats, integers as ints)."""
        allowed = allowed_attributes(params)
        values = {}
        for key, value in data.items():
            if key not in allowed:
                raise self.fail(table, key, self.refusal(key, allowed, params), value)
            row = schema.SERVOACTUATOR_ATTRIBUTES[key]
            if not schema.accepts(row, value):
                raise self.fail(table, key, f"must be {schema.allowed(row)}", value)
            values[key] = float(value) if row.kind == "number" else value
        return values

    @staticmethod
    def refusal(key: str, allowed: tuple[str, ...], params: ServoActuatorParams) -> str:
        """Why a rig file may not set ``key`` on the actuator ``params``."""
        if key in SET_BY_RIG:
            return SET_BY_RIG[key]
        if key.startswith(("controller", "nominal_")):
            return "the inner loop's attribute, set from its controller (setups.axle_controllers), not by a rig file"
        if key in schema.SERVOACTUATOR_ATTRIBUTES:
            return ("a line attribute: this actuator has no supply and return lines (constant p_S, p_R at the "
                    "valve, as the thesis's road simulator, Table E-1)" if params.lines is None
                    else f"not used with lines_layout = {params.lines.layout!r}")
        near = difflib.get_close_matches(key, allowed, n=1)
        hint = f" (nearest: {near[0]!r})" if near else ""
        return f"not a servo-actuator attribute{hint}; allowed: {', '.join(allowed)}"

    def changed(self, table: tuple, params: ServoActuatorParams, values: dict) -> ServoActuatorParams:
        """``params`` with ``values``, refused naming ``table`` where the plugin refuses them."""
        if not values:
            return params
        try:
            result = params.with_attributes(values)
        except ValueError as e:
            raise self.fail(table, None, str(e)) from None
        refusal = _plugin_refusal(result)
        if refusal:
            shown = ", ".join(f"{k} = {v!r}" for k, v in values.items())
            raise self.fail(table, None, f"the servo-actuator plugin refuses {shown}: {refusal}")
        return result
