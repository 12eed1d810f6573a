# The bench and the reference TCU as two containers on the host's SocketCAN interfaces.
# Run docker/setup-vcan.sh on the host first (vcan0 = vehicle bus, vcan1 = plant I/O bus).
# SocketCAN interfaces live in the host's network namespace, hence network_mode: host.
services:
  tcu:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: dct-hil:latest
    network_mode: host
    command: ["tcu", "--bus", "vehicle=socketcan:vcan0", "--bus", "plant=socketcan:vcan1"]
    restart: "no"
  bench:
    image: dct-hil:latest
    network_mode: host
    depends_on:
      - tcu
    volumes:
      - ./runs:/home/hil/runs
    command:
      - "run"
      - "/opt/dct-hil/scenarios/launch_and_shift.yaml"
      - "--tcu"
      - "external"
      - "--realtime"
      - "--bus"
      - "vehicle=socketcan:vcan0"
      - "--bus"
      - "plant=socketcan:vcan1"
      - "--out"
      - "/home/hil/runs/launch_and_shift"
