"""Vehicle files (TOML, docs/vehicles.md): read and validated into a ``Vehicle``.

A vehicle is data: a sprung body on two or three axles, front to rear, each a beam axle
(one body with bounce and roll, the thesis's axles, Sec. 5.2.1) or independent wheels (one
body per wheel), with per-wheel tires, springs and dampers (VEHICLE_MODEL.md). Every key
carries its unit in its name; SI throughout. Bad input is refused with one ``ValueError``
line naming the file, the key (with its line where it can be found), the value and what
is allowed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from roadsim.assets import toml_file

AXLE_WHEELS = {"front": ("FL", "FR"), "middle": ("ML", "MR"), "rear": ("RL", "RR")}
"""Wheel names (left, right) of each axle position; L at +y."""
AXLE_NAMES = {2: ("front", "rear"), 3: ("front", "middle", "rear")}
"""The axles a vehicle has, front to rear, by their number."""
SUSPENSIONS = ("beam", "independent")
G = 9.81
"""Gravity [m/s^2], as the MuJoCo models' and ``VehicleParams``' static loads take it."""
DEFAULT_SUSPENSION_HEIGHT = 0.4
"""Body attachments above the axle at design height [m] when a file gives none: the
value the bus's model has always used (``VehicleParams.suspension_height``, assumed)."""

_TOP_KEYS = ("name", "wheel_radius_m", "body", "axles")
_BODY_KEYS = ("mass_kg", "pitch_inertia_kg_m2", "roll_inertia_kg_m2", "cg_height_m",
              "aux_pitch_stiffness_n_m_per_rad", "aux_pitch_damping_n_m_s_per_rad")
_WHEEL_KEYS = ("wheel_y_m", "spring_y_m", "tire_stiffness_n_per_m", "tire_damping_n_s_per_m",
               "spring_stiffness_n_per_m", "spring_table", "damper_damping_n_s_per_m", "damper_table")
"""Per-wheel keys: set on the axle, overridden per side in ``[axles.left]`` / ``[axles.right]``."""
_AXLE_KEYS = ("name", "x_m", "suspension", "mass_kg", "roll_inertia_kg_m2", "aux_roll_stiffness_n_m_per_rad",
              "aux_roll_damping_n_m_s_per_rad", "static_load_n", "suspension_height_m", "left", "right") + _WHEEL_KEYS
_SPRING = ("spring_stiffness_n_per_m", "spring_table")
_DAMPER = ("damper_damping_n_s_per_m", "damper_table")


@dataclass(frozen=True)
class Wheel:
    """One wheel's values (one side of an axle). A spring is linear (``spring_stiffness``)
    or a table; so is a damper. Tables are as written in the file: (compression [m], force
    [N]) and (compression rate [m/s], force [N]), compressive positive (Eq 5.3); the spring
    table is preloaded where it is used, so that the design height (compression 0) carries
    the wheel's static load."""

    name: str  # FL FR ML MR RL RR
    side: int  # +1 left (+y), -1 right
    wheel_y: float  # wheel centre from the centre line [m]
    spring_y: float  # spring/damper body attachment from the centre line [m]
    tire_stiffness: float  # K_t [N/m], Eq 5.2
    tire_damping: float  # C_t [N s/m]
    spring_stiffness: float | None = None  # [N/m], linear
    spring_table: tuple[tuple[float, float], ...] | None = None
    damper_damping: float | None = None  # [N s/m], linear
    damper_table: tuple[tuple[float, float], ...] | None = None


@dataclass(frozen=True)
class Axle:
    name: str  # front | middle | rear
    x: float  # from the CG, forward positive [m]
    suspension: str  # beam | independent
    mass: float  # unsprung, whole axle [kg]
    roll_inertia: float | None  # beam axles' roll inertia [kg m^2]; None for independent wheels
    left: Wheel
    right: Wheel
    aux_roll_stiffness: float = 0.0  # K_ar [N m/rad], Eq 5.6
    aux_roll_damping: float = 0.0  # C_ar [N m s/rad]
    static_load: float | None = None  # the axle's share of the sprung weight [N]; None: computed
    suspension_height: float = DEFAULT_SUSPENSION_HEIGHT  # body attachments above the axle [m]

    @property
    def wheels(self) -> tuple[Wheel, Wheel]:
        return self.left, self.right


@dataclass(frozen=True)
class Vehicle:
    name: str
    source: str  # the file it was read from
    wheel_radius: float  # [m]
    mass: float  # sprung, M_s [kg]
    pitch_inertia: float  # I_p [kg m^2]
    roll_inertia: float  # I_r [kg m^2]
    axles: tuple[Axle, ...]  # front to rear
    cg_height: float = 0.0  # CG above the spring attachments [m]
    aux_pitch_stiffness: float = 0.0  # K_ap [N m/rad], Eq 5.6
    aux_pitch_damping: float = 0.0  # C_ap [N m s/rad]

    @property
    def wheels(self) -> dict[str, tuple[Axle, Wheel]]:
        """Each wheel by name with its axle, front to rear, left before right."""
        return {w.name: (a, w) for a in self.axles for w in a.wheels}

    @property
    def wheelbase(self) -> float:
        return self.axles[0].x - self.axles[-1].x


def load(path) -> Vehicle:
    """Reads and validates a vehicle file."""
    return parse(toml_file.read(path, "vehicle"), str(path))


def parse(text: str, source: str = "<string>") -> Vehicle:
    """A ``Vehicle`` from the text of a vehicle file (``source`` names it in errors)."""
    return _Reader(text, source).vehicle(toml_file.parse(text, source))


def as_dict(v: Vehicle) -> dict:
    """The vehicle's parameters in the file's keys (JSON-ready), each axle's wheels in full."""
    def wheel(w: Wheel) -> dict:
        d = {"wheel_y_m": w.wheel_y, "spring_y_m": w.spring_y, "tire_stiffness_n_per_m": w.tire_stiffness,
             "tire_damping_n_s_per_m": w.tire_damping}
        d.update({"spring_stiffness_n_per_m": w.spring_stiffness} if w.spring_table is None
                 else {"spring_table": [list(p) for p in w.spring_table]})
        d.update({"damper_damping_n_s_per_m": w.damper_damping} if w.damper_table is None
                 else {"damper_table": [list(p) for p in w.damper_table]})
        return d

    def axle(a: Axle) -> dict:
        d = {"name": a.name, "x_m": a.x, "suspension": a.suspension, "mass_kg": a.mass}
        if a.roll_inertia is not None:
            d["roll_inertia_kg_m2"] = a.roll_inertia
        d.update(aux_roll_stiffness_n_m_per_rad=a.aux_roll_stiffness, aux_roll_damping_n_m_s_per_rad=a.aux_roll_damping,
                 static_load_n=a.static_load, suspension_height_m=a.suspension_height,
                 wheels={w.name: wheel(w) for w in a.wheels})
        return d

    return {"name": v.name, "file": v.source, "wheel_radius_m": v.wheel_radius,
            "body": {"mass_kg": v.mass, "pitch_inertia_kg_m2": v.pitch_inertia, "roll_inertia_kg_m2": v.roll_inertia,
                     "cg_height_m": v.cg_height, "aux_pitch_stiffness_n_m_per_rad": v.aux_pitch_stiffness,
                     "aux_pitch_damping_n_m_s_per_rad": v.aux_pitch_damping},
            "axles": [axle(a) for a in v.axles]}


class _Reader(toml_file.Reader):
    """The vehicle file's tables, validated with the line of each key."""

    def table(self, table: tuple, data: dict, key: str, x_name: str) -> tuple[tuple[float, float], ...]:
        """A piecewise-linear table: at least two [x, force_n] points, x and force strictly
        increasing (monotonic), spanning x = 0 (the design height or rest)."""
        value = data[key]
        ok = (isinstance(value, list) and len(value) >= 2
              and all(isinstance(p, list) and len(p) == 2 and all(
                  isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in p) for p in value))
        if not ok:
            raise self.fail(table, key, f"must be a list of at least two [{x_name}, force_n] number pairs", value)
        points = tuple((float(x), float(f)) for x, f in value)
        xs, fs = [p[0] for p in points], [p[1] for p in points]
        if any(b <= a for a, b in zip(xs, xs[1:])) or any(b <= a for a, b in zip(fs, fs[1:])):
            raise self.fail(table, key, f"not monotonic: {x_name} and force_n must both strictly increase", value)
        if not xs[0] <= 0.0 <= xs[-1]:
            raise self.fail(table, key, f"must span {x_name} = 0 (from {xs[0]} to {xs[-1]})", value)
        return points

    # ---- the file's tables
    def vehicle(self, data: dict) -> Vehicle:
        top = ()
        self.known(top, data, _TOP_KEYS)
        name = self.string(top, data, "name")
        radius = self.number(top, data, "wheel_radius_m", "positive", "m")
        body = self.subtable(top, data, "body")
        bt = ("body",)
        self.known(bt, body, _BODY_KEYS)
        if "axles" not in data:
            raise self.fail(top, "axles", "missing: give 2 or 3 [[axles]] tables, front to rear")
        axles = data["axles"]
        if not isinstance(axles, list) or not all(isinstance(a, dict) for a in axles) or len(axles) not in AXLE_NAMES:
            count = len(axles) if isinstance(axles, list) else axles
            raise self.fail(top, "axles", "must be 2 or 3 [[axles]] tables, front to rear", count)
        names = AXLE_NAMES[len(axles)]
        read = tuple(self.axle(i, a, names) for i, a in enumerate(axles))
        for i in range(1, len(read)):
            if read[i].x >= read[i - 1].x:
                raise self.fail(("axles", i), "x_m", f"axles not ordered front to rear: must be < {read[i - 1].x} "
                                f"(the {read[i - 1].name} axle's x_m)", read[i].x)
        for i, rule in ((0, "> 0"), (len(read) - 1, "< 0")):
            if (read[i].x <= 0.0) if i == 0 else (read[i].x >= 0.0):
                raise self.fail(("axles", i), "x_m", f"CG outside the wheelbase: x_m is measured from the CG, "
                                f"so the {read[i].name} axle's must be {rule}", read[i].x)
        given = [a.static_load is not None for a in read]
        if any(given) and not all(given):
            i = given.index(False)
            raise self.fail(("axles", i), "static_load_n", "missing: give static_load_n on every axle or on none")
        vehicle = Vehicle(
            name=name, source=self.source, wheel_radius=radius,
            mass=self.number(bt, body, "mass_kg", "positive", "kg"),
            pitch_inertia=self.number(bt, body, "pitch_inertia_kg_m2", "positive", "kg m^2"),
            roll_inertia=self.number(bt, body, "roll_inertia_kg_m2", "positive", "kg m^2"),
            cg_height=self.number(bt, body, "cg_height_m", "any", "m", 0.0),
            aux_pitch_stiffness=self.number(bt, body, "aux_pitch_stiffness_n_m_per_rad", "nonnegative", "N m/rad", 0.0),
            aux_pitch_damping=self.number(bt, body, "aux_pitch_damping_n_m_s_per_rad", "nonnegative", "N m s/rad", 0.0),
            axles=read)
        if all(given):
            self.check_loads(vehicle)
        return vehicle

    def axle(self, i: int, data: dict, order: tuple[str, ...]) -> Axle:
        at = ("axles", i)
        self.known(at, data, _AXLE_KEYS)
        name = self.string(at, data, "name", tuple(AXLE_WHEELS))
        expected = order[i]
        if name != expected:
            raise self.fail(at, "name", f"axles not ordered front to rear: {' | '.join(order)} with "
                            f"{len(order)} axles, so axle {i + 1} must be {expected!r}", name)
        suspension = self.string(at, data, "suspension", SUSPENSIONS)
        if suspension == "beam":
            roll_inertia = self.number(at, data, "roll_inertia_kg_m2", "positive", "kg m^2")
        elif "roll_inertia_kg_m2" in data:
            raise self.fail(at, "roll_inertia_kg_m2", "beam axles only: independent wheels have no axle roll "
                            "(each wheel is m_a/2 on its own)", data["roll_inertia_kg_m2"])
        else:
            roll_inertia = None
        left, right = (self.wheel(at, data, side, wheel_name, sign)
                       for side, wheel_name, sign in (("left", AXLE_WHEELS[name][0], 1), ("right", AXLE_WHEELS[name][1], -1)))
        return Axle(
            name=name, x=self.number(at, data, "x_m", "any", "m"), suspension=suspension,
            mass=self.number(at, data, "mass_kg", "positive", "kg"), roll_inertia=roll_inertia,
            left=left, right=right,
            aux_roll_stiffness=self.number(at, data, "aux_roll_stiffness_n_m_per_rad", "nonnegative", "N m/rad", 0.0),
            aux_roll_damping=self.number(at, data, "aux_roll_damping_n_m_s_per_rad", "nonnegative", "N m s/rad", 0.0),
            static_load=self.number(at, data, "static_load_n", "positive", "N") if "static_load_n" in data else None,
            suspension_height=self.number(at, data, "suspension_height_m", "positive", "m", DEFAULT_SUSPENSION_HEIGHT))

    def wheel(self, at: tuple, axle: dict, side: str, name: str, sign: int) -> Wheel:
        """One side's values: the axle's per-wheel keys, overridden by ``[axles.<side>]``
        (an override of the spring or damper replaces the axle's, linear or table)."""
        st = at + (side,)
        override = self.subtable(at, axle, side) if side in axle else {}
        self.known(st, override, _WHEEL_KEYS)
        values, origin = {}, {}
        for key in _WHEEL_KEYS:
            if key in axle:
                values[key], origin[key] = axle[key], at
        for group in (_SPRING, _DAMPER):
            if any(k in override for k in group):
                for k in group:
                    values.pop(k, None)
        for key, value in override.items():
            values[key], origin[key] = value, st

        def number(key, rule, unit):
            return self.number(origin.get(key, at), values, key, rule, unit)

        def element(group, rule, unit, x_name):
            linear, tabulated = group
            if linear in values and tabulated in values:
                raise self.fail(origin[tabulated], tabulated, f"give {linear} or {tabulated}, not both "
                                f"({linear} is in {self._path(origin[linear], None)})")
            if tabulated in values:
                return None, self.table(origin[tabulated], values, tabulated, x_name)
            if linear not in values:
                raise self.fail(at, linear, f"missing: give {linear} ({unit}) or {tabulated}")
            return number(linear, rule, unit), None

        spring_k, spring_t = element(_SPRING, "positive", "N/m", "compression_m")
        damper_c, damper_t = element(_DAMPER, "nonnegative", "N s/m", "compression_rate_m_per_s")
        return Wheel(name=name, side=sign, wheel_y=number("wheel_y_m", "positive", "m"),
                     spring_y=number("spring_y_m", "positive", "m"),
                     tire_stiffness=number("tire_stiffness_n_per_m", "positive", "N/m"),
                     tire_damping=number("tire_damping_n_s_per_m", "nonnegative", "N s/m"),
                     spring_stiffness=spring_k, spring_table=spring_t, damper_damping=damper_c, damper_table=damper_t)

    def check_loads(self, v: Vehicle, rel: float = 0.005) -> None:
        """Given axle loads must carry the sprung weight and balance its pitch moment about
        the CG, each within ``rel`` (of M_s g, and of M_s g times the wheelbase)."""
        weight = v.mass * G
        total = sum(a.static_load for a in v.axles)
        if abs(total - weight) > rel * weight:
            raise self.fail(("axles", 0), "static_load_n", f"the axles' static_load_n sum to {total:.6g} N: must be the "
                            f"sprung weight M_s g = {weight:.6g} N within {rel:.1%}", v.axles[0].static_load)
        moment = sum(a.x * a.static_load for a in v.axles)
        if abs(moment) > rel * weight * v.wheelbase:
            raise self.fail(("axles", 0), "static_load_n", f"the axles' static_load_n have a pitch moment "
                            f"sum(x_m F) = {moment:.6g} N m about the CG: must be 0 within {rel:.1%} of M_s g L "
                            f"= {rel * weight * v.wheelbase:.6g} N m", v.axles[0].static_load)
