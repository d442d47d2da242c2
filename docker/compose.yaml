# The networked mi20 system, one container per module on one compose network.
# Build the image first (see docker/Dockerfile), then: docker compose -f docker/compose.yaml up
# With the real radio dongle instead of the simulator: drop the sim service, give rf the
# device (below) and set radio.port = "/dev/ttyUSB0" in compose.toml.
x-module: &module
  image: mi20
  networks: [mi20]
  restart: unless-stopped
  volumes:
    - ./compose.toml:/etc/mi20/compose.toml:ro
    - ../configs/estimator.toml:/etc/mi20/estimator.toml:ro

services:
  sim:
    <<: *module
    command: ["sim", "--config", "/etc/mi20/compose.toml"]
  vision:
    <<: *module
    command: ["vision", "--config", "/etc/mi20/compose.toml"]
  estimator:
    <<: *module
    command: ["estimator", "--config", "/etc/mi20/compose.toml"]
  decision:
    <<: *module
    command: ["decision", "--config", "/etc/mi20/compose.toml"]
  rf:
    <<: *module
    command: ["rf", "--config", "/etc/mi20/compose.toml"]
    devices:
      - "/dev/ttyUSB0:/dev/ttyUSB0"   # the serial radio dongle
    group_add: [dialout]

networks:
  mi20: {}
