"""The fleet secured: certificates (sgnav.bridge.certs), mutual TLS on every link and the router's
access-control list (sgnav.bridge.access), tried on 127.0.0.1 by the identities that must and must not
get through."""

from __future__ import annotations

import json
import stat
import threading
import time
from dataclasses import replace
from pathlib import Path

import pytest
import zenoh
from cryptography import x509
from cryptography.x509.oid import ExtendedKeyUsageOID
from hydra import compose, initialize_config_dir

from sgnav._conf import CONF_DIR
from sgnav.bridge.access import COMMANDER, fleet_acl, fleet_identities, role_identity, tls_file
from sgnav.bridge.certs import common_name, ensure, identity_files, issue
from sgnav.bridge.messages import NodeStatus, VelocityCommand, encode_bool, encode_command, encode_status
from sgnav.bridge.node import fleet, insert_tls, zenoh_config
from sgnav.bridge.router import RouterNode
from sgnav.bridge.sil import free_port, wait_for_port

CARS = fleet(2)


def config(tmp_path, port: int, *extra: str):
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        return compose(
            "bridge",
            [
                "zenoh.tls.enabled=true",
                f"zenoh.tls.certs={tmp_path / 'certs'}",
                f"zenoh.endpoint=tls/127.0.0.1:{port}",
                "zenoh.connect_timeout_ms=1500",
                f"out={tmp_path}",
                "env.num_humans=2",
                *extra,
            ],
        )


def test_certificates_name_their_identity_serve_both_ends_and_keep_keys_private(tmp_path):
    folder = tmp_path / "certs"
    files = issue(folder, ["commander", "car_0"], hosts=["localhost", "127.0.0.1", "10.0.0.7"])
    assert stat.S_IMODE(folder.stat().st_mode) == 0o700
    for f in files:
        assert stat.S_IMODE(f.key.stat().st_mode) == 0o600 and stat.S_IMODE(f.cert.stat().st_mode) == 0o644
        assert common_name(f.cert) == f.name
        cert = x509.load_pem_x509_certificate(f.cert.read_bytes())
        usages = cert.extensions.get_extension_for_class(x509.ExtendedKeyUsage).value
        assert set(usages) == {ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH}
        alt = cert.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
        assert [str(ip) for ip in alt.get_values_for_type(x509.IPAddress)] == ["127.0.0.1", "10.0.0.7"]
        assert alt.get_values_for_type(x509.DNSName) == ["localhost"]
        ca = x509.load_pem_x509_certificate(f.ca.read_bytes())
        cert.verify_directly_issued_by(ca)
    ca_before = (folder / "ca.crt").read_bytes()
    ensure(folder, ["commander", "gcs"])  # the CA is reused, existing identities are kept
    assert (folder / "ca.crt").read_bytes() == ca_before and identity_files(folder, "gcs").cert.is_file()
    with pytest.raises(ValueError, match="identities"):
        issue(folder, [])
    with pytest.raises(ValueError, match="must match"):
        issue(folder, ["Bad Name"])


def test_roles_present_their_identities():
    assert role_identity("robot", "robot") == role_identity("orca", "car_0") == COMMANDER
    assert role_identity("driver", "car_1") == "car_1" and role_identity("estop", "robot") == "gcs"
    with pytest.raises(ValueError, match="no session"):
        role_identity("sil", "robot")
    assert fleet_identities(CARS) == ["router", "commander", "world", "mocap", "gcs", "robot", "car_0", "car_1"]


def test_the_shipped_tls_files_are_the_generated_ones():
    cars = fleet(5)
    for name, mode, who in (("router_tls", "router", "router"), ("car_tls", "client", COMMANDER)):
        text = (Path(CONF_DIR) / "zenoh" / f"{name}.json5").read_text()
        assert text == tls_file(mode, who, "tls/192.168.1.10:7447", "certs", cars), (
            f"rerun python -m sgnav.bridge.access ({name})"
        )
        conf = zenoh.Config.from_file(str(Path(CONF_DIR) / "zenoh" / f"{name}.json5"))
        assert json.loads(conf.get_json("transport/link/protocols")) == ["tls"]
    router = zenoh.Config.from_file(str(Path(CONF_DIR) / "zenoh" / "router_tls.json5"))
    assert json.loads(router.get_json("access_control/default_permission")) == "deny"
    assert fleet_acl(cars)["enabled"]


def client(cfg, identity: str | None) -> zenoh.Config:
    return zenoh_config(cfg, "client", identity)


@pytest.fixture
def fleet_router(tmp_path):
    port = free_port()
    cfg = config(tmp_path, port)
    ensure(cfg.zenoh.tls.certs, fleet_identities(CARS))
    issue(tmp_path / "other_ca", [COMMANDER])
    router = RouterNode(config(tmp_path, port, "role=router"))
    thread = threading.Thread(target=router.run)
    thread.start()
    wait_for_port(port)
    yield cfg, port
    router.stop.set()
    thread.join(15)
    assert not thread.is_alive()


@pytest.mark.realtime
def test_only_the_fleets_certificates_open_a_session(fleet_router, tmp_path):
    cfg, port = fleet_router
    with zenoh.open(client(cfg, "gcs")):
        pass  # a certificate of the fleet CA gets in
    no_cert = zenoh.Config.from_json5(json.dumps({"mode": "client", "connect": {"endpoints": [cfg.zenoh.endpoint]}}))
    no_cert.insert_json5("transport/link/tls", json.dumps({"root_ca_certificate": str(tmp_path / "certs" / "ca.crt")}))
    other_ca = client(cfg, "gcs")
    # the commander's name, signed by another CA, presented to a router it trusts
    insert_tls(other_ca, replace(identity_files(tmp_path / "other_ca", COMMANDER), ca=tmp_path / "certs" / "ca.crt"))
    plain = zenoh.Config.from_json5(json.dumps({"mode": "client", "connect": {"endpoints": [f"tcp/127.0.0.1:{port}"]}}))
    for conf in (no_cert, other_ca, plain):
        conf.insert_json5("connect/timeout_ms", "1500")
        conf.insert_json5("scouting/multicast/enabled", "false")
        with pytest.raises(zenoh.ZError, match="Unable to connect"):
            zenoh.open(conf)


@pytest.mark.realtime
def test_only_the_commander_drives_and_only_the_ground_station_releases(fleet_router):
    cfg, _ = fleet_router
    got: dict[str, list[bytes]] = {"cmd": [], "estop": [], "engage": []}
    with zenoh.open(client(cfg, "robot")) as car:
        car.declare_subscriber("sgnav/robot/cmd_vel", lambda s: got["cmd"].append(s.payload.to_bytes()))
        car.declare_subscriber("sgnav/estop", lambda s: got["estop"].append(s.payload.to_bytes()))
        car.declare_subscriber("sgnav/engage_estop", lambda s: got["engage"].append(s.payload.to_bytes()))
        time.sleep(0.3)
        tries = {
            "car_0": [("sgnav/robot/cmd_vel", 1.0), ("sgnav/estop", False), ("sgnav/engage_estop", True)],
            "gcs": [("sgnav/robot/cmd_vel", 2.0), ("sgnav/estop", False)],
            "world": [("sgnav/robot/cmd_vel", 3.0)],
            COMMANDER: [("sgnav/estop", False), ("sgnav/robot/cmd_vel", 4.0)],
        }
        for identity, puts in tries.items():
            with zenoh.open(client(cfg, identity)) as s:
                for key, value in puts:
                    if key.endswith("cmd_vel"):
                        s.put(key, encode_command(VelocityCommand("robot", 1.0, value, 0.0)))
                    else:
                        s.put(key, encode_bool(value))
                time.sleep(0.3)
        deadline = time.monotonic() + 5
        while not got["cmd"] and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.3)
    assert got["cmd"] == [encode_command(VelocityCommand("robot", 1.0, 4.0, 0.0))]  # the commander's alone
    assert got["estop"] == [encode_bool(False)]  # the ground station's release; car_0's and the commander's refused
    assert got["engage"] == [encode_bool(True)]  # any node may engage


@pytest.mark.realtime
def test_a_node_reports_its_own_status_and_no_other(fleet_router):
    cfg, _ = fleet_router
    heard: list[str] = []
    tries = {
        "car_0": ["sgnav/car_0_driver/status", "sgnav/robot/status", "sgnav/robot_driver/status"],
        COMMANDER: ["sgnav/robot/status", "sgnav/car_0/status", "sgnav/world/status", "sgnav/car_0_driver/status"],
        "world": ["sgnav/world/status", "sgnav/gcs/status"],
        "gcs": ["sgnav/gcs/status", "sgnav/recorder/status", "sgnav/robot/status"],
    }
    with zenoh.open(client(cfg, "gcs")) as station:
        station.declare_subscriber("sgnav/*/status", lambda s: heard.append(str(s.key_expr)))
        time.sleep(0.3)
        for identity, keys in tries.items():
            with zenoh.open(client(cfg, identity)) as s:
                for k in keys:
                    node = k.split("/")[1]
                    s.put(k, encode_status(NodeStatus(node, "ok", "", {"by": identity})))
                time.sleep(0.3)
        time.sleep(0.3)
    assert sorted(heard) == sorted(
        [
            "sgnav/car_0_driver/status",  # a driver for itself
            "sgnav/robot/status",  # the commander for the cars it drives
            "sgnav/car_0/status",
            "sgnav/world/status",  # a state source for itself
            "sgnav/gcs/status",  # the ground station for its own services
            "sgnav/recorder/status",
        ]
    )
