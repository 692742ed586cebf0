"""Scenario files: TOML <-> validated ``Scenario`` (the only module that knows the file format).

Angles are given in degrees in the file, under the field's name with a ``_deg`` suffix
(``dihedral_secondaries_init_deg = 55``); everything else is SI.  Keys that are not fields are
errors.  A file that cannot be used raises ``ScenarioError``, which carries one ``Problem`` per
fault: the key path as written in the file, its line and column, the value as written
(degrees under ``_deg`` keys), the unit and what is allowed, in the file's own units.
"""

from __future__ import annotations

import bisect
import difflib
import functools
import json
import math
import re
import tomllib
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import annotated_types as at
import tomli_w
from pydantic import BaseModel, ValidationError
from pydantic.fields import FieldInfo

from .core.layout import N_REC
from .core.params import (
    MAX_STEPS,
    MAX_TARGETS,
    MIN_STEPS_PER_BEAT,
    Control,
    RuleError,
    Scenario,
)

RAD2DEG = 180.0 / math.pi

#: Largest scenario file read: the shipped ones are about 2 kB; 1 MB holds a thousand targets
#: and every key many times over, and is parsed in well under a second.
MAX_FILE_BYTES = 1_000_000
#: Problems kept in a ``ScenarioError``; the rest are counted (``omitted``).
MAX_PROBLEMS = 50

# --------------------------------------------------------------------------------------------
# Errors


@dataclass(frozen=True)
class Problem:
    """One fault of a scenario, in the file's own terms.

    ``key`` is the key path as written in the file (``control.bracket_deg``, ``targets[2]``,
    ``phases[1].mode``; ``""`` for a problem of the whole file), ``value`` the value as written
    (short), ``allowed`` what is allowed with its unit, ``unit`` the key's unit (None for a
    unitless key), ``line`` and ``column`` 1-based, None where unknown.
    """

    key: str
    message: str
    value: str | None = None
    allowed: str | None = None
    unit: str | None = None
    line: int | None = None
    column: int | None = None

    def text(self, source: str) -> str:
        """One line: ``FILE:LINE:COL key = value unit: message; allowed: ...``."""
        where = source if self.line is None else f"{source}:{self.line}:{self.column or 1}"
        if not self.key:
            what = self.message
        else:
            value = ""
            if self.value is not None:
                value = f" = {self.value}"
                if self.unit and _numeric(self.value):
                    value += f" {self.unit}"
            what = f"{self.key}{value}: {self.message}"
        if self.allowed:
            what += f"; allowed: {self.allowed}"
        return f"{where} {what}"


class ScenarioError(ValueError):
    """A scenario file or dictionary that cannot be used.

    ``source`` is the file (or ``"<scenario>"``), ``problems`` at least one ``Problem`` (at most
    ``MAX_PROBLEMS``; ``omitted`` counts the rest); ``str(err)`` is the readable text.
    """

    def __init__(self, source: str, problems: list[Problem], omitted: int = 0) -> None:
        if not problems:
            problems = [Problem("", "invalid scenario")]
        self.source = source
        self.problems = list(problems)
        self.omitted = omitted
        super().__init__(self._text())

    def __reduce__(self) -> tuple[Any, ...]:  # picklable across process pools
        return (type(self), (self.source, self.problems, self.omitted))

    def _text(self) -> str:
        n = len(self.problems) + self.omitted
        head = f"{self.source}: invalid scenario ({n} problem{'s' if n != 1 else ''})"
        lines = [head, *(f"  - {p.text(self.source)}" for p in self.problems)]
        if self.omitted:
            lines.append(f"  ... and {self.omitted} more")
        return "\n".join(lines)


def _fail(
    source: str, message: str, line: int | None = None, col: int | None = None, **kw: Any
) -> ScenarioError:
    return ScenarioError(source, [Problem("", message, line=line, column=col, **kw)])


def _numeric(shown: str) -> bool:
    """Whether a shown value is a number or a list of numbers (so a unit may follow it)."""
    items = [t.strip() for t in shown.replace("[", " ").replace("]", " ").split(",")]
    try:
        return all(t == "..." or float(t) is not None for t in items)
    except ValueError:
        return False


def _show(value: Any, depth: int = 0) -> str:
    """A short, TOML-like rendering of a value as written."""
    if isinstance(value, bool):
        out = "true" if value else "false"
    elif isinstance(value, int):
        digits = int(abs(value).bit_length() * math.log10(2)) + 1  # str() refuses 4300+ digits
        out = str(value) if abs(value) < 10**20 else f"an integer of about {digits} digits"
    elif isinstance(value, float):
        out = repr(value).replace("e+", "e")
    elif isinstance(value, str):
        out = repr(value if len(value) <= 40 else value[:37] + "...")  # a TOML string too
    elif isinstance(value, list | tuple):
        if depth >= 3:
            return "[...]"
        items = [_show(v, depth + 1) for v in value[:4]]
        out = "[" + ", ".join(items) + (", ..." if len(value) > 4 else "") + "]"
    elif isinstance(value, dict):
        out = "{...}"
    else:
        out = str(value)
    return out if len(out) <= 80 else out[:77] + "..."


def _key_text(parts: list[str | int]) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


# --------------------------------------------------------------------------------------------
# Where a key is written: a small scanner of TOML text (tomllib keeps no positions)


class _Stop(Exception):
    pass


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_BASIC = re.compile(r'"(?:[^"\\\n]|\\.)*"')
_LITERAL = re.compile(r"'[^'\n]*'")
_ML_BASIC = re.compile(r'"""(?:[^\\]|\\.)*?""""{0,2}', re.S)
_ML_LITERAL = re.compile(r"'''.*?''''{0,2}", re.S)
_SCALAR = re.compile(r"[^,\]\}\n#]*")
_BLANK = re.compile(r"(?:[ \t\r\n]|#[^\n]*)*")
_SPACE = re.compile(r"[ \t]*")


class KeyLocator:
    """Line and column of each key path in a TOML text, best effort.

    Knows tables (``[control]``), arrays of tables (``[[phases]]`` -> ``phases[0]``), dotted
    and quoted keys, inline tables and array items (``targets[2]``, ``body_angle_deg[1][0]``).
    A text it cannot follow to the end keeps the positions found before that point.
    """

    def __init__(self, text: str, wanted: set[str] | None = None) -> None:
        self.text = text
        self.i = 0
        self.found: dict[str, int] = {}
        self._wanted = set(wanted) if wanted is not None else None  # stop once all are found
        self._lines = [0] + [m.end() for m in re.finditer(r"\n", text)]
        try:
            self._document()
        except (_Stop, IndexError, RecursionError):
            pass

    def position(self, key: str) -> tuple[int, int] | None:
        """(line, column), both 1-based, where ``key`` is written; None if it is not found."""
        offset = self.found.get(key)
        if offset is None:
            return None
        line = bisect.bisect_right(self._lines, offset)
        return line, offset - self._lines[line - 1] + 1

    def nearest(self, key: str) -> tuple[int, int] | None:
        """The position of ``key``, else of the closest enclosing key or table written."""
        while key:
            pos = self.position(key)
            if pos is not None:
                return pos
            cut = max(key.rfind("."), key.rfind("["))
            key = key[:cut] if cut > 0 else ""
        return None

    # the scanner
    def _record(self, parts: list[str | int], offset: int) -> None:
        key = _key_text(parts)
        self.found.setdefault(key, offset)
        if self._wanted is not None:
            self._wanted.discard(key)
            if not self._wanted:
                raise _Stop

    def _blank(self) -> None:
        self.i = _BLANK.match(self.text, self.i).end()  # type: ignore[union-attr]

    def _space(self) -> None:
        self.i = _SPACE.match(self.text, self.i).end()  # type: ignore[union-attr]

    def _keys(self) -> list[str]:
        keys: list[str] = []
        while True:
            self._space()
            s, i = self.text, self.i
            if i < len(s) and s[i] in "\"'":
                m = (_BASIC if s[i] == '"' else _LITERAL).match(s, i)
                if m is None:
                    raise _Stop
                raw = m.group()
                keys.append(json.loads(raw) if raw[0] == '"' else raw[1:-1])
            else:
                m = _BARE_KEY.match(s, i)
                if m is None:
                    raise _Stop
                keys.append(m.group())
            self.i = m.end()
            self._space()
            if self.i < len(s) and s[self.i] == ".":
                self.i += 1
                continue
            return keys

    def _document(self) -> None:
        s = self.text
        table: list[str | int] = []
        arrays: dict[tuple[str | int, ...], int] = {}  # array-of-tables path -> entries so far
        while True:
            self._blank()
            if self.i >= len(s):
                return
            start = self.i
            if s[start] == "[":
                many = s.startswith("[[", start)
                self.i += 2 if many else 1
                keys = self._keys()
                close = "]]" if many else "]"
                if not s.startswith(close, self.i):
                    raise _Stop
                self.i += len(close)
                table = []
                for j, k in enumerate(keys):
                    table.append(k)
                    self._record(table, start)  # [bird.tail] also places "bird"
                    header = tuple(table)
                    if many and j == len(keys) - 1:
                        self._record(table, start)
                        n = arrays.get(header, 0)
                        arrays[header] = n + 1
                        table.append(n)
                    elif header in arrays:
                        table.append(arrays[header] - 1)
                self._record(table, start)
            else:
                self._assignment(table, 0)
            self._space()
            if self.i < len(s) and s[self.i] == "#":
                self._blank()

    def _assignment(self, prefix: list[str | int], depth: int) -> None:
        """``key = value`` at the cursor, in the table ``prefix``: each key path it names (a
        dotted key places its parents too) recorded at the key's start, then the value."""
        start = self.i
        keys = self._keys()
        if not self.text.startswith("=", self.i):
            raise _Stop
        self.i += 1
        self._space()
        path = [*prefix, *keys]
        for j in range(len(prefix) + 1, len(path) + 1):
            self._record(path[:j], start)
        self._value(path, depth)

    def _value(self, path: list[str | int], depth: int) -> None:
        if depth > 64:
            raise _Stop
        s, i = self.text, self.i
        c = s[i]
        if c == '"' or c == "'":
            for rx in (_ML_BASIC, _BASIC) if c == '"' else (_ML_LITERAL, _LITERAL):
                m = rx.match(s, i)
                if m is not None:
                    self.i = m.end()
                    return
            raise _Stop
        if c == "[":
            self.i += 1
            n = 0
            while True:
                self._blank()
                if s[self.i] == "]":
                    self.i += 1
                    return
                self._record([*path, n], self.i)
                self._value([*path, n], depth + 1)
                self._blank()
                if s[self.i] == ",":
                    self.i += 1
                    n += 1
                elif s[self.i] == "]":
                    self.i += 1
                    return
                else:
                    raise _Stop
        if c == "{":
            self.i += 1
            while True:
                self._blank()
                if s[self.i] == "}":
                    self.i += 1
                    return
                self._assignment(path, depth + 1)
                self._blank()
                if s[self.i] == ",":
                    self.i += 1
                elif s[self.i] != "}":
                    raise _Stop
        m = _SCALAR.match(s, i)
        self.i = m.end() if m is not None else len(s)


def ended_at_once(scn: Scenario, end: str) -> str:
    """Why a flight that did not fail ended at its first step (``Flight.end``), in the user's
    terms: a start the first step cannot leave, refused as the input it is (by ``birdflight
    fly`` and the studio alike)."""
    from .core.landing import TOUCHDOWN_ENDS  # after a flight: its kernel is loaded already

    y0, ground = scn.initial.position[1], scn.simulation.ground
    if end in TOUCHDOWN_ENDS:
        return (
            f"initial.position[1] = {y0:g} m: the flight ended at its first step ({end}), the "
            f"start {y0 - ground:g} m above simulation.ground = {ground:g} m (or at a perch) "
            f"being less than the bird sinks in a step of {scn.simulation.dt:g} s; allowed: a "
            "start higher above it, or a lower ground"
        )
    return f"the flight ended at its first step ({end}) from initial.position = {y0:g} m"


def locate(text: str, key: str) -> tuple[int, int] | None:
    """1-based (line, column) of the key path ``key`` (``control.bracket_deg``,
    ``phases[1].mode``, ``targets[2]``) in TOML ``text``; None if it is not written there."""
    return KeyLocator(text).position(key)


# --------------------------------------------------------------------------------------------
# File form <-> model form


@functools.cache
def _submodel(model: type[BaseModel], name: str) -> type[BaseModel] | None:
    """The model class of field ``name`` (also inside ``list[...]`` / ``X | None``), if any."""
    field = model.model_fields.get(name)
    if field is None:
        return None
    stack = [field.annotation]
    while stack:
        tp = stack.pop()
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            return tp
        stack.extend(getattr(tp, "__args__", ()))
    return None


@functools.cache
def _unit(model: type[BaseModel], name: str) -> str | None:
    field = model.model_fields.get(name)
    extra = field.json_schema_extra if field is not None else None
    return extra.get("unit") if isinstance(extra, dict) else None  # type: ignore[return-value]


def _to_rad(value: Any) -> Any:
    """Degrees -> radians of numbers (also in lists); anything else is left for validation
    to refuse (a boolean or a string is not a number)."""
    if isinstance(value, bool) or value is None:
        return value
    if isinstance(value, int | float):
        try:
            return math.radians(value)
        except OverflowError:  # an integer beyond any float: refused as out of range
            return value
    if isinstance(value, list):
        return [_to_rad(v) for v in value]
    return value


def _from_file(
    data: dict[str, Any],
    model: type[BaseModel],
    path: list[str | int],
    problems: list[tuple[list[str | int], str, str]],
) -> dict[str, Any]:
    """Rename ``*_deg`` keys to their radian fields (converting) and recurse into tables;
    an angle given without ``_deg`` is noted in ``problems`` (key path, message, allowed)."""
    out: dict[str, Any] = {}
    for key, value in data.items():
        name = key
        if key.endswith("_deg") and _unit(model, key[:-4]) == "rad":
            name = key[:-4]
            keyframed = name == "body_angle" and model is Control
            if keyframed and isinstance(value, int | float) and not isinstance(value, bool):
                value = [[0.0, _to_rad(value)]]  # a constant body angle
            elif keyframed and isinstance(value, list):  # keyframes (t s, angle deg)
                value = [
                    [k[0], _to_rad(k[1])] if isinstance(k, list) and len(k) == 2 else k
                    for k in value
                ]
            else:
                value = _to_rad(value)
        elif _unit(model, key) == "rad":
            problems.append(
                ([*path, key], "is an angle; give it in degrees", f"the key {key}_deg, in deg")
            )
            continue
        sub = _submodel(model, name)
        if sub is not None and isinstance(value, dict):
            value = _from_file(value, sub, [*path, key], problems)
        elif sub is not None and isinstance(value, list):
            value = [
                _from_file(v, sub, [*path, key, i], problems) if isinstance(v, dict) else v
                for i, v in enumerate(value)
            ]
        out[name] = value
    return out


@dataclass
class _Where:
    """What the models say about one error location, in file terms."""

    parts: list[str | int]  # key path as written
    deg: bool  # the value is an angle: radians inside, degrees in the file
    unit: str | None  # the unit shown (deg for angles; None for unitless)
    bounds: list[tuple[str, float]]  # ("ge", 0.0), ... in file units
    choices: tuple[Any, ...] | None  # allowed values of a Literal
    arity: int | None  # items of a fixed tuple
    parent: type[BaseModel] | None  # model holding the last key (for unknown keys)


def _unwrap(tp: Any, meta: list[Any], units: list[str]) -> Any:
    """Strip ``Annotated`` (collecting its constraints and units) and ``X | None``."""
    while True:
        origin = typing.get_origin(tp)
        if origin is typing.Annotated:
            tp, *extra = typing.get_args(tp)
            for m in extra:
                if isinstance(m, FieldInfo):
                    meta.extend(m.metadata)
                    if isinstance(m.json_schema_extra, dict) and "unit" in m.json_schema_extra:
                        units.append(str(m.json_schema_extra["unit"]))
                else:
                    meta.append(m)
        elif origin in (typing.Union, types.UnionType):
            args = [a for a in typing.get_args(tp) if a is not type(None)]
            if len(args) != 1:
                return tp
            tp = args[0]
        else:
            return tp


def _where(loc: tuple[int | str, ...]) -> _Where:
    model: type[BaseModel] | None = Scenario
    parent: type[BaseModel] | None = Scenario
    tp: Any = None
    units: list[str] = []
    parts: list[str | int] = []
    unit: str | None = None
    meta: list[Any] = []
    for item in loc:
        if isinstance(item, str):
            parent = model
            if model is None or item not in model.model_fields:
                parts.append(item)
                model, tp, unit, meta = None, None, None, []
                continue
            field = model.model_fields[item]
            unit = _unit(model, item)
            parts.append(f"{item}_deg" if unit == "rad" else item)
            meta, units = list(field.metadata), []
            tp = _unwrap(field.annotation, meta, units)
        else:
            parts.append(item)
            meta, units = [], []
            origin = typing.get_origin(tp)
            args = typing.get_args(tp)
            if origin is tuple and args:
                elem = args[0] if len(args) == 2 and args[1] is Ellipsis else None
                if elem is None:
                    elem = args[item] if 0 <= item < len(args) else None
                tp = elem
            elif origin is list and args:
                tp = args[0]
            else:
                tp = None
            tp = _unwrap(tp, meta, units) if tp is not None else None
        if units:
            unit = units[-1]
        model = tp if isinstance(tp, type) and issubclass(tp, BaseModel) else None
    deg = unit == "rad"
    bounds = []
    for m in meta:
        for kind in ("ge", "gt", "le", "lt"):
            cls = getattr(at, kind.capitalize())
            if isinstance(m, cls):
                v = getattr(m, kind)
                bounds.append((kind, round(v * RAD2DEG, 9) if deg else v))
    choices = None
    arity = None
    if typing.get_origin(tp) is Literal:
        choices = typing.get_args(tp)
    if typing.get_origin(tp) is tuple and Ellipsis not in typing.get_args(tp):
        arity = len(typing.get_args(tp))
    shown = "deg" if deg else (None if unit in (None, "1") else unit)
    return _Where(parts, deg, shown, bounds, choices, arity, parent)


def _num(v: float) -> str:
    if isinstance(v, int):
        return str(v)
    return str(int(v)) if v.is_integer() and abs(v) < 1e15 else f"{v:.6g}"


def _range_text(bounds: list[tuple[str, float]], unit: str | None) -> str | None:
    """``from -90 to 90 deg``, ``more than 0 and at most 0.1 s``, ``at least 0 m``."""
    b = dict(bounds)
    if not b:
        return None
    low = ("ge" in b and f"at least {_num(b['ge'])}") or (
        "gt" in b and f"more than {_num(b['gt'])}"
    )
    high = ("le" in b and f"at most {_num(b['le'])}") or (
        "lt" in b and f"less than {_num(b['lt'])}"
    )
    if "ge" in b and "le" in b:
        text = f"from {_num(b['ge'])} to {_num(b['le'])}"
    else:
        text = " and ".join(t for t in (low, high) if t)
    return f"{text} {unit}" if unit else text


def _choices_text(choices: tuple[Any, ...]) -> str:
    return "one of: " + ", ".join(str(c) for c in choices)


def _raw(data: Any, parts: list[str | int]) -> tuple[int, Any]:
    """How many of ``parts`` lead through the file's data, and the value reached."""
    value = data
    for n, p in enumerate(parts):
        if isinstance(p, int) and isinstance(value, list) and 0 <= p < len(value):
            value = value[p]
        elif isinstance(p, str) and isinstance(value, dict) and p in value:
            value = value[p]
        else:
            return n, value
    return len(parts), value


def _as_file_value(value: Any, deg: bool) -> Any:
    """An internal value in the file's units (radians -> degrees)."""
    if not deg:
        return value
    if isinstance(value, float):
        return round(value * RAD2DEG, 9)
    if isinstance(value, list | tuple):
        return [_as_file_value(v, deg) for v in value]
    return value


_RANGE_MESSAGES = {
    "greater_than": "below the allowed range",
    "greater_than_equal": "below the allowed range",
    "less_than": "above the allowed range",
    "less_than_equal": "above the allowed range",
}


def _closest(name: str, known: list[str]) -> list[str]:
    """The known keys most like ``name`` (difflib's ratio, at least 0.6), all of them when
    several are equally close: "win" is as near "wind" as "wing"."""
    scores = [(difflib.SequenceMatcher(None, name, k).ratio(), k) for k in known]
    best = max((r for r, _ in scores), default=0.0)
    return sorted(k for r, k in scores if r >= 0.6 and r == best)


def _problem(
    loc: tuple[int | str, ...],
    kind: str,
    message: str,
    ctx: dict[str, Any],
    data: Any,
    allowed: str | None = None,
    internal: Any = None,
    has_internal: bool = False,
) -> Problem:
    w = _where(loc)
    parts = w.parts
    reached, raw = _raw(data, parts)
    in_file = reached == len(parts)
    if not in_file and reached > 0 and not isinstance(raw, dict):
        # a constant body angle stands for keyframes, a short list for a tuple: name what
        # was written
        parts = parts[:reached]
        in_file = True
    key = _key_text(parts)
    value: str | None = None
    if in_file and not isinstance(raw, dict):
        value = _show(raw)
    elif has_internal and internal is not None and not isinstance(internal, dict):
        value = _show(_as_file_value(internal, w.deg))

    if kind in _RANGE_MESSAGES:
        message = _RANGE_MESSAGES[kind]
        allowed = allowed or _range_text(w.bounds, w.unit)
    elif kind in ("float_type", "float_parsing", "int_type", "int_parsing", "int_from_float"):
        whole = kind.startswith("int")
        if isinstance(raw, bool):
            message = f"a boolean is not a {'whole ' if whole else ''}number"
        elif isinstance(raw, str):
            message = (
                f"a string is not a {'whole ' if whole else ''}number; write it without quotes"
            )
        elif isinstance(raw, int) and not whole:
            message = "too large"
        elif whole and isinstance(raw, float):
            message = "not a whole number"
        else:
            message = "not a whole number" if whole else "not a number"
        allowed = allowed or _range_text(w.bounds, w.unit)
    elif kind == "finite_number":
        message = "not a finite number (nan and inf are refused)"
        allowed = allowed or _range_text(w.bounds, w.unit)
    elif kind in ("bool_type", "bool_parsing"):
        message = "not true or false"
        allowed = "true or false"
    elif kind in ("string_type", "string_sub_type"):
        message = "not text; write it in quotes"
    elif kind == "string_too_long":
        message = f"longer than {ctx.get('max_length')} characters"
        allowed = f"at most {ctx.get('max_length')} characters"
    elif kind == "string_pattern_mismatch" and w.unit == "sRGB":
        message = "not a colour"
        allowed = "an sRGB colour written #rrggbb (hex digits, e.g. #3a2616)"
    elif kind == "string_pattern_mismatch":
        message = "holds a control character" + (" or a line break" if key == "name" else "")
        allowed = "printable text" + (" on one line" if key == "name" else "")
    elif kind == "literal_error" or (kind == "value_error" and w.choices):
        message = (
            "not one of the allowed values"
            if kind == "literal_error"
            else message.removeprefix("Value error, ")
        )
    elif kind == "extra_forbidden":
        name = str(parts[-1])
        known = [] if w.parent is None else _file_keys(w.parent)
        close = _closest(name.removesuffix("_deg"), known) or _closest(name, known)
        message = "unknown key" + (f" (did you mean {' or '.join(close)}?)" if close else "")
        allowed = allowed or "the keys listed in docs/scenario.md"
    elif kind == "missing":
        if isinstance(loc[-1], int) and w.arity is None and len(parts) < len(w.parts):
            parent = _where(loc[:-1])
            have = len(raw) if isinstance(raw, list) else 0
            message = f"has {have} item{'s' if have != 1 else ''}; {parent.arity} are needed"
            allowed = f"{parent.arity} numbers" + (
                f" ({_range_text(w.bounds, w.unit)} each)" if w.bounds else ""
            )
        else:
            message = "missing"
    elif kind in ("too_short", "too_long") and _TARGET.fullmatch(key):
        n = ctx.get("actual_length")
        message = f"has {n} number{'s' if n != 1 else ''}"
        allowed = TARGET_FORM
    elif kind in ("too_short", "too_long"):
        n = ctx.get("actual_length")
        lo, hi = ctx.get("min_length"), ctx.get("max_length")
        if w.arity is not None:
            message = f"has {n} items; {w.arity} are needed"
            allowed = f"{w.arity} numbers"
        elif kind == "too_long":
            message = (
                f"{n:,} entries; at most {hi:,} are allowed"
                if isinstance(n, int) and isinstance(hi, int)
                else "too many entries"
            )
            allowed = f"at most {hi:,} entries" if isinstance(hi, int) else None
        else:
            message = f"{n} entries; at least {lo} {'is' if lo == 1 else 'are'} needed"
            allowed = f"at least {lo} entr{'y' if lo == 1 else 'ies'}"
    elif kind in ("model_type", "model_attributes_type", "dict_type"):
        message = "not a table"
        if isinstance(parts[-1], int):  # an entry of an array of tables
            allowed = allowed or f"a table ([[{_key_text(parts[:-1])}]] or {{ ... }})"
        allowed = allowed or f"a table ([{key}] or {{ ... }})"
    elif kind in ("list_type", "tuple_type"):
        message = "not a list"
        if key == "control.body_angle_deg":
            message = "not a number or a list of keyframes"
            allowed = "an angle in deg, or keyframes [[t s, angle deg], ...]"
        elif w.arity:
            allowed = f"a list of {w.arity} numbers"
        elif _TARGET.fullmatch(key):
            allowed = TARGET_FORM
    elif kind == "value_error":
        message = message.removeprefix("Value error, ")
    if w.choices and not allowed:
        allowed = _choices_text(w.choices)
    return Problem(key=key, message=message, value=value, allowed=allowed, unit=w.unit)


#: A target's key path, and what one is.
_TARGET = re.compile(r"targets\[\d+\]")
TARGET_FORM = "[X, Y] or [X, Y, Z] in m, each target a list: targets = [[X, Y, Z], ...]"


def _file_keys(model: type[BaseModel]) -> list[str]:
    return [f"{n}_deg" if _unit(model, n) == "rad" else n for n in model.model_fields]


def _problems(err: ValidationError, data: Any, most: int) -> tuple[list[Problem], int]:
    """The first ``most`` problems of ``err`` and how many more there are."""
    out: list[Problem] = []
    more = 0
    errors = err.errors(include_url=False)
    # A tuple of variable length (a target's 2 or 3 coordinates) whose bad item is left out
    # is also reported too short: the item's own problem says it all.
    items = {tuple(e["loc"])[:-1] for e in errors if e["loc"] and isinstance(e["loc"][-1], int)}
    errors = [e for e in errors if not (e["type"] == "too_short" and tuple(e["loc"]) in items)]
    for e in errors:
        loc = tuple(e["loc"])
        ctx = e.get("ctx") or {}
        exc = ctx.get("error")
        rules = exc.rules if isinstance(exc, RuleError) else [None]
        for rule in rules:
            if len(out) >= most:
                more += 1
            elif rule is not None:
                out.append(
                    _problem(
                        loc + tuple(rule.loc),
                        "rule",
                        rule.message,
                        {},
                        data,
                        allowed=rule.allowed,
                        internal=rule.value,
                        has_internal=True,
                    )
                )
            else:
                out.append(
                    _problem(
                        loc,
                        e["type"],
                        e["msg"],
                        ctx,
                        data,
                        internal=e.get("input"),
                        has_internal=True,
                    )
                )
    return out, more


def _placed(found: list[Problem], text: str) -> list[Problem]:
    """The problems with the line and column of their keys in ``text`` (or of the nearest
    enclosing key written there), in the order of the file."""
    wanted: set[str] = set()
    for p in found:
        key = p.key
        while key:
            wanted.add(key)
            cut = max(key.rfind("."), key.rfind("["))
            key = key[:cut] if cut > 0 else ""
    locator = KeyLocator(text, wanted)
    out = []
    for p in found:
        pos = locator.nearest(p.key) if p.key else None
        if pos is not None:
            p = Problem(p.key, p.message, p.value, p.allowed, p.unit, *pos)
        out.append(p)
    return sorted(out, key=lambda p: (p.line is None, p.line or 0, p.column or 0))


def _validate(data: Any, source: str, text: str | None) -> Scenario:
    """Validate file-form ``data``; ``text``, if given, is the TOML it came from, scanned for
    the positions of the keys only when there is a problem."""
    if not isinstance(data, dict):
        raise _fail(source, "the scenario must be a table of keys", value=_show(data))
    angles: list[tuple[list[str | int], str, str]] = []
    try:
        model_data = _from_file(data, Scenario, [], angles)
        err: ValidationError | None = None
        try:
            scn = Scenario.model_validate(model_data)
        except ValidationError as e:
            err = e
        if err is None and not angles:
            return scn
        found = [
            Problem(_key_text(parts), message, _show(_raw(data, parts)[1]), allowed)
            for parts, message, allowed in angles[:MAX_PROBLEMS]
        ]
        more = max(0, len(angles) - MAX_PROBLEMS)
        if err is not None:
            extra, more2 = _problems(err, data, MAX_PROBLEMS - len(found))
            found, more = found + extra, more + more2
    except RecursionError:
        raise _fail(source, "nested too deeply to be a scenario") from None
    if text is not None:
        found = _placed(found, text)
    raise ScenarioError(source, found, more)


def from_dict(data: dict[str, Any], source: str = "<scenario>") -> Scenario:
    """Validate a file-form dictionary (degrees in ``*_deg`` keys) into a ``Scenario``."""
    return _validate(data, source, None)


def _too_big(source: str, size: int) -> ScenarioError:
    return _fail(
        source,
        f"the file is too large ({size:,} bytes)",
        allowed=f"at most {MAX_FILE_BYTES:,} bytes",
    )


def load(path: str | Path) -> Scenario:
    """Read and validate a TOML scenario file (UTF-8; a byte-order mark is accepted)."""
    p = Path(path)
    src = str(p)
    try:
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            raise _too_big(src, size)
        with p.open("rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise _fail(src, "no such scenario file") from None
    except IsADirectoryError:
        raise _fail(src, "a folder, not a scenario file") from None
    except OSError as err:
        raise _fail(src, f"cannot read the scenario file: {err.strerror or err}") from None
    if len(raw) > MAX_FILE_BYTES:  # grew after stat, or not a regular file
        raise _too_big(src, len(raw))
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        col = err.start - (raw.rfind(b"\n", 0, err.start) + 1) + 1
        bad = raw[err.start : err.start + 1].hex()
        raise _fail(src, f"not UTF-8 text (byte 0x{bad})", line, col) from None
    return loads(text, src)


_TOML_AT = re.compile(r"\s*\(at line (\d+), column (\d+)\)$")


def loads(text: str, source: str = "<scenario>") -> Scenario:
    """Parse and validate TOML text.  A leading byte-order mark is dropped; a text with no
    keys (empty, or only comments) is refused; at most ``MAX_FILE_BYTES`` are accepted."""
    if len(text) > MAX_FILE_BYTES or (
        len(text) > MAX_FILE_BYTES // 4
        and len(text.encode("utf-8", "surrogatepass")) > MAX_FILE_BYTES
    ):
        raise _too_big(source, len(text.encode("utf-8", "surrogatepass")))
    text = text.removeprefix("\ufeff")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        msg = str(err)
        m = _TOML_AT.search(msg)
        line = col = None
        if m is not None:
            line, col = int(m[1]), int(m[2])
            msg = msg[: m.start()]
        elif msg.endswith("(at end of document)"):
            msg = msg.removesuffix("(at end of document)").strip() + " at the end of the file"
            line = text.count("\n") + 1
            col = len(text) - (text.rfind("\n") + 1) + 1
        msg = msg[:1].lower() + msg[1:]
        raise _fail(source, f"broken TOML: {msg}", line, col) from None
    except RecursionError:
        raise _fail(source, "broken TOML: nested too deeply") from None
    except ValueError:  # Python refuses to read an integer of more than 4300 digits
        m = re.search(r"\d{4000,}", text)
        line = col = None
        if m is not None:
            line = text.count("\n", 0, m.start()) + 1
            col = m.start() - (text.rfind("\n", 0, m.start()) + 1) + 1
        raise _fail(source, "broken TOML: a number too long to read", line, col) from None
    if not data:
        raise _fail(
            source,
            "the file holds no keys (it is empty or only comments); an empty file is refused "
            "so that a truncated or unsaved file never flies the defaults",
            allowed='at least one key; write name = "..." to fly every default',
        )
    return _validate(data, source, text)


# --------------------------------------------------------------------------------------------
# Writing


def _to_file(data: Any, model: type[BaseModel] | None) -> Any:
    if isinstance(data, dict) and model is not None:
        out: dict[str, Any] = {}
        for key, value in data.items():
            if value is None:
                continue
            sub = _submodel(model, key)
            if _unit(model, key) == "rad":
                if key == "body_angle" and isinstance(value, list):  # keyframes
                    value = [[k[0], k[1] * RAD2DEG] for k in value]
                elif isinstance(value, list | tuple):
                    value = [v * RAD2DEG for v in value]
                else:
                    value = value * RAD2DEG
                out[f"{key}_deg"] = value
            elif sub is not None:
                out[key] = _to_file(value, sub)
            elif isinstance(value, tuple):
                out[key] = [list(v) if isinstance(v, tuple) else v for v in value]
            elif isinstance(value, list):
                out[key] = [list(v) if isinstance(v, tuple) else v for v in value]
            else:
                out[key] = value
        return out
    if isinstance(data, list):
        return [_to_file(v, model) for v in data]
    return data


def to_dict(scn: Scenario) -> dict[str, Any]:
    """The scenario in file form (degrees under ``*_deg`` keys)."""
    return _to_file(scn.model_dump(), Scenario)


def dumps(scn: Scenario) -> str:
    """TOML text that ``loads`` turns back into an equal scenario."""
    return tomli_w.dumps(to_dict(scn))


# --------------------------------------------------------------------------------------------
# The reference (docs/scenario.md)


def _first_paragraph(doc: str | None) -> str:
    if not doc:
        return ""
    para: list[str] = []
    for line in doc.strip().splitlines():
        if not line.strip():
            break
        para.append(line.strip())
    return " ".join(para)


def _allowed_of(loc: tuple[str | int, ...]) -> str:
    """The allowed range of a key, or of each item of a list or tuple key."""
    w = _where(loc)
    if w.choices:
        return _choices_text(w.choices)
    text = _range_text(w.bounds, w.unit)
    if text:
        return text
    items = []
    for i in range(2):
        wi = _where((*loc, 0, i)) if loc[-1] in ("targets", "body_angle") else _where((*loc, i))
        t = _range_text(wi.bounds, wi.unit)
        if t:
            items.append(t)
    if not items:
        return ""
    if len(items) == 2 and items[0] != items[1]:
        return f"t {items[0]}, angle {items[1]}" if loc[-1] == "body_angle" else " / ".join(items)
    return f"each {items[0]}"


def reference() -> str:
    """Markdown reference of every scenario key (docs/scenario.md is this text)."""
    lines = [
        "# Scenario file reference",
        "",
        "Generated from the validated models by `birdflight.scenario.reference()`; a test keeps",
        "this file in step with the code.  Angles are written in degrees under a `_deg` key;",
        "everything else is SI.  Unknown keys are errors.  Every number has a range that no real",
        "bird scenario reaches (the reason is given with the key); a number is written as a",
        'number: `true` and `"20"` are refused, not converted, and so are `nan` and `inf`.',
        "",
    ]

    def walk(
        model: type[BaseModel],
        prefix: tuple[str, ...],
        loc: tuple[str | int, ...],
        listed: bool = False,
    ) -> None:
        rows, subs = [], []
        for name, field in model.model_fields.items():
            sub = _submodel(model, name)
            if sub is not None:
                subs.append((name, sub))
                continue
            unit = _unit(model, name) or ""
            key = f"{name}_deg" if unit == "rad" else name
            allowed = _allowed_of((*loc, name))
            default = field.get_default(call_default_factory=True)
            if unit == "rad":
                if isinstance(default, float):
                    default = round(default * RAD2DEG, 6)
                elif (
                    isinstance(default, list | tuple) and default and isinstance(default[0], float)
                ):
                    default = [round(v * RAD2DEG, 6) for v in default]
                elif isinstance(default, list) and default and isinstance(default[0], tuple):
                    default = [[k[0], round(k[1] * RAD2DEG, 6)] for k in default]
                unit = "deg"
            desc = (field.description or "").replace("|", "/")
            rows.append(f"| `{key}` | {unit} | `{default}` | {allowed} | {desc} |")
        if not prefix:
            title = "Top level"
        elif listed:  # an array of tables: [[phases]], [[wind.thermals]]
            title = f"[[{'.'.join(prefix)}]]"
        else:
            title = f"[{'.'.join(prefix)}]"
        lines.extend([f"## {title}", ""])
        if prefix == ("phases", "pose"):
            lines.extend(
                [
                    "An optional table inside a `[[phases]]` entry (written `[phases.pose]` after",
                    "it): the held wing angles.  Without it each mode has the defaults of",
                    "docs/model.md (O6).",
                    "",
                ]
            )
        doc = _first_paragraph(model.__doc__)
        if doc:
            lines.extend([doc, ""])
        lines.extend(
            ["| key | unit | default | allowed | meaning |", "|---|---|---|---|---|", *rows, ""]
        )
        for name, sub in subs:
            listed = typing.get_origin(model.model_fields[name].annotation) is list
            walk(sub, (*prefix, name), (*loc, name, 0) if listed else (*loc, name), listed)

    walk(Scenario, (), ())
    lines.extend(
        [
            "## Rules across keys",
            "",
            "Checked after every key is in range; each names the key to change.",
            "",
            "- `beat.twist_change_time` is at most half the shorter stroke: "
            "min(downstroke_fraction, 1 - downstroke_fraction) / frequency / 2.",
            "- `2 bird.wing_mass_fraction + bird.head_mass_fraction` is below 1 (the rest is "
            "the body).",
            "- `control.bracket_deg` and `control.sweep_limits_deg` are [low, high] with "
            "low < high.",
            "- `control.body_angle_deg` keyframe times increase strictly.",
            "- `appearance.fingers` and `appearance.patch_primaries` are at most "
            "`appearance.primaries`, `appearance.patch_secondaries` at most "
            "`appearance.secondaries`; `appearance.rectrices` is even; "
            "`appearance.tail_closed_speed` is above `appearance.tail_spread_speed`; "
            "`appearance.tail_base_length + appearance.tail_band_length` is at most 1.",
            "- The sweep model without `control.cg_shift_limit` derives it from the bird; a "
            "bird it cannot be derived for (one that holds no level flight, or whose sweep "
            "does not pitch it) is refused when the flight starts, with the reason.",
            "- `landing.point` lies on the ground (Y = `simulation.ground`) unless "
            "`landing.perch = true`, when it lies above the ground; a perch landing needs its "
            'point, and a point needs energy control (`control.search = "energy"`).',
            "- `wind.wind_speed_6m` above 0 (MIL-HDBK-1797's low-altitude turbulence) "
            "excludes `wind.turbulence_intensity` and `wind.turbulence_length`; "
            "`wind.turbulence_height` needs it, and without `turbulence_height` the initial "
            "height above the ground lies within its 10-1000 ft (3.05-305 m).",
            "- Each `[[wind.thermals]]` `spacing` is 0 or at least 0.271 `mixing_height` (a "
            "cell whose area holds the widest downdraft ring, 2 r2 = 0.153 zi across).",
            "- A target is `[X, Y]` (in the vertical plane, Z = 0) or `[X, Y, Z]` (Z to the "
            "right of a bird flying toward +X); a Z other than 0 needs `simulation.dynamics = "
            '"6dof"`.  A 3-D flight measures its distance to a target in 3-D and has passed it '
            "once it is more than `control.target_radius` beyond it along the leg's "
            "horizontal direction (from the target before, or the start).",
            "- The first of `[[phases]]` starts at 0 s; each later phase starts no earlier "
            "than the end of the blend into the one before (start + blend).",
            f"- At most {MAX_STEPS:,} time steps (`simulation.duration / simulation.dt`): the "
            f"record holds {N_REC} float64 per step ({MAX_STEPS * N_REC * 8 / 1e6:.0f} MB at "
            "the bound), and a longer "
            "run is refused before anything is allocated, with its step count and memory.",
            f"- At least {MIN_STEPS_PER_BEAT} time steps per wing beat (`1 / (beat.frequency "
            "simulation.dt)`): fewer put the stroke reversals and twist changes between steps; "
            "the error gives the largest dt that is enough.",
            '- The closest search (`control.search = "closest"`) records every trial over '
            "the look-ahead each cycle: `search_trials` times `max(horizon, cycle_time) / dt` "
            f"is at most {MAX_STEPS:,} steps as well.",
            "- A flight that would end at its first step is refused: `simulation.duration` "
            "shorter than `simulation.dt`, or `simulation.min_altitude` at or above the "
            "initial height (`initial.position` Y).  A start so close above "
            "`simulation.ground` (or a perch) that the bird sinks below it in its first step "
            "is refused once flown, with the same `initial.position[1]` message by `birdflight "
            "fly` (exit 2, nothing written) and by the studio (a scenario error on that key, "
            "no flight).",
            "",
            "## The file",
            "",
            f"- UTF-8 text of at most {MAX_FILE_BYTES:,} bytes; a byte-order mark is accepted.",
            "- An empty file (or one of only comments and blank lines) is refused, so that a "
            'truncated or unsaved file never flies the defaults; `name = "..."` alone flies '
            "every default.  (`from_dict({})` of a dictionary gives the defaults.)",
            f"- At most {MAX_TARGETS:,} targets.",
            "- A bad file fails before any simulation with every problem (the first "
            f"{MAX_PROBLEMS}, and a count of the rest), one a line: "
            "`FILE:LINE:COL key = value unit: what is wrong; allowed: what is allowed`, the "
            "value as written (degrees under `_deg` keys) and the allowed range in the file's "
            "units.  `ScenarioError.problems` holds the same as fields (key, message, value, "
            "allowed, unit, line, column).",
            "",
        ]
    )
    return "\n".join(lines)
