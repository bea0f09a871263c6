"""A Foxglove WebSocket client (subprotocol foxglove.sdk.v1) for armhil's --live view.

  live_client.py read PORT COUNT   subscribes to /joint_states (prints "subscribed"), decodes
                                   COUNT messages with the advertised ros2msg schema and prints
                                   each as a JSON line
                                   {"log_time": ns, "position": [...], "velocity": [...],
                                   "effort": [...]}, then the topics advertised
  live_client.py stall PORT SECONDS  subscribes to every channel, then never reads (a raw
                                   socket with a small receive buffer) for SECONDS
"""
import base64
import json
import os
import socket
import struct
import sys
import time

from mcap_ros2._dynamic import generate_dynamic  # the decoder mcap-ros2-support uses

SUBPROTOCOL = "foxglove.sdk.v1"


def read(port, count):
    from websockets.sync.client import connect

    with connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], open_timeout=10,
                 max_size=None) as ws:
        channels = {}
        subscribed = None
        decode = None
        got = 0
        deadline = time.monotonic() + 60
        while got < count and time.monotonic() < deadline:
            message = ws.recv(timeout=30)
            if isinstance(message, str):
                m = json.loads(message)
                if m.get("op") == "advertise":
                    for c in m["channels"]:
                        channels[c["topic"]] = c
                    c = channels.get("/joint_states")
                    if c is not None and subscribed is None:
                        assert c["encoding"] == "cdr" and c["schemaName"] == "sensor_msgs/msg/JointState", c
                        decode = generate_dynamic(c["schemaName"], c["schema"])[c["schemaName"]]
                        subscribed = c["id"]
                        ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": c["id"]}]}))
                        print("subscribed", flush=True)
                continue
            opcode = message[0]
            if opcode != 1:
                continue
            subscription, log_time = struct.unpack_from("<IQ", message, 1)
            assert subscription == 7, subscription
            state = decode(message[13:])
            print(json.dumps({"log_time": log_time, "position": list(state.position),
                              "velocity": list(state.velocity), "effort": list(state.effort)}), flush=True)
            got += 1
        print(json.dumps({"topics": sorted(channels)}), flush=True)
        return 0 if got >= count else 1


def handshake(port):
    s = socket.create_connection(("127.0.0.1", port), timeout=10)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    key = base64.b64encode(os.urandom(16)).decode()
    s.sendall((f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
               f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
               f"Sec-WebSocket-Protocol: {SUBPROTOCOL}\r\n\r\n").encode())
    reply = b""
    while b"\r\n\r\n" not in reply:
        reply += s.recv(1)
    assert reply.startswith(b"HTTP/1.1 101"), reply
    return s


def send_text(s, text):
    payload = text.encode()
    mask = os.urandom(4)
    header = bytes([0x81])
    n = len(payload)
    header += bytes([0x80 | n]) if n < 126 else bytes([0x80 | 126]) + struct.pack(">H", n)
    s.sendall(header + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload)))


def stall(port, seconds):
    s = handshake(port)
    # Subscribe to the first 32 channel ids without reading the advertisements (ids start at 1).
    send_text(s, json.dumps({"op": "subscribe",
                             "subscriptions": [{"id": i, "channelId": i} for i in range(1, 33)]}))
    print("stalled", flush=True)
    time.sleep(seconds)
    return 0


if __name__ == "__main__":
    mode, port, arg = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    sys.exit(read(port, int(arg)) if mode == "read" else stall(port, float(arg)))
