"""A file's channels matched by name to what they feed, in SI units: a drive's to the rig's
posts, a measured target's to the response channels.

Readers (``roads.time_history``) return a file as written, with its own channel names,
units and values; ``select`` is where those meet the model.

**Posts by name.** A drive channel names a post (``road_profile.WHEELS``, or whatever posts
a rig has: FL FR ML MR RL RR) when its name, compared case-insensitively, is the post's
name or its alias, the post's two letters the other way round (LF RF LM RM LR; RR is its
own), or holds one of these as a word (a run of letters between non-letters: ``post_FL``,
``LF_Z``, ``Drive RR 1``) and no other post's. A name that names no post is unknown, one
that names two is ambiguous. Any other naming takes a map.

**Maps.** ``--channel-map POST=FILECHANNEL`` (drives) and ``--target-channels
RESPONSE=FILECHANNEL`` (targets) name a file's channel (case-insensitively) for a post or a
response channel; a leading minus flips its sign (``FL=-LF_Z``), as labs' sign conventions
differ. The other posts or responses are matched by name as above.

Missing, duplicate, ambiguous and (for a drive, whose every channel is played) unknown
channels are refused in one line that lists the file's channels and what they feed.

**Units.** Each channel is converted from the unit its file states (``TO_SI``) to the SI
unit of what it feeds; a channel that states none is taken in SI; any other unit is refused
with the accepted list. Unit names are compared case-insensitively, without spaces, with
``²`` and ``**2`` read as ``^2``.
"""

from __future__ import annotations

import math
import re

import numpy as np

STANDARD_GRAVITY = 9.80665
"""g_n [m/s^2], exact by definition (3rd CGPM 1901; ISO 80000-3)."""

TO_SI = {
    "m": {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "in": 0.0254},
    "m/s^2": {"m/s^2": 1.0, "g": STANDARD_GRAVITY, "mm/s^2": 1e-3},
    "N": {"N": 1.0, "kN": 1e3},
    "rad/s^2": {"rad/s^2": 1.0, "deg/s^2": math.pi / 180.0},
}
"""Per SI unit, the factor to it of each unit a file may state."""

_WORD = re.compile(r"[a-z]+")


def _unit_key(unit: str) -> str:
    return re.sub(r"\s+", "", unit).replace("²", "^2").replace("**", "^").casefold()


def factor(stated: str, si: str, what: str) -> float:
    """The factor from ``stated`` (a file's unit; "" is ``si`` itself) to ``si`` (a key of
    ``TO_SI``); ValueError naming ``what`` and the accepted units otherwise."""
    accepted = TO_SI[si]
    found = {_unit_key(u): f for u, f in accepted.items()} | {"": 1.0}
    key = _unit_key(stated)
    if key not in found:
        raise ValueError(f"{what} is in {stated!r}; allowed: {', '.join(accepted)} (converted to {si}) or none stated")
    return found[key]


def parse_map(entries, targets, option: str) -> dict[str, tuple[str, float]]:
    """``entries`` ("TARGET=CHANNEL" or "TARGET=-CHANNEL") as {target: (channel, sign)};
    ValueError naming ``option`` for an entry without "=", a target not in ``targets`` or
    one given twice."""
    out = {}
    for entry in entries:
        target, sep, channel = entry.partition("=")
        sign = -1.0 if channel.startswith("-") else 1.0
        channel = channel[1:] if sign < 0 else channel
        if not sep or not channel or target not in targets or target in out:
            why = "given twice" if target in out else "not one of " + " ".join(targets) if sep and channel else \
                "not TARGET=FILECHANNEL"
            raise ValueError(f"{option} = {entry!r}: {why}; allowed: TARGET=FILECHANNEL or TARGET=-FILECHANNEL, "
                             f"TARGET one of {' '.join(targets)}, each at most once")
        out[target] = (channel, sign)
    return out


def post_of(name: str, posts) -> str | None:
    """The post of ``posts`` that channel ``name`` names (module docstring), None if none;
    ValueError if it names more than one."""
    names = {}
    for post in posts:
        for alias in (post, post[::-1]):
            if alias.casefold() not in names:  # a post's own name before another's alias
                names[alias.casefold()] = post
    whole = name.strip().casefold()
    if whole in names:
        return names[whole]
    named = {names[w] for w in _WORD.findall(whole) if w in names}
    if len(named) > 1:
        raise ValueError(f"names posts {' and '.join(sorted(named))}")
    return named.pop() if named else None


def select(history, wanted, units, where: str, mapping=(), option: str = "--channel-map",
           posts: bool = False) -> np.ndarray:
    """The columns of ``history`` (a ``time_history.TimeHistory``) that feed ``wanted``
    (names; ``units`` their SI units, keys of ``TO_SI``), (samples, wanted) with the map's
    signs, in SI. ``mapping``: "TARGET=[-]CHANNEL" entries (``parse_map``, ``option`` the
    option that gave them). ``posts``: ``wanted`` are posts, matched by ``post_of`` and
    every channel used; otherwise by name (case-insensitive) and other channels left.
    ValueError in one line naming ``where`` (module docstring)."""
    mapped = parse_map(mapping, wanted, option)
    folded = [n.casefold() for n in history.names]
    problems, columns, chosen, identity = [], [], {}, {}
    for k, name in enumerate(history.names):
        try:
            identity[k] = post_of(name, wanted) if posts else next((w for w in wanted if w.casefold() == folded[k]),
                                                                  None)
        except ValueError as err:  # ambiguous: reported, matched to nothing
            problems.append(f"{name} {err}")
            identity[k] = ""
    named = {c.casefold() for c, _ in mapped.values()}  # channels a map names match nothing by name
    for target in wanted:
        channel, sign = mapped.get(target, (None, 1.0))
        found = [k for k in identity if (folded[k] == channel.casefold() if channel else
                                         identity[k] == target and folded[k] not in named)]
        if len(found) != 1:
            problems.append(f"no channel for {target}" if not found else
                            f"{len(found)} channels for {target} ({', '.join(history.names[k] for k in found)})")
            continue
        k = found[0]
        if k in chosen:
            problems.append(f"{history.names[k]} for both {chosen[k]} and {target}")
            continue
        chosen[k] = target
        columns.append((k, sign, units[wanted.index(target)]))
    # a drive plays every channel: one that feeds no post is refused (a mistake, not a spare)
    left = [history.names[k] for k, who in identity.items() if posts and k not in chosen and who != ""
            and (who is None or who in mapped)]
    if left:
        problems.append(f"unknown {', '.join(left)}")
    if problems:
        raise ValueError(f"{where}: channels {', '.join(history.names)} for {' '.join(wanted)}: "
                         f"{'; '.join(problems)}; allowed: the names or {option} TARGET=[-]FILECHANNEL")
    return np.column_stack([
        history.data[:, k] * sign * factor(history.units[k], si, f"{where}: channel {history.names[k]}"
                                           + ("" if history.names[k] == wanted[j] else f" ({wanted[j]})"))
        for j, (k, sign, si) in enumerate(columns)])
