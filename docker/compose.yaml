# The networked mi20 system on the simulated field, one container per module on one compose
# network. Build the image first (see docker/Dockerfile), then:
#   docker compose -f docker/compose.yaml up
# With the real radio dongle on /dev/ttyUSB0 instead of the simulator, add the override:
#   docker compose -f docker/compose.yaml -f docker/compose.hardware.yaml up
x-module: &module
  image: mi20
  networks: [mi20]
  restart: unless-stopped
  volumes:
    - ./compose.toml:/opt/mi20/configs/compose.toml:ro
    - ../configs/estimator.toml:/opt/mi20/configs/estimator.toml:ro

services:
  sim:
    <<: *module
    command: ["sim", "--config", "configs/compose.toml"]
  vision:
    <<: *module
    command: ["vision", "--config", "configs/compose.toml"]
  estimator:
    <<: *module
    command: ["estimator", "--config", "configs/compose.toml"]
  decision:
    <<: *module
    command: ["decision", "--config", "configs/compose.toml"]
  rf:
    <<: *module
    command: ["rf", "--config", "configs/compose.toml"]

networks:
  mi20: {}
