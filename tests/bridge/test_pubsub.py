"""Several Zenoh sessions in one process over 127.0.0.1: a router, a listening node, a publisher."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest
import zenoh
from hydra import compose, initialize_config_dir

from sgnav._conf import CONF_DIR
from sgnav.bridge.messages import ODOMETRY, CarState, encode_state, encoding
from sgnav.bridge.node import StateListener, zenoh_config
from sgnav.bridge.router import RouterNode
from sgnav.bridge.sil import free_port, wait_for_port


@pytest.mark.realtime
def test_states_flow_through_the_router_and_bad_ones_are_counted(tmp_path):
    port = free_port()
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("bridge", [f"zenoh.endpoint=tcp/127.0.0.1:{port}", f"out={tmp_path}", "env.num_humans=2"])
    router, listener = RouterNode(cfg), StateListener(cfg, "listener")
    threads = [threading.Thread(target=n.run) for n in (router, listener)]
    threads[0].start()
    wait_for_port(port)
    deadline = time.monotonic() + 20
    while not router.counters["heartbeats"] and time.monotonic() < deadline:
        time.sleep(0.05)
    threads[1].start()
    with zenoh.open(zenoh_config(cfg, "client")) as session:
        pub = session.declare_publisher("sgnav/car_1/state", encoding=zenoh.Encoding(encoding(ODOMETRY)))
        deadline = time.monotonic() + 20
        while "car_1" not in listener.states and time.monotonic() < deadline:
            pub.put(encode_state(CarState("car_1", 2.5, 1.0, -2.0, 0.5, 0.0)))
            session.put("sgnav/car_9/state", encode_state(CarState("car_9", 1.0, 0, 0, 0, 0)))
            session.put("sgnav/car_0/state", b"junk", encoding=zenoh.Encoding(encoding(ODOMETRY)))
            time.sleep(0.05)
        time.sleep(0.2)
    for node in (listener, router):
        node.stop.set()
    for t in threads:
        t.join(15)
    assert not any(t.is_alive() for t in threads)
    state, _ = listener.states["car_1"]
    assert (state.x, state.y, state.vx, state.stamp) == (1.0, -2.0, 0.5, 2.5)
    assert listener.counters["rejected_state_unknown_car"] > 0 and listener.counters["rejected_state_encapsulation"] > 0
    assert "car_9" not in listener.states and "car_0" not in listener.states
    assert router.counters["heartbeats"] > 0
    assert (tmp_path / "status_listener.json").is_file()


def test_config_files_parse_and_keep_scouting_off():
    root = Path(CONF_DIR)
    for name in ("router", "car"):
        with initialize_config_dir(str(root), version_base="1.3"):
            cfg = compose("bridge", [f"zenoh.config_file={root / 'zenoh' / f'{name}.json5'}"])
        conf = zenoh_config(cfg, "client")
        assert conf.get_json("mode") == f'"{"router" if name == "router" else "client"}"'
        assert conf.get_json("scouting/multicast/enabled") == "false"
