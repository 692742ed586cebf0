"""The control panel, generated from the scenario's JSON schema.

``controls()`` walks ``Scenario.model_json_schema()`` (each field carries its description and,
in ``json_schema_extra``, its unit) and turns every field into a ``ControlSpec`` in file form:
an angle (unit ``rad``) becomes a ``*_deg`` key in degrees, exactly as
``birdflight.scenario.to_dict`` writes it, with its bounds converted the same way.  Sub-tables
(``bird.body``, ``bird.head``, ...) are flattened into their group with dotted keys.  Nothing
here validates: the server checks every value with ``scenario.from_dict``.

What the schema does not say is added here and only here: the groups' titles and order, the
paper's values (Table 1, Sects 4-8; the aerodynamic switches from ``Aero.paper()``) and a
working range for the sliders of fields the schema leaves unbounded.
"""

from __future__ import annotations

import math
from typing import Any, get_args

from ..core.params import MODE_DEFAULTS, Aero, Control, Scenario
from .api import ControlGroup, ControlSpec

RAD2DEG = 180.0 / math.pi

#: Groups in the order of the issue (bird, wing, beating, aerodynamics, control, phases, wind)
#: and then the rest of the file; (scenario section, title).  Phases (shown after Control) and
#: targets have panels of their own (``phase_controls``; the page's target list).
GROUPS: tuple[tuple[str, str], ...] = (
    ("bird", "Bird"),
    ("wing", "Wing"),
    ("beat", "Beating"),
    ("aero", "Aerodynamics"),
    ("control", "Control"),
    ("wind", "Wind"),
    ("simulation", "Simulation"),
    ("initial", "Start"),
    ("atmosphere", "Atmosphere"),
)

_T1 = "Table 1"
#: The paper's values (file form), with where it gives them.  A test checks every key exists.
PAPER: dict[str, tuple[Any, str]] = {
    "simulation.dt": (0.02, _T1),
    "atmosphere.sea_level_temperature": (300.0, _T1),
    "atmosphere.sea_level_density": (1.23, _T1),
    "atmosphere.polytropic_exponent": (1.235, _T1),
    "atmosphere.gravity": (9.81, _T1),
    "bird.mass": (8.5, _T1),
    "bird.wing_mass_fraction": (0.2, "Sect. 8"),
    "bird.head_mass_fraction": (0.05, "Sect. 8"),
    "wing.mean_chord": (0.4, _T1),
    "wing.taper_secondaries": (0.9, _T1),
    "wing.taper_primaries": (0.3, _T1),
    "wing.semispan_secondaries": (0.4, _T1),
    "wing.semispan_primaries": (0.7, _T1),
    "wing.sections_secondaries": (5, _T1),
    "wing.sections_primaries": (10, _T1),
    "beat.frequency": (2.4, _T1),
    "beat.downstroke_fraction": (0.6, "Sect. 4.1 (3P/5)"),
    "beat.twist_secondaries_down_deg": (0.0, _T1),
    "beat.twist_secondaries_up_deg": (-3.0, _T1),
    "beat.twist_primaries_down_deg": (6.0, _T1),
    "beat.twist_primaries_up_deg": (-9.0, _T1),
    "beat.dihedral_secondaries_init_deg": (55.0, _T1),
    "beat.dihedral_primaries_init_deg": (0.0, _T1),
    "beat.sweep_secondaries_init_deg": (20.0, _T1),
    "beat.sweep_primaries_init_deg": (0.0, _T1),
    "beat.flap_amplitude_secondaries_deg": (45.0, _T1),
    "beat.flap_amplitude_primaries_deg": (40.0, _T1),
    "beat.sweep_amplitude_secondaries_deg": (20.0, _T1),
    "beat.sweep_amplitude_primaries_deg": (30.0, _T1),
    "beat.flap_lag_phase_deg": (0.0, _T1),
    "beat.lag_phase_primaries_deg": (10.0, _T1),
    "beat.twist_change_time": (0.05, _T1),
    "control.moment_kp": (15.0, "Sect. 5"),
    "control.moment_kd": (1.5, "Sect. 5"),
    "control.sweep_kp": (1.5, "Sect. 6"),
    "control.sweep_kd": (0.15, "Sect. 6"),
    "control.cg_shift_e": (0.2, "Sect. 6, Eq. 14"),
    "control.cg_shift_f": (0.39, "Sect. 6, Eq. 14"),
    "control.cg_shift_g": (9.0, "Sect. 6, Eq. 14"),
    "control.fallback_trial_deg": (10.0, "Fig. 4"),
}

#: Slider range (and the value an "auto" field takes when switched on) for fields whose
#: schema gives no bound or no default; file units.
SLIDER_HINTS: dict[str, tuple[float, float, float]] = {
    "aero.lift_slope": (0.5, 2 * math.pi, 4.77),
    "control.cg_shift_limit": (0.0, 1.0, 0.25),
    "control.free_setpoint_deg": (-45.0, 45.0, 0.0),
    "simulation.min_altitude": (-20.0, 100.0, 0.0),
    "bird.head_rise": (-0.1, 0.2, 0.03),
    "bird.shoulder_x": (-0.2, 0.3, 0.06),
    "bird.shoulder_y": (-0.1, 0.2, 0.04),
    "control.cg_shift_e": (-0.5, 1.0, 0.2),
    "control.cg_shift_f": (-0.5, 1.5, 0.39),
    "atmosphere.sea_level_temperature": (200.0, 340.0, 300.0),
    "atmosphere.gas_constant": (200.0, 400.0, 287.05),
    "initial.speed": (0.0, 40.0, 10.0),
    "simulation.duration": (0.5, 60.0, 13.0),
    "beat.frequency": (0.5, 4.0, 2.4),  # above ~4 Hz the default twist_change_time is too long
    "wind.turbulence_modes": (1, 64, 24),
    "control.max_iterations": (1, 60, 30),
    "wind.seed": (0, 100, 0),
    "start": (0.0, 30.0, 0.0),  # a phase's start and blend (keys relative to the phase)
    "blend": (0.0, 3.0, 0.6),
}
PAIR_LABELS = {"bracket_deg": ["low", "high"], "sweep_limits_deg": ["low", "high"]}
#: Plain-language labels, where the description's first words do not make one (the paper's
#: symbol goes into ``SYMBOLS``, shown beside the label as a hint, not in it).
LABELS = {
    "initial.heading": "Heading (+1: toward +X, -1: toward -X)",
    "control.model": "Control model",
    "control.search": "How the desired value is chosen (line: the paper's)",
    "control.cruise_speed": "Energy control: speed held between targets",
    "control.search_trials": "Closest search: trial values per cycle",
    "control.horizon": "Closest search: longest look-ahead",
    "bird.wing_mass_fraction": "Mass of one wing (share of the total)",
    "bird.head_mass_fraction": "Mass of the head (share of the total)",
    "beat.frequency": "Wingbeats per second",
    "beat.twist_change_time": "Time to turn the twist over (half)",
    "beat.dihedral_secondaries_init_deg": "Inner wing: mid-beat up-angle",
    "beat.dihedral_primaries_init_deg": "Outer wing: mid-beat up-angle",
    "beat.sweep_secondaries_init_deg": "Inner wing: mid-beat sweep",
    "beat.sweep_primaries_init_deg": "Outer wing: mid-beat sweep",
    "beat.flap_amplitude_secondaries_deg": "Inner wing: flapping swing",
    "beat.flap_amplitude_primaries_deg": "Outer wing: flapping swing",
    "beat.sweep_amplitude_secondaries_deg": "Inner wing: forward-back swing",
    "beat.sweep_amplitude_primaries_deg": "Outer wing: forward-back swing",
    "beat.flap_lag_phase_deg": "Inner wing: lag of the sweep behind the flap",
    "beat.lag_phase_primaries_deg": "Outer wing: lag behind the inner wing",
    "control.body_angle_deg": "Body angle over time (keyframes)",
    "control.moment_kp": "Proportional gain",
    "control.moment_kd": "Derivative gain",
    "control.sweep_kp": "Proportional gain",
    "control.sweep_kd": "Derivative gain",
    "control.cg_shift_e": "Centre-of-mass shift: constant term",
    "control.cg_shift_f": "Centre-of-mass shift: second term",
    "control.cg_shift_g": "Centre-of-mass shift: speed scale",
    "control.cg_shift_limit": "Centre-of-mass shift: largest shift",
    "control.sweep_limits_deg": "Sweep stops (low, high)",
    "control.path_limit_deg": "Desired body angle: at most this far from the path",
    "control.free_setpoint_deg": "Desired value after the last target (hold)",
    "control.bracket_deg": "Range searched for the desired value",
    "control.fallback_trial_deg": "Fallback: trial values +- this",
    "name": "Name",
    "description": "Description",
    "wing.mean_chord": "Mean wing depth (chord)",
    "wing.taper_secondaries": "Inner wing: taper (wrist / root depth)",
    "wing.taper_primaries": "Outer wing: taper (tip / wrist depth)",
    "wing.semispan_secondaries": "Inner wing (secondaries): span",
    "wing.semispan_primaries": "Outer wing (primaries): span",
    "wing.sections_secondaries": "Inner wing: strips computed",
    "wing.sections_primaries": "Outer wing: strips computed",
    "aero.lift_slope": "Lift gained per angle of attack",
    "aero.zero_lift_angle_deg": "Angle of attack with no lift",
    "aero.profile_drag": "Skin and shape drag coefficient",
    "aero.span_efficiency": "Span efficiency",
    "initial.climb_angle_deg": "Climb angle of the path",
    "initial.body_angle_deg": "Body angle to the horizontal",
    "atmosphere.polytropic_exponent": "Polytropic exponent",
    "mode": "What the wings do",
    "profile_drag": "Skin and shape drag coefficient in this phase",
    "blend": "Time to blend into this phase",
}
#: The paper's symbols (shown as a hint beside the plain label).
SYMBOLS = {
    "beat.frequency": "f",
    "beat.downstroke_fraction": "3P/5 of P",
    "beat.twist_change_time": "\u03b5_P",
    "beat.dihedral_secondaries_init_deg": "\u03b2_si",
    "beat.dihedral_primaries_init_deg": "\u03b2_pi",
    "beat.sweep_secondaries_init_deg": "\u03b6_si",
    "beat.sweep_primaries_init_deg": "\u03b6_pi",
    "beat.flap_amplitude_secondaries_deg": "A_\u03b2s",
    "beat.flap_amplitude_primaries_deg": "A_\u03b2p",
    "beat.sweep_amplitude_secondaries_deg": "A_\u03b6s",
    "beat.sweep_amplitude_primaries_deg": "A_\u03b6p",
    "beat.flap_lag_phase_deg": "\u03c6",
    "beat.lag_phase_primaries_deg": "\u03c6_sp",
    "beat.twist_secondaries_down_deg": "\u0398_s, down",
    "beat.twist_secondaries_up_deg": "\u0398_s, up",
    "beat.twist_primaries_down_deg": "\u0398_p, down",
    "beat.twist_primaries_up_deg": "\u0398_p, up",
    "wing.taper_secondaries": "\u03bb_s",
    "wing.taper_primaries": "\u03bb_p",
    "control.moment_kp": "k_p/I",
    "control.moment_kd": "k_d/I",
    "control.sweep_kp": "k_p",
    "control.sweep_kd": "k_d",
    "control.cg_shift_e": "E, Eq. 14",
    "control.cg_shift_f": "F, Eq. 14",
    "control.cg_shift_g": "G, Eq. 14",
    "control.cg_shift_limit": "L, Eq. 14",
    "aero.lift_slope": "\u03c3",
    "aero.zero_lift_angle_deg": "\u03b1_0",
    "aero.profile_drag": "C_d0",
    "aero.span_efficiency": "e",
    "initial.climb_angle_deg": "\u03bd",
    "initial.body_angle_deg": "\u03d1",
    "atmosphere.polytropic_exponent": "n",
    "profile_drag": "C_d0",
}
_SEARCHING = ["moment", "sweep"]
#: Controls that matter only for some control models (or search methods); the page shows a
#: control only while the scenario's values match (a hidden value is kept, not dropped).
SHOW_WHEN: dict[str, dict[str, list[str]]] = {
    "control.body_angle_deg": {"control.model": ["handcrafted"]},
    "control.moment_kp": {"control.model": ["moment"]},
    "control.moment_kd": {"control.model": ["moment"]},
    "control.sweep_kp": {"control.model": ["sweep"]},
    "control.sweep_kd": {"control.model": ["sweep"]},
    "control.cg_shift_e": {"control.model": ["sweep"]},
    "control.cg_shift_f": {"control.model": ["sweep"]},
    "control.cg_shift_g": {"control.model": ["sweep"]},
    "control.cg_shift_limit": {"control.model": ["sweep"]},
    "control.sweep_limits_deg": {"control.model": ["sweep"]},
    **{
        f"control.{k}": {"control.model": _SEARCHING}
        for k in ("search", "after_last_target", "give_up_elevation_deg", "on_miss")
    },
    "control.free_setpoint_deg": {"control.model": _SEARCHING},
    # The searches (line, closest) re-choose every cycle over a bracket; energy control is a
    # feedback four times a wingbeat, holding a cruise speed.
    **{
        f"control.{k}": {"control.model": _SEARCHING, "control.search": ["line", "closest"]}
        for k in ("cycle_time", "bracket_deg")
    },
    "control.path_limit_deg": {"control.model": ["moment"], "control.search": ["line", "closest"]},
    "control.fallback_trial_deg": {"control.model": _SEARCHING, "control.search": ["line"]},
    "control.cruise_speed": {"control.model": _SEARCHING, "control.search": ["energy"]},
    "control.search_trials": {"control.model": _SEARCHING, "control.search": ["closest"]},
    "control.horizon": {"control.model": _SEARCHING, "control.search": ["closest"]},
    "control.tolerance": {"control.model": _SEARCHING, "control.search": ["line"]},
    "control.max_iterations": {"control.model": _SEARCHING, "control.search": ["line"]},
}
#: Longest label; the full description is the control's tooltip.
LABEL_CHARS = 48
_SKIP = {"targets", "phases"}


def _deg(v: Any) -> Any:
    """Radians -> degrees as ``scenario.to_dict`` does, rounded off its float noise."""
    if isinstance(v, bool) or v is None:
        return v
    if isinstance(v, int | float):
        return _round(v * RAD2DEG)
    if isinstance(v, list | tuple):
        return [_deg(x) for x in v]
    return v


def _label(description: str) -> str:
    """The description's first clause, cut at a word near ``LABEL_CHARS``."""
    text = description.split(";")[0].split(" (")[0].strip()
    if len(text) <= LABEL_CHARS:
        return text
    return text[:LABEL_CHARS].rsplit(" ", 1)[0] + " ..."


def _round(v: float) -> float:
    return float(f"{v:.10g}")


def _resolve(prop: dict[str, Any], defs: dict[str, Any]) -> tuple[dict[str, Any], bool]:
    """The property's own schema (following ``$ref``, dropping a ``null`` branch) and whether
    ``None`` is allowed."""
    optional = False
    if "anyOf" in prop:
        branches = [b for b in prop["anyOf"] if b.get("type") != "null"]
        optional = len(branches) < len(prop["anyOf"])
        if len(branches) == 1:
            prop = {**{k: v for k, v in prop.items() if k != "anyOf"}, **branches[0]}
    if "$ref" in prop:
        name = prop["$ref"].rsplit("/", 1)[-1]
        prop = {**defs[name], **{k: v for k, v in prop.items() if k != "$ref"}}
    return prop, optional


def _nice_step(span: float) -> float:
    raw = span / 400.0
    if raw <= 0 or not math.isfinite(raw):
        return 0.01
    mag = 10 ** math.floor(math.log10(raw))
    for m in (1, 2, 5, 10):
        if raw <= m * mag:
            return _round(m * mag)
    return _round(10 * mag)


def _allowed(lo: float | None, hi: float | None, xlo: bool, xhi: bool) -> str:
    parts = []
    if lo is not None:
        parts.append(f"{'>' if xlo else '>='} {lo:.6g}")
    if hi is not None:
        parts.append(f"{'<' if xhi else '<='} {hi:.6g}")
    return " and ".join(parts)


def _slider(
    key: str, lo: float | None, hi: float | None, default: Any, integer: bool
) -> tuple[float, float]:
    if key in SLIDER_HINTS:
        a, b, _ = SLIDER_HINTS[key]
        return float(max(a, lo) if lo is not None else a), float(
            min(b, hi) if hi is not None else b
        )
    d = float(default) if isinstance(default, int | float) and not isinstance(default, bool) else 0
    scale = abs(d) if d != 0 else 1.0
    a = lo if lo is not None else (0.0 if d > 0 else d - 2 * scale)
    b = hi if hi is not None else max(d * 3 if d > 0 else d + 2 * scale, a + scale)
    if hi is not None and lo is not None and lo >= 0 and d > 0 and hi > 20 * d and not integer:
        b = max(4 * d, lo + scale)  # a bound far beyond any use: keep the slider usable
    return float(a), float(b)


def _spec(
    key: str, name: str, prop: dict[str, Any], defs: dict[str, Any], paper: dict[str, Any]
) -> ControlSpec | None:
    prop, optional = _resolve(prop, defs)
    unit = prop.get("unit", "") or ""
    is_angle = unit == "rad"
    file_name = f"{name}_deg" if is_angle else name
    file_key = f"{key}_deg" if is_angle else key
    shown_unit = "deg" if is_angle else ("" if unit == "1" else unit)
    conv = _deg if is_angle else (lambda v: v)
    default = conv(prop.get("default"))
    description = prop.get("description") or prop.get("title") or name
    label = LABELS.get(file_key) or _label(description)
    typ = prop.get("type")
    common: dict[str, Any] = {
        "key": file_key,
        "label": label,
        "description": description,
        "unit": shown_unit,
        "default": default,
        "optional": optional,
        "symbol": SYMBOLS.get(file_key),
        "show_when": SHOW_WHEN.get(file_key, {}),
    }
    if file_key in paper:
        common["paper"], common["paper_source"] = paper[file_key]
    if "enum" in prop or "const" in prop:
        choices = prop.get("enum", [prop.get("const")])
        return ControlSpec(
            kind="choice", choices=choices, allowed=" | ".join(map(str, choices)), **common
        )
    if typ == "boolean":
        return ControlSpec(kind="boolean", allowed="true | false", **common)
    if typ == "string":
        return ControlSpec(kind="text", allowed="text", **common)
    if typ == "array":
        items = prop.get("items", {})
        if "prefixItems" in prop:
            labels = PAIR_LABELS.get(file_name, ["X", "Y"])
            return ControlSpec(kind="pair", labels=labels, allowed="two numbers", **common)
        if "prefixItems" in items:
            return ControlSpec(
                kind="keyframes",
                labels=["t (s)", f"value ({shown_unit})"],
                allowed="(t, value) rows, t strictly increasing",
                **common,
            )
        return None
    if typ in ("number", "integer"):
        integer = typ == "integer"
        lo = prop.get("minimum", prop.get("exclusiveMinimum"))
        hi = prop.get("maximum", prop.get("exclusiveMaximum"))
        xlo, xhi = "exclusiveMinimum" in prop, "exclusiveMaximum" in prop
        lo, hi = conv(lo), conv(hi)
        smin, smax = _slider(file_key, lo, hi, default, integer)
        if file_key in SLIDER_HINTS and default is None:
            common["default"] = None
        return ControlSpec(
            kind="integer" if integer else "number",
            allowed=_allowed(lo, hi, xlo, xhi)
            + (f" {shown_unit}" if shown_unit and (lo is not None or hi is not None) else ""),
            minimum=lo,
            maximum=hi,
            exclusive_minimum=xlo,
            exclusive_maximum=xhi,
            slider_min=smin,
            slider_max=smax,
            step=1.0 if integer else _nice_step(smax - smin),
            **common,
        )
    return None


def _walk(
    model: dict[str, Any], prefix: str, defs: dict[str, Any], paper: dict[str, Any]
) -> list[ControlSpec]:
    out: list[ControlSpec] = []
    nested: list[tuple[str, dict[str, Any]]] = []
    for name, prop in model.get("properties", {}).items():
        key = f"{prefix}.{name}" if prefix else name
        resolved, _ = _resolve(prop, defs)
        if resolved.get("type") == "object" and "properties" in resolved:
            nested.append((key, resolved))
            continue
        spec = _spec(key, name, prop, defs, paper)
        if spec is not None:
            out.append(spec)
    for key, sub in nested:  # sub-tables after the section's own fields
        out.extend(_walk(sub, key, defs, paper))
    return out


def _paper() -> dict[str, tuple[Any, str]]:
    """PAPER plus the aerodynamic switches of ``Aero.paper()`` that differ from the defaults."""
    out = dict(PAPER)
    ours, theirs = Aero().model_dump(), Aero.paper().model_dump()
    for name, value in theirs.items():
        if ours[name] != value:
            out[f"aero.{name}"] = (value, "the paper's model (Aero.paper())")
    return out


def groups() -> list[ControlGroup]:
    schema = Scenario.model_json_schema()
    defs = schema.get("$defs", {})
    paper = _paper()
    out = [
        ControlGroup(
            id="scenario",
            title="Scenario",
            description="Name and description",
            controls=[
                c
                for c in (
                    _spec(n, n, schema["properties"][n], defs, paper)
                    for n in ("name", "description")
                )
                if c is not None
            ],
        )
    ]
    for section, title in GROUPS:
        prop, _ = _resolve(schema["properties"][section], defs)
        out.append(
            ControlGroup(
                id=section,
                title=title,
                description=(prop.get("description") or "").split("\n")[0],
                controls=_walk(prop, section, defs, paper),
            )
        )
    known = {s for s, _ in GROUPS} | _SKIP | {"name", "description"}
    for section in schema["properties"]:  # a section added to the model later still shows
        if section not in known:
            prop, _ = _resolve(schema["properties"][section], defs)
            if prop.get("type") == "object":
                out.append(
                    ControlGroup(
                        id=section,
                        title=section.replace("_", " ").capitalize(),
                        description=(prop.get("description") or "").split("\n")[0],
                        controls=_walk(prop, section, defs, paper),
                    )
                )
    return out


def phase_controls() -> tuple[list[ControlSpec], list[ControlSpec]]:
    """Controls of one ``[[phases]]`` entry and of its optional ``pose`` table (keys relative
    to the phase)."""
    schema = Scenario.model_json_schema()
    defs = schema["$defs"]
    phase = defs["Phase"]
    own = [
        s
        for n, p in phase["properties"].items()
        if n != "pose" and (s := _spec(n, n, p, defs, {})) is not None
    ]
    pose, _ = _resolve(phase["properties"]["pose"], defs)
    return own, _walk(pose, "pose", defs, {})


def mode_poses() -> dict[str, dict[str, float]]:
    """The held wing pose of each phase mode, file form (docs/model.md, O6)."""
    return {
        mode: {f"{k}_deg": _deg(v) for k, v in pose.model_dump().items()}
        for mode, (pose, _) in MODE_DEFAULTS.items()
    }


def all_keys() -> set[str]:
    """Every file-form key the panel has a control for."""
    return {c.key for g in groups() for c in g.controls}


def default_searches() -> dict[str, str]:
    """The search of each control model when the file names none (``Control``'s own rule, so
    the page never keeps a copy of it)."""
    models = get_args(Control.model_fields["model"].annotation)
    rule = getattr(Control, "_default_search")  # noqa: B009 (a pydantic validator: typed as a proxy)
    return {str(m): str(rule({"model": m})["search"]) for m in models}
