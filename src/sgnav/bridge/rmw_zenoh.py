"""ROS 2's own Zenoh middleware, as rmw_zenoh_cpp 0.2.4 and later (ROS 2 Jazzy) speaks it on the wire:
the data key of a topic, the type hash in it (RIHS01, REP 2011), the 33-byte attachment every sample
carries, and the liveliness tokens that announce a node and its publishers and subscribers.

- data key ``<domain>/<topic without its slashes at the ends>/<pkg>::msg::dds_::<Type>_/RIHS01_<64 hex>``;
- attachment: int64 LE sequence number (from 1), int64 LE source timestamp (ns since the epoch), the
  GID's length as one octet (16) and the 16-octet GID: what zenoh-cpp's serializer writes for an
  ``(int64, int64, vector<uint8>)``; rmw_zenoh drops a sample without one;
- liveliness ``@ros2_lv/<domain>/<zid>/<nid>/<id>/<NN|MP|MS|SS|SC>/<enclave>/<namespace>/<node>`` and,
  for a publisher or subscriber, ``/<topic>/<type>/<type hash>/<qos>``, each name with ``/`` mangled to
  ``%`` (an empty one is ``%``).

The type hash is computed here from the message definitions (rosbags' Humble store), as REP 2011 and
rosidl_generator_type_description specify, not taken from a table; tests check it against the hashes
ROS 2 publishes.
"""

from __future__ import annotations

import hashlib
import json
import re
import struct
import time
from dataclasses import dataclass

import zenoh
from rosbags.typesys import Stores, get_typestore

from sgnav.bridge.messages import Rejected
from sgnav.bridge.node import control_publisher

_TS = get_typestore(Stores.ROS2_HUMBLE)

FIELD_TYPE_IDS = {
    "nested": 1,
    "int8": 2,
    "uint8": 3,
    "int16": 4,
    "uint16": 5,
    "int32": 6,
    "uint32": 7,
    "int64": 8,
    "uint64": 9,
    "float32": 10,
    "float64": 11,
    "bool": 15,
    "byte": 16,
    "char": 3,  # rosidl_adapter maps a .msg char to IDL uint8
    "string": 17,
    "wstring": 18,
    "bounded_string": 21,
    "bounded_wstring": 22,
}
"""type_description_interfaces/msg/FieldType ids of the .msg base types."""
ARRAY, BOUNDED_SEQUENCE, UNBOUNDED_SEQUENCE = 48, 96, 144
"""What a fixed array, a bounded and an unbounded sequence add to their element's type id."""
GID_SIZE = 16
ATTACHMENT_SIZE = 8 + 8 + 1 + GID_SIZE
ADMIN_SPACE = "@ros2_lv"
ENTITY_KINDS = ("NN", "MP", "MS", "SS", "SC")
"""Node, message publisher, message subscription, service server, service client."""

_FIELD = re.compile(r"(?P<type>[A-Za-z0-9_/]+)(?:<=(?P<strcap>\d+))?(?P<array>\[(?:<=)?\d*\])?\s+(?P<name>\w+)")


def _sections(ros_type: str) -> dict[str, list[str]]:
    """The definition of ``ros_type`` and of every type it uses: full name -> its field lines."""
    text, _ = _TS.generate_msgdef(ros_type, ros_version=2)
    sections: dict[str, list[str]] = {ros_type: []}
    current = ros_type
    for line in text.splitlines():
        if line.startswith("====="):
            continue
        if line.startswith("MSG: "):
            pkg, name = line[5:].strip().split("/")
            current = f"{pkg}/msg/{name}"
            sections[current] = []
            continue
        sections[current].append(line)
    return sections


def _field(line: str, package: str) -> dict | None:
    """One field of a .msg line (None for a comment, a blank line or a constant)."""
    code = line.split("#", 1)[0].strip()
    m = _FIELD.match(code)
    if not code or m is None or "=" in code[m.end() :].split(" ", 1)[0]:
        return None
    base, array = m["type"], m["array"]
    nested, string_capacity = "", int(m["strcap"] or 0)
    if base in ("string", "wstring") and string_capacity:
        tid = FIELD_TYPE_IDS[f"bounded_{base}"]
    elif base in FIELD_TYPE_IDS:
        tid = FIELD_TYPE_IDS[base]
    else:
        pkg, name = base.split("/") if "/" in base else (package, base)
        nested, tid = f"{pkg}/msg/{name}", FIELD_TYPE_IDS["nested"]
    capacity = 0
    if array is not None:
        size = array.strip("[]").removeprefix("<=")
        if array.startswith("[<="):
            tid, capacity = tid + BOUNDED_SEQUENCE, int(size)
        elif size:
            tid, capacity = tid + ARRAY, int(size)
        else:
            tid += UNBOUNDED_SEQUENCE
    kind = {"type_id": tid, "capacity": capacity, "string_capacity": string_capacity, "nested_type_name": nested}
    return {"name": m["name"], "type": kind}


def type_description(ros_type: str) -> dict:
    """REP 2011's hashable type description of ``ros_type`` (``pkg/msg/Type``): its fields and, sorted by
    name, every type it refers to; default values are not part of it."""
    sections = _sections(ros_type)

    def describe(name: str) -> dict:
        package = name.split("/")[0]
        fields = [f for f in (_field(line, package) for line in sections[name]) if f is not None]
        if not fields:  # rosidl gives an empty message this placeholder member
            fields = [_field("uint8 structure_needs_at_least_one_member", package)]
        return {"type_name": name, "fields": fields}

    return {
        "type_description": describe(ros_type),
        "referenced_type_descriptions": [describe(n) for n in sorted(sections) if n != ros_type],
    }


def type_hash(ros_type: str) -> str:
    """``RIHS01_`` and the SHA-256 of :func:`type_description` as JSON (Python's default separators, the
    form rosidl_generator_type_description hashes)."""
    return "RIHS01_" + hashlib.sha256(json.dumps(type_description(ros_type)).encode()).hexdigest()


def dds_type_name(ros_type: str) -> str:
    """``geometry_msgs/msg/Twist`` -> ``geometry_msgs::msg::dds_::Twist_`` (the name rmw_zenoh keys carry)."""
    pkg, kind, name = ros_type.split("/")
    return f"{pkg}::{kind}::dds_::{name}_"


def data_key(domain: int, topic: str, ros_type: str) -> str:
    """The key expression of ``topic`` (a ROS name such as ``/robot/cmd_vel``) in ``domain``."""
    if not 0 <= domain <= 232:
        raise ValueError(f"ROS domain id must be 0 .. 232, got {domain}")
    name = topic.strip("/")
    if not name or "//" in name:
        raise ValueError(f"not a ROS topic name: {topic!r}")
    return f"{domain}/{name}/{dds_type_name(ros_type)}/{type_hash(ros_type)}"


@dataclass(frozen=True)
class Attachment:
    """The attachment of an rmw_zenoh sample: ``sequence`` number (from 1, per publisher), source
    ``timestamp`` (ns since the epoch) and the publisher's ``gid`` (16 octets)."""

    sequence: int
    timestamp: int
    gid: bytes

    def encode(self) -> bytes:
        if len(self.gid) != GID_SIZE:
            raise ValueError(f"a GID has {GID_SIZE} octets, got {len(self.gid)}")
        return struct.pack("<qqB", self.sequence, self.timestamp, GID_SIZE) + bytes(self.gid)


def decode_attachment(raw: bytes | None) -> Attachment:
    """The attachment of a received sample; Rejected (``attachment``) when it is missing, of another size,
    announces another GID length, or has a sequence number below 1 or a negative timestamp."""
    if raw is None:
        raise Rejected("attachment", "no attachment (rmw_zenoh drops such a sample)")
    raw = bytes(raw)
    if len(raw) != ATTACHMENT_SIZE:
        raise Rejected("attachment", f"{len(raw)} octets, expected {ATTACHMENT_SIZE}")
    sequence, timestamp, gid_size = struct.unpack_from("<qqB", raw)
    if gid_size != GID_SIZE:
        raise Rejected("attachment", f"GID length {gid_size}, expected {GID_SIZE}")
    if sequence < 1 or timestamp < 0:
        raise Rejected("attachment", f"sequence number {sequence}, timestamp {timestamp}")
    return Attachment(sequence, timestamp, raw[17:])


def mangle(name: str) -> str:
    """A name as one key chunk: every ``/`` as ``%``, an empty name as ``%``."""
    return name.replace("/", "%") if name else "%"


def qos_keyexpr(
    reliability: int | None = None,
    durability: int | None = None,
    history: int | None = None,
    depth: int | None = None,
) -> str:
    """The QoS chunk of an entity's token: ``rel:dur:hist,depth:dl_s,dl_ns:ls_s,ls_ns:lv,lv_s,lv_ns``
    with each field empty where it is the default (None here; deadline, lifespan and liveliness always)."""

    def f(v: int | None) -> str:
        return "" if v is None else str(v)

    return f"{f(reliability)}:{f(durability)}:{f(history)},{f(depth)}:,:,:,,"


def node_token(domain: int, zid: str, nid: int, namespace: str, node: str, enclave: str = "") -> str:
    """The liveliness token of a node (``nid`` its id within the session ``zid``)."""
    return f"{ADMIN_SPACE}/{domain}/{zid}/{nid}/{nid}/NN/{mangle(enclave)}/{mangle(namespace)}/{mangle(node)}"


def entity_token(
    domain: int,
    zid: str,
    nid: int,
    eid: int,
    kind: str,
    namespace: str,
    node: str,
    topic: str,
    ros_type: str,
    qos: str = qos_keyexpr(),
    enclave: str = "",
) -> str:
    """The liveliness token of a publisher (``MP``) or subscriber (``MS``) ``eid`` of node ``nid``."""
    if kind not in ENTITY_KINDS[1:]:
        raise ValueError(f"entity kind must be one of {', '.join(ENTITY_KINDS[1:])}, got {kind!r}")
    base = node_token(domain, zid, nid, namespace, node, enclave).replace(f"/{nid}/NN/", f"/{eid}/{kind}/", 1)
    return f"{base}/{mangle(topic)}/{mangle(dds_type_name(ros_type))}/{mangle(type_hash(ros_type))}/{qos}"


def gid_of(token: str) -> bytes:
    """A publisher's 16-octet GID from its liveliness token (rmw_zenoh hashes the token with XXH3-128;
    any stable 16 octets serve, since subscribers only tell publishers apart by it)."""
    return hashlib.sha256(token.encode()).digest()[:GID_SIZE]


class RmwPublisher:
    """A Zenoh publisher that rmw_zenoh nodes accept as one of their own: the typed data key, the
    attachment on every sample, and the liveliness tokens of its node and of itself (the ROS graph
    sees ``node`` publishing ``topic``)."""

    def __init__(
        self, session: zenoh.Session, domain: int, topic: str, ros_type: str, node: str, namespace: str = ""
    ) -> None:
        zid = str(session.zid())
        self.key = data_key(domain, topic, ros_type)
        self.pub = control_publisher(session, self.key, ros_type)
        node_key = node_token(domain, zid, 0, namespace, node)
        pub_key = entity_token(domain, zid, 0, 1, "MP", namespace, node, topic, ros_type)
        self.tokens = [session.liveliness().declare_token(k) for k in (node_key, pub_key)]
        self.token_keys = (node_key, pub_key)
        self.gid = gid_of(pub_key)
        self.sequence = 0

    def put(self, payload: bytes) -> None:
        self.sequence += 1
        attachment = Attachment(self.sequence, time.time_ns(), self.gid).encode()
        self.pub.put(payload, attachment=attachment)

    def undeclare(self) -> None:
        for token in self.tokens:
            token.undeclare()
        self.pub.undeclare()


def declare_subscriber_tokens(
    session: zenoh.Session, domain: int, topics: list[str], ros_type: str, node: str, namespace: str = ""
) -> list[zenoh.LivelinessToken]:
    """The liveliness tokens of a node that subscribes to ``topics`` (one ``MS`` entity each), so the
    ROS graph (``ros2 topic info``) sees it as rmw_zenoh's subscribers are seen."""
    zid = str(session.zid())
    keys = [node_token(domain, zid, 0, namespace, node)]
    keys += [entity_token(domain, zid, 0, i + 1, "MS", namespace, node, t, ros_type) for i, t in enumerate(topics)]
    return [session.liveliness().declare_token(k) for k in keys]


def sample_attachment(sample: zenoh.Sample) -> Attachment:
    """The attachment of an rmw_zenoh sample; Rejected (``attachment``) as :func:`decode_attachment`."""
    return decode_attachment(None if sample.attachment is None else sample.attachment.to_bytes())
