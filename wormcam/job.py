"""The job file: a TOML description of a worm gear set and its machines.

The schema below is the single source of truth for every key: its type, unit,
default and meaning.  :func:`load_job` resolves a file against it (unknown keys
are errors naming the file, section and key), :func:`schema_markdown` documents
it for the README.  Values stay in the units their names say (``_mm``, ``_deg``);
the model converts to radians itself.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from .errors import ConfigError

DEFAULT_JOB_NAME = "paper-m8-z1-z30.toml"

#: agreement required between a given base diameter and the one implied by the
#: normal pressure angle.  The paper rounds the base diameter to 0.01 mm
#: (21.10 for 21.093 from 20 deg), so two-decimal drawing values must pass.
BASE_DIAMETER_AGREEMENT_MM = 0.01


@dataclass(frozen=True)
class Key:
    """One job-file key: name, accepted Python types, default (None = required), unit, meaning."""

    name: str
    kind: tuple[type, ...]
    default: Any
    unit: str
    doc: str
    choices: tuple[str, ...] = ()


REQUIRED = object()
OPTIONAL = None

_NUM = (int, float)

SCHEMA: dict[str, tuple[Key, ...]] = {
    "job": (
        Key("name", (str,), "", "", "free text naming the job; printed in headers and reports"),
    ),
    "worm": (
        Key("axial_module_mm", _NUM, REQUIRED, "mm", "axial module m of the worm (= transverse module of the wheel)"),
        Key("threads", (int,), REQUIRED, "", "number of threads (starts) z1, a positive integer"),
        Key("hand", (str,), "right", "", "hand of the thread", ("right", "left")),
        Key("pitch_diameter_mm", _NUM, REQUIRED, "mm", "pitch (reference) diameter d1"),
        Key("addendum_diameter_mm", _NUM, REQUIRED, "mm", "tip diameter da1"),
        Key("dedendum_diameter_mm", _NUM, REQUIRED, "mm", "root diameter df1; the cutters' tips reach it"),
        Key("normal_pressure_angle_deg", _NUM, OPTIONAL, "deg", "normal pressure angle at the pitch cylinder; gives the base diameter"),
        Key("base_diameter_mm", _NUM, OPTIONAL, "mm", "base cylinder diameter db; used as given when present "
            f"(must agree with the pressure angle within {BASE_DIAMETER_AGREEMENT_MM} mm if both are given)"),
        Key("thread_length_mm", _NUM, OPTIONAL, "mm", "threaded length b1; default: the engagement length "
            "2*sqrt(ra2^2-(a-ra1)^2) plus one axial pitch, rounded up to 1 mm"),
    ),
    "wheel": (
        Key("teeth", (int,), REQUIRED, "", "number of teeth z2"),
        Key("pitch_diameter_mm", _NUM, REQUIRED, "mm", "pitch diameter d2; must equal axial_module_mm * teeth"),
        Key("addendum_diameter_mm", _NUM, REQUIRED, "mm", "tip (throat) diameter da2"),
        Key("dedendum_diameter_mm", _NUM, REQUIRED, "mm", "root diameter df2"),
        Key("face_width_mm", _NUM, REQUIRED, "mm", "face width b2, centred on the worm's axial plane"),
    ),
    "hob": (
        Key("pitch_diameter_mm", _NUM, OPTIONAL, "mm", "hob pitch diameter; default: the worm's (a hob equal to the worm)"),
        Key("backlash_mm", _NUM, 0.0, "mm", "delta S0: the hob's extra axial tooth thickness; the wheel's teeth come out thinner by it"),
    ),
    "lathe": (
        Key("max_spindle_rpm", _NUM, 2000.0, "rpm", "spindle speed limit"),
        Key("cutting_speed_m_per_min", _NUM, 30.0, "m/min", "cutting speed at the worm's tip diameter for the spindle speed"),
        Key("spindle_rpm", _NUM, OPTIONAL, "rpm", "fixed spindle speed; default: from the cutting speed, capped by the limits"),
        Key("z_feed_limit_mm_per_min", _NUM, 5000.0, "mm/min", "maximum Z feed; lead x rpm must stay below it"),
        Key("z_accel_mm_per_s2", _NUM, 500.0, "mm/s^2", "Z acceleration; sets the run-in for the synchronised speed"),
        Key("x_travel_mm", _NUM, 200.0, "mm", "X travel available (diameter words up to this)"),
        Key("z_travel_mm", _NUM, 600.0, "mm", "Z travel available, centred on the worm's mid-length"),
        Key("has_y_axis", (bool,), True, "", "true: the cutter height +-rb is a programmed Y; false: set it physically"),
        Key("y_axis_up", (bool,), True, "", "true: +Y points up at the (front) tool, so the Y word is the cutter's "
            "height above centre; false: Y word = -height (right-handed axes, +X towards the tool: +Y down on a "
            "front-tool lathe)"),
        Key("infeed", (str,), "flank", "", "radial: X only; flank: along the cutter's straight edge", ("radial", "flank")),
        Key("first_depth_mm", _NUM, 1.0, "mm", "radial depth of the first pass (constant chip area from there)"),
        Key("min_depth_mm", _NUM, 0.1, "mm", "smallest radial depth of a pass before the spring passes"),
        Key("max_depth_mm", _NUM, 2.0, "mm", "deepest single pass the tool allows"),
        Key("spring_passes", (int,), 2, "", "passes at full depth with no infeed"),
        Key("clearance_mm", _NUM, 3.0, "mm", "radial clearance of the retract above the tip diameter"),
        Key("min_run_in_mm", _NUM, 5.0, "mm", "shortest run-in before the thread; longer when the acceleration needs it"),
    ),
    "hobbing": (
        Key("cross_angle_min_deg", _NUM, 45.0, "deg", "smallest cross angle the hob head swivels to"),
        Key("cross_angle_max_deg", _NUM, 135.0, "deg", "largest cross angle the hob head swivels to"),
        Key("centre_distance_min_mm", _NUM, 20.0, "mm", "smallest hob-to-table centre distance (radial axis)"),
        Key("centre_distance_max_mm", _NUM, 500.0, "mm", "largest hob-to-table centre distance"),
        Key("tangential_travel_mm", _NUM, 400.0, "mm", "travel of the hob slide along the hob axis (tangential axis)"),
        Key("max_hob_rpm", _NUM, 1000.0, "rpm", "hob spindle limit"),
        Key("max_table_rpm", _NUM, 60.0, "rpm", "table limit"),
        Key("cutting_speed_m_per_min", _NUM, 40.0, "m/min", "cutting speed at the hob tip diameter"),
        Key("radial_feed_mm_per_table_rev", _NUM, 0.2, "mm", "radial infeed per table revolution"),
        Key("tangential_feed_mm_per_table_rev", _NUM, 0.5, "mm", "tangential feed per table revolution (fly cutter)"),
        Key("infeed_feed_limit_mm_per_min", _NUM, 1000.0, "mm/min", "fastest feed of the radial (X) and tangential (Y) axes"),
        Key("approach_mm", _NUM, 5.0, "mm", "start centre distance lies this far outside full depth"),
        Key("generation_table_revs", _NUM, 2.0, "rev", "table revolutions at final depth for full generation"),
        Key("hob_direction", (str,), "cw", "", "hob spindle direction seen from the hob's drive end", ("cw", "ccw")),
        Key("ratio_word_limit", (int,), 2**31 - 1, "", "largest integer the controller takes in a ratio numerator/denominator"),
        Key("mode", (str,), "radial", "", "infeed of the main job's hobbing program", ("radial", "tangential")),
    ),
    "tca": (
        Key("flank", (str,), "right", "", "loaded wheel flank (the worm's driving flank is the opposite one)", ("right", "left")),
        Key("centre_distance_mm", _NUM, 0.0, "mm", "centre distance error dA of the assembly, |dA| <= 0.5 mm"),
        Key("shaft_angle_deg", _NUM, 0.0, "deg", "shaft angle error d(gamma) of the assembly, |d(gamma)| <= 0.5 deg"),
        Key("wheel_axial_mm", _NUM, 0.0, "mm", "wheel axial offset dz2 along the wheel axis, |dz2| <= 2 mm"),
        Key("worm_axial_mm", _NUM, 0.0, "mm", "worm axial offset dz1 along the worm axis (a pure phase of the TE), |dz1| <= 50 mm"),
        Key("steps", (int,), 200, "", "worm rotation steps over one mesh cycle (2*pi/z1), 8..5000"),
        Key("elastic_approach_mm", _NUM, 0.00632, "mm", "elastic approach of the contact ellipses (marking-compound film), 0 < value <= 0.05 mm"),
    ),
    "controller": (
        Key("machine_id", (int,), 0, "", "identity the controller must report (header.machine_id); 0: the register map's [machine] id; a push to another machine is refused unless forced"),
        Key("modbus", (str,), "127.0.0.1:502", "", "Modbus TCP HOST:PORT of the controller"),
        Key("unit_id", (int,), 1, "", "Modbus unit (device) id"),
        Key("word_order", (str,), "big", "", "order of the 16-bit words of a 32-bit value on Modbus", ("big", "little")),
        Key("rtu", (str,), "/dev/ttyUSB0:19200", "", "Modbus RTU serial line DEVICE[:BAUD] of the controller"),
        Key("parity", (str,), "E", "", "Modbus RTU parity: N none, E even (the Modbus serial default), O odd", ("N", "E", "O")),
        Key("stopbits", (int,), 1, "", "Modbus RTU stop bits (1 or 2)"),
        Key("canopen", (str,), "virtual:wormcam", "", "CANopen bus INTERFACE:CHANNEL (python-can)"),
        Key("node_id", (int,), 5, "", "CANopen node id of the controller"),
        Key("timeout_s", _NUM, 1.0, "s", "answer timeout of one request"),
        Key("retries", (int,), 2, "", "extra attempts of a request after a transport error"),
        Key("commit_timeout_s", _NUM, 5.0, "s", "how long a push waits for the new settings to become active"),
    ),
}


@dataclass(frozen=True)
class WormSpec:
    axial_module_mm: float
    threads: int
    hand: str
    pitch_diameter_mm: float
    addendum_diameter_mm: float
    dedendum_diameter_mm: float
    normal_pressure_angle_deg: float | None
    base_diameter_mm: float | None
    thread_length_mm: float | None


@dataclass(frozen=True)
class WheelSpec:
    teeth: int
    pitch_diameter_mm: float
    addendum_diameter_mm: float
    dedendum_diameter_mm: float
    face_width_mm: float


@dataclass(frozen=True)
class HobSpec:
    pitch_diameter_mm: float | None
    backlash_mm: float


@dataclass(frozen=True)
class LatheSpec:
    max_spindle_rpm: float
    cutting_speed_m_per_min: float
    spindle_rpm: float | None
    z_feed_limit_mm_per_min: float
    z_accel_mm_per_s2: float
    x_travel_mm: float
    z_travel_mm: float
    has_y_axis: bool
    infeed: str
    first_depth_mm: float
    min_depth_mm: float
    max_depth_mm: float
    spring_passes: int
    clearance_mm: float
    min_run_in_mm: float
    y_axis_up: bool = True


@dataclass(frozen=True)
class HobbingSpec:
    cross_angle_min_deg: float
    cross_angle_max_deg: float
    centre_distance_min_mm: float
    centre_distance_max_mm: float
    tangential_travel_mm: float
    max_hob_rpm: float
    max_table_rpm: float
    cutting_speed_m_per_min: float
    radial_feed_mm_per_table_rev: float
    tangential_feed_mm_per_table_rev: float
    infeed_feed_limit_mm_per_min: float
    approach_mm: float
    generation_table_revs: float
    hob_direction: str
    ratio_word_limit: int
    mode: str


@dataclass(frozen=True)
class ControllerSpec:
    machine_id: int
    modbus: str
    unit_id: int
    word_order: str
    rtu: str
    parity: str
    stopbits: int
    canopen: str
    node_id: int
    timeout_s: float
    retries: int
    commit_timeout_s: float


@dataclass(frozen=True)
class TcaSpec:
    flank: str
    centre_distance_mm: float
    shaft_angle_deg: float
    wheel_axial_mm: float
    worm_axial_mm: float
    steps: int
    elastic_approach_mm: float


@dataclass(frozen=True)
class JobSpec:
    """A resolved job file, every key present (defaults filled in)."""

    name: str
    source: str
    worm: WormSpec
    wheel: WheelSpec
    hob: HobSpec
    lathe: LatheSpec
    hobbing: HobbingSpec
    controller: ControllerSpec
    tca: TcaSpec | None = None


_SECTIONS = {"worm": WormSpec, "wheel": WheelSpec, "hob": HobSpec, "lathe": LatheSpec, "hobbing": HobbingSpec,
             "controller": ControllerSpec, "tca": TcaSpec}


def _resolve_section(source: str, section: str, table: dict) -> dict:
    keys = {k.name: k for k in SCHEMA[section]}
    if not isinstance(table, dict):
        raise ConfigError(f"{source}: [{section}] must be a table, got {type(table).__name__}")
    for name in table:
        if name not in keys:
            raise ConfigError(
                f"{source}: [{section}] unknown key '{name}' (valid keys: {', '.join(keys)})")
    out = {}
    for key in SCHEMA[section]:
        if key.name not in table:
            if key.default is REQUIRED:
                raise ConfigError(f"{source}: [{section}] missing required key '{key.name}' ({key.doc})")
            out[key.name] = key.default
            continue
        value = table[key.name]
        # bool is an int in Python: a thread count of `true` must not pass as 1
        wrong_bool = isinstance(value, bool) and bool not in key.kind
        if wrong_bool or not isinstance(value, key.kind):
            want = " or ".join(t.__name__ for t in key.kind)
            raise ConfigError(
                f"{source}: [{section}] {key.name}={value!r}: must be {want}")
        if key.choices and value not in key.choices:
            raise ConfigError(
                f"{source}: [{section}] {key.name}={value!r}: must be one of {', '.join(key.choices)}")
        if float in key.kind and not isinstance(value, bool):
            value = float(value)
            if not math.isfinite(value):
                raise ConfigError(f"{source}: [{section}] {key.name}={value!r}: must be finite")
        out[key.name] = value
    return out


def parse_job(text: str, source: str = "<job>") -> JobSpec:
    """Resolve TOML text against :data:`SCHEMA`.

    Raises
    ------
    ConfigError
        Malformed TOML, an unknown section or key, a missing required key or a
        value of the wrong type; the message names ``source``, section and key.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: malformed TOML: {exc}") from None
    for section in data:
        if section not in SCHEMA:
            raise ConfigError(
                f"{source}: unknown section [{section}] (valid sections: {', '.join(SCHEMA)})")
    for section in ("worm", "wheel"):
        if section not in data:
            raise ConfigError(f"{source}: missing section [{section}]")
    job_table = _resolve_section(source, "job", data.get("job", {}))
    parts = {name: cls(**_resolve_section(source, name, data.get(name, {})))
             for name, cls in _SECTIONS.items()}
    return JobSpec(name=job_table["name"] or Path(source).stem, source=source, **parts)


def load_job(path: str | Path | None = None) -> JobSpec:
    """Load a job file, or the embedded default (the paper's design) when ``path`` is None."""
    if path is None:
        text = resources.files("wormcam.data").joinpath(DEFAULT_JOB_NAME).read_text()
        return parse_job(text, f"<embedded {DEFAULT_JOB_NAME}>")
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read job file: {exc.strerror}") from None
    return parse_job(text, str(p))


def schema_markdown() -> str:
    """The job-file reference as a Markdown table, generated from :data:`SCHEMA`."""
    lines = []
    for section, keys in SCHEMA.items():
        lines += [f"**[{section}]**", "", "| key | type | unit | default | meaning |", "|---|---|---|---|---|"]
        for k in keys:
            default = ("required" if k.default is REQUIRED else "—" if k.default is None
                       else repr(k.default).lower() if isinstance(k.default, bool) else repr(k.default))
            kind = "/".join(sorted({"number" if t in _NUM else t.__name__ for t in k.kind}))
            doc = k.doc + (f" ({' or '.join(k.choices)})" if k.choices else "")
            lines.append(f"| `{k.name}` | {kind} | {k.unit or '—'} | {default} | {doc} |")
        lines.append("")
    return "\n".join(lines)
