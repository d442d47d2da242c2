# Override for the real field: the broadcaster drives the serial radio dongle on
# /dev/ttyUSB0 (compose.hardware.toml), and the simulator does not start (its profile is
# never enabled); a camera client connects to the vision receiver's camera link.
#   docker compose -f docker/compose.yaml -f docker/compose.hardware.yaml up
services:
  sim:
    profiles: [simulator]
  vision:
    volumes:
      - ./compose.hardware.toml:/opt/mi20/configs/compose.toml:ro
      - ../configs/estimator.toml:/opt/mi20/configs/estimator.toml:ro
      - ./keys:/opt/mi20/configs/keys:ro
  estimator:
    volumes:
      - ./compose.hardware.toml:/opt/mi20/configs/compose.toml:ro
      - ../configs/estimator.toml:/opt/mi20/configs/estimator.toml:ro
      - ./keys:/opt/mi20/configs/keys:ro
  decision:
    volumes:
      - ./compose.hardware.toml:/opt/mi20/configs/compose.toml:ro
      - ../configs/estimator.toml:/opt/mi20/configs/estimator.toml:ro
      - ./keys:/opt/mi20/configs/keys:ro
  status:
    volumes:
      - ./compose.hardware.toml:/opt/mi20/configs/compose.toml:ro
      - ../configs/estimator.toml:/opt/mi20/configs/estimator.toml:ro
      - ./keys:/opt/mi20/configs/keys:ro
  ui:
    volumes:
      - ./compose.hardware.toml:/opt/mi20/configs/compose.toml:ro
      - ../configs/estimator.toml:/opt/mi20/configs/estimator.toml:ro
      - ./keys:/opt/mi20/configs/keys:ro
  rf:
    volumes:
      - ./compose.hardware.toml:/opt/mi20/configs/compose.toml:ro
      - ../configs/estimator.toml:/opt/mi20/configs/estimator.toml:ro
      - ./keys:/opt/mi20/configs/keys:ro
    devices:
      - "/dev/ttyUSB0:/dev/ttyUSB0"   # the serial radio dongle
    group_add: [dialout]
