"""The mapping file: which bag topics become which parts of a session (docs/bags.md).

Every key is checked: unknown keys, wrong types and impossible values are errors that name the
file, the line and the dotted key (`map.yaml:7: key 'cameras.left.topc': unknown key ...`).
"""
import math
from dataclasses import dataclass, field

from ruamel.yaml import YAML
from ruamel.yaml.error import YAMLError

from .errors import BagInputError

FORMAT = "stereocal-bag-mapping/1"
STAMPS = ("header", "receive")


@dataclass
class TopicSpec:
    topic: str
    stamp: str = "header"  # header.stamp, or the bag's receive time


@dataclass
class PositionSpec(TopicSpec):
    std_m: tuple = (0.0, 0.0, 0.0)  # north, east, down; used when the fix has no covariance


@dataclass
class AttitudeSpec(TopicSpec):
    frame: str = "ENU"  # navigation frame the orientation is given in: ENU or NED
    body: str = "FLU"  # body axes: FLU or FRD
    fields: dict = None  # roll/pitch/yaw message: {roll: path, pitch: path, yaw: path}
    units: str = "rad"


@dataclass
class TargetSpec(TopicSpec):
    name: str = ""
    size_m: tuple = None
    antenna_m: tuple = (0.0, 0.0, 0.0)
    std_m: tuple = (0.0, 0.0)  # horizontal, vertical; used when the fix has no covariance


@dataclass
class Mapping:
    path: str
    left: TopicSpec = None
    right: TopicSpec = None
    max_pair_dt_ms: float = None
    position: PositionSpec = None
    attitude: AttitudeSpec = None
    targets: list = field(default_factory=list)
    rig: str = ""
    baseline_m: float = None
    body_from_cam0: dict = None  # {t_m: [3], rpy_deg: [3]}
    image_size: tuple = None


class _Reader:
    """Typed access to the YAML tree; every failure names file, line and key."""

    def __init__(self, path):
        self.path = path

    def fail(self, node, key, what, parent=None, child=None):
        line = None
        try:
            if parent is not None and child is not None:
                line = parent.lc.key(child)[0] + 1
            elif hasattr(node, "lc"):
                line = node.lc.line + 1
        except (AttributeError, KeyError, TypeError):
            line = None
        where = f"{self.path}:{line}" if line else self.path
        raise BagInputError(f"{where}: key '{key}': {what}")

    def map(self, parent, name, key, allowed, required=()):
        node = parent[name] if parent is not None else None
        if not isinstance(node, dict):
            self.fail(node, key, "expected a map", parent, name)
        for k in node:
            if k not in allowed:
                self.fail(node, f"{key}.{k}" if key else str(k),
                          "unknown key (allowed here: " + ", ".join(sorted(allowed)) + ")", node, k)
        for k in required:
            if k not in node:
                self.fail(node, f"{key}.{k}" if key else k, "missing", parent, name)
        return node

    def text(self, node, name, key, choices=None):
        v = node[name]
        if not isinstance(v, str) or not v:
            self.fail(v, key, "expected a text value", node, name)
        if choices and v not in choices:
            self.fail(v, key, f"'{v}' is not one of " + ", ".join(choices), node, name)
        return v

    def number(self, node, name, key, positive=False, nonneg=False):
        v = node[name]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            self.fail(v, key, f"expected a finite number, got '{v}'", node, name)
        if positive and not v > 0:
            self.fail(v, key, "must be > 0", node, name)
        if nonneg and not v >= 0:
            self.fail(v, key, "must be >= 0", node, name)
        return float(v)

    def numbers(self, node, name, key, n, shape, positive=False, nonneg=False, integer=False):
        v = node[name]
        if not isinstance(v, list) or len(v) != n:
            self.fail(v, key, f"expected {shape}", node, name)
        out = []
        for i in range(n):
            x = self.number(v, i, f"{key}[{i}]", positive=positive, nonneg=nonneg)
            if integer and (not isinstance(v[i], int) or isinstance(v[i], bool)):
                self.fail(v, f"{key}[{i}]", f"expected an integer, got '{v[i]}'", node, name)
            out.append(int(x) if integer else x)
        return tuple(out)


def _topic(r, parent, entry, key, cls, extra=(), **kw):
    node = r.map(parent, entry, key, {"topic", "stamp", *extra}, required=("topic",))
    spec = cls(topic=r.text(node, "topic", key + ".topic"), **kw)
    if "stamp" in node:
        spec.stamp = r.text(node, "stamp", key + ".stamp", STAMPS)
    return spec, node


def _attitude(r, nav):
    spec, node = _topic(r, nav, "attitude", "nav.attitude", AttitudeSpec,
                        extra=("frame", "body", "fields", "units"))
    if "frame" in node:
        spec.frame = r.text(node, "frame", "nav.attitude.frame", ("ENU", "NED"))
    if "body" in node:
        spec.body = r.text(node, "body", "nav.attitude.body", ("FLU", "FRD"))
    if "units" in node:
        spec.units = r.text(node, "units", "nav.attitude.units", ("rad", "deg"))
    if "fields" in node:
        f = r.map(node, "fields", "nav.attitude.fields", {"roll", "pitch", "yaw"},
                  required=("roll", "pitch", "yaw"))
        spec.fields = {k: r.text(f, k, f"nav.attitude.fields.{k}") for k in ("roll", "pitch", "yaw")}
    return spec


def _session(r, m, root):
    s = r.map(root, "session", "session", {"rig", "baseline_m", "body_from_cam0", "image_size"})
    if "rig" in s:
        m.rig = r.text(s, "rig", "session.rig")
    if "baseline_m" in s:
        m.baseline_m = r.number(s, "baseline_m", "session.baseline_m", positive=True)
    if "image_size" in s:
        m.image_size = r.numbers(s, "image_size", "session.image_size", 2, "[width, height]",
                                 positive=True, integer=True)
    if "body_from_cam0" in s:
        b = r.map(s, "body_from_cam0", "session.body_from_cam0", {"t_m", "rpy_deg"})
        m.body_from_cam0 = {
            "t_m": r.numbers(b, "t_m", "session.body_from_cam0.t_m", 3, "[x, y, z]")
            if "t_m" in b else (0.0, 0.0, 0.0),
            "rpy_deg": r.numbers(b, "rpy_deg", "session.body_from_cam0.rpy_deg", 3,
                                 "[roll, pitch, yaw]") if "rpy_deg" in b else (0.0, 0.0, 0.0)}


def load_mapping(path):
    try:
        with open(path, "r", encoding="utf-8") as f:
            root = YAML(typ="rt").load(f)
    except FileNotFoundError:
        raise BagInputError(f"{path}: mapping file does not exist") from None
    except (OSError, UnicodeDecodeError) as e:
        raise BagInputError(f"{path}: cannot read the mapping file: {e}") from None
    except YAMLError as e:
        raise BagInputError(f"{path}: invalid YAML (duplicate or malformed key?): {e}") from None
    r = _Reader(path)
    if not isinstance(root, dict):
        raise BagInputError(f"{path}: expected a YAML map with the mapping keys (docs/bags.md)")
    top = {"format", "cameras", "max_pair_dt_ms", "nav", "targets", "session"}
    r.map({"": root}, "", "", top, required=("format", "cameras"))
    if root["format"] != FORMAT:
        r.fail(root["format"], "format", f"must be {FORMAT}", root, "format")
    m = Mapping(path=path)
    cams = r.map(root, "cameras", "cameras", {"left", "right"}, required=("left", "right"))
    m.left, _ = _topic(r, cams, "left", "cameras.left", TopicSpec)
    m.right, _ = _topic(r, cams, "right", "cameras.right", TopicSpec)
    if m.left.topic == m.right.topic:
        r.fail(cams, "cameras.right.topic", "is the same topic as cameras.left.topic", root, "cameras")
    if "max_pair_dt_ms" in root:
        m.max_pair_dt_ms = r.number(root, "max_pair_dt_ms", "max_pair_dt_ms", nonneg=True)
    if "nav" in root:
        nav = r.map(root, "nav", "nav", {"position", "attitude"}, required=("position", "attitude"))
        m.position, pnode = _topic(r, nav, "position", "nav.position", PositionSpec, extra=("std_m",))
        if "std_m" in pnode:
            m.position.std_m = r.numbers(pnode, "std_m", "nav.position.std_m", 3,
                                         "[north, east, down] in metres", nonneg=True)
        m.attitude = _attitude(r, nav)
    if "targets" in root:
        tnode = root["targets"]
        if not isinstance(tnode, dict):
            r.fail(tnode, "targets", "expected a map {target0: {topic: ...}, ...}", root, "targets")
        for name in tnode:
            key = f"targets.{name}"
            if not (isinstance(name, str) and name.startswith("target") and name[6:].isdigit()
                    and 1 <= len(name) - 6 <= 6):
                r.fail(tnode, key, "name must be target0, target1, ...", tnode, name)
            spec, node = _topic(r, tnode, name, key, TargetSpec,
                                extra=("size_m", "antenna_m", "std_m"), name=name)
            if "size_m" in node:
                spec.size_m = r.numbers(node, "size_m", key + ".size_m", 3, "[length, width, height]",
                                        positive=True)
            if "antenna_m" in node:
                spec.antenna_m = r.numbers(node, "antenna_m", key + ".antenna_m", 3, "[x, y, z]")
            if "std_m" in node:
                spec.std_m = r.numbers(node, "std_m", key + ".std_m", 2, "[horizontal, vertical]",
                                       nonneg=True)
            m.targets.append(spec)
    if "session" in root:
        _session(r, m, root)
    return m


def all_topics(m):
    """(role, TopicSpec) for every mapped topic, in a fixed order."""
    out = [("cam0", m.left), ("cam1", m.right)]
    if m.position:
        out += [("nav0_position", m.position), ("nav0_attitude", m.attitude)]
    out += [(t.name, t) for t in m.targets]
    return out
