"""Who may do what on a fleet secured by mutual TLS: the identity (a certificate's common name) of each
role, and the router's access-control list over them.

The list is enforced at the router, with every node a client of it: Zenoh's access control filters each
link by the identity of the node directly at its other end, so only the router sees every node's own
certificate (behind it, a car would see only the router's). Puts from a node are filtered as they come
in (ingress); everything the router forwards goes out to everyone (egress), so every identity may read
every state, command and e-stop.

- ``sgnav/<car>/cmd_vel``, ``sgnav/<car>/subgoal`` and ``sgnav/<car>/attention``: the commander only (the
  policy nodes);
- ``sgnav/<node>/status`` (a node's health): that node's identity only, so no node can report for
  another: the commander for the cars' decision makers (``sgnav/<car>/status``), a car's driver for
  ``sgnav/<car>_driver/status``, the state sources for ``world`` and ``mocap``, the ground station for
  ``gcs`` and ``recorder``;
- ``sgnav/<car>/state``: the state sources only (the world in SIL, the motion capture on a real fleet);
- ``sgnav/estop`` and ``sgnav/<car>/estop`` (true engages, false releases): the ground station only;
- ``sgnav/engage_estop`` and ``sgnav/<car>/engage_estop`` (engage only; a false there is refused by the
  receivers): every authenticated node;
- subscriptions anywhere, liveliness tokens on ``sgnav/**`` and rmw_zenoh's ``@ros2_lv/**``: every
  authenticated node;
- a car's ROS 2 ``cmd_vel`` (``driver.ros2.key``): that car's driver only; the motion capture's poses
  (``mocap.pose_key``): the state sources.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

from sgnav.bridge.messages import check_car_id

COMMANDER = "commander"
GROUND_STATION = "gcs"
ROUTER = "router"
STATE_SOURCES = ("world", "mocap")
ROLE_IDENTITIES = {
    "router": ROUTER,
    "robot": COMMANDER,
    "orca": COMMANDER,
    "world": "world",
    "mocap": "mocap",
    "recorder": GROUND_STATION,
    "gcs": GROUND_STATION,
    "estop": GROUND_STATION,
}
"""The certificate each role presents; a car's driver presents its car's own (``car_id``)."""


def role_identity(role: str, car_id: str) -> str:
    """The common name a node of ``role`` (for ``car_id``) presents."""
    if role == "driver":
        return check_car_id(car_id)
    if role not in ROLE_IDENTITIES:
        raise ValueError(f"role {role!r} opens no session of its own; expected one of {', '.join(ROLE_IDENTITIES)}")
    return ROLE_IDENTITIES[role]


def fleet_identities(cars: list[str]) -> list[str]:
    """Every identity a fleet of ``cars`` needs: the roles' and one per car (its driver)."""
    return [*dict.fromkeys(ROLE_IDENTITIES.values()), *cars]


def _rule(rule_id: str, messages: list[str], keys: list[str], flow: str) -> dict:
    return {"id": rule_id, "messages": messages, "flows": [flow], "key_exprs": keys, "permission": "allow"}


def fleet_acl(
    cars: list[str],
    ros2_cmd_key: str = "{car}/cmd_vel",
    pose_key: str = "vrpn_mocap/{car}/pose",
    rmw_domain: int | None = None,
) -> dict:
    """The router's ``access_control`` section (Zenoh 1.x) for a fleet of ``cars``: deny by default, then
    the module's rules; ``ros2_cmd_key`` and ``pose_key`` are the config's key formats (``{car}``). With
    ``rmw_domain`` the ROS 2 topics are rmw_zenoh's (``<domain>/<topic>/<type>/<hash>``) and every node
    may declare rmw_zenoh's liveliness tokens (``@ros2_lv/**``)."""

    def ros(key: str) -> str:
        return key if rmw_domain is None else f"{rmw_domain}/{key}/**"

    everything = ["put", "delete", "declare_subscriber", "query", "declare_queryable", "reply"]
    liveliness = ["liveliness_token", "declare_liveliness_subscriber", "liveliness_query"]
    rules = [
        _rule("forward_everything", everything + liveliness, ["**"], "egress"),
        _rule("subscribe", ["declare_subscriber", *liveliness[1:]], ["**"], "ingress"),
        _rule("announce", liveliness[:1], ["sgnav/**", "@ros2_lv/**"], "ingress"),
        _rule("engage_estop", ["put"], ["sgnav/engage_estop", "sgnav/*/engage_estop"], "ingress"),
        _rule("command", ["put"], ["sgnav/*/cmd_vel", "sgnav/*/subgoal", "sgnav/*/attention"], "ingress"),
        _rule("status_commander", ["put"], [f"sgnav/{check_car_id(c)}/status" for c in cars], "ingress"),
        _rule("status_state_sources", ["put"], [f"sgnav/{n}/status" for n in STATE_SOURCES], "ingress"),
        _rule("status_ground_station", ["put"], ["sgnav/gcs/status", "sgnav/recorder/status"], "ingress"),
        _rule("state", ["put"], ["sgnav/*/state"], "ingress"),
        _rule("estop", ["put"], ["sgnav/estop", "sgnav/*/estop", "sgnav/heartbeat"], "ingress"),
        _rule("poses", ["put"], [ros(pose_key.format(car="*"))], "ingress"),
        *(
            _rule(
                f"drive_{c}",
                ["put"],
                [ros(ros2_cmd_key.format(car=check_car_id(c))), f"sgnav/{c}_driver/status"],
                "ingress",
            )
            for c in cars
        ),
    ]

    def names(*cns: str) -> dict:
        return {"cert_common_names": list(cns)}

    subjects = [
        {"id": "authenticated"},  # every node: the router only lets in certificates of the fleet CA
        {"id": "commander"} | names(COMMANDER),
        {"id": "state_sources"} | names(*STATE_SOURCES),
        {"id": "ground_station"} | names(GROUND_STATION),
        *({"id": f"driver_{c}"} | names(c) for c in cars),
    ]
    policies = [
        {"rules": ["forward_everything", "subscribe", "announce", "engage_estop"], "subjects": ["authenticated"]},
        {"rules": ["command", "status_commander"], "subjects": ["commander"]},
        {"rules": ["state", "poses", "status_state_sources"], "subjects": ["state_sources"]},
        {"rules": ["estop", "status_ground_station"], "subjects": ["ground_station"]},
        *({"rules": [f"drive_{c}"], "subjects": [f"driver_{c}"]} for c in cars),
    ]
    return {"enabled": True, "default_permission": "deny", "rules": rules, "subjects": subjects, "policies": policies}


def tls_file(mode: str, identity: str, endpoint: str, certs: str, cars: list[str]) -> str:
    """A Zenoh JSON5 file for ``identity`` on a TLS fleet: the router listens on ``endpoint`` with
    :func:`fleet_acl`, a client connects there; certificates under ``certs``."""
    tls = {"root_ca_certificate": f"{certs}/ca.crt", "enable_mtls": True}
    for side in ("listen", "connect"):
        tls |= {f"{side}_private_key": f"{certs}/{identity}.key", f"{side}_certificate": f"{certs}/{identity}.crt"}
    conf: dict = {"mode": mode}
    conf |= (
        {"listen": {"endpoints": [endpoint]}}
        if mode == "router"
        else {"connect": {"endpoints": [endpoint], "timeout_ms": 5000}}
    )
    conf |= {
        "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}},
        "transport": {"link": {"protocols": ["tls"], "tls": tls, "tx": {"lease": 3000, "keep_alive": 4}}},
    }
    if mode == "router":
        conf |= {"timestamping": {"enabled": True}, "access_control": fleet_acl(cars)}
    head = (
        "// Generated by python -m sgnav.bridge.access (tests/bridge/test_tls.py checks it):\n"
        f"// the {mode} {identity!r} of a TLS fleet of {len(cars)} cars ({', '.join(cars)}).\n"
        "// Put the ground station's address in the endpoint; for another identity use its own .key/.crt,\n"
        "// or zenoh.tls.enabled=true instead of a file, which picks the role's certificate.\n"
    )
    return head + json.dumps(conf, indent=2) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m sgnav.bridge.access", description="write conf/zenoh/*_tls.json5")
    p.add_argument("--humans", type=int, default=5, help="ORCA cars besides the robot")
    p.add_argument("--endpoint", default="tls/192.168.1.10:7447", help="the ground station's router")
    p.add_argument("--certs", default="certs", help="the certificate folder, as the nodes see it")
    p.add_argument("--out", type=Path, default=Path("conf/zenoh"))
    args = p.parse_args(argv)
    cars = ["robot", *(f"car_{j}" for j in range(args.humans))]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "router_tls.json5").write_text(tls_file("router", ROUTER, args.endpoint, args.certs, cars))
    (args.out / "car_tls.json5").write_text(tls_file("client", COMMANDER, args.endpoint, args.certs, cars))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
