# The networked mi20 system on the simulated field, one container per module on one compose
# network. Build the image first (see docker/Dockerfile), make the links' CURVE keys once
# (readable by the image's user, uid 1000), then:
#   mi20 keys docker/keys && sudo chown -R 1000 docker/keys
#   docker compose -f docker/compose.yaml up
# With the real radio dongle on /dev/ttyUSB0 instead of the simulator, add the override:
#   docker compose -f docker/compose.yaml -f docker/compose.hardware.yaml up
# The status container shows the live field table; attach to it (its logs are a terminal's):
#   docker compose -f docker/compose.yaml attach status
# Every module logs a line of its activity every 5 s: docker compose logs rf shows the radio.
# The field view is published on this host's loopback only: http://127.0.0.1:8020/
x-module: &module
  image: mi20
  networks: [mi20]
  restart: unless-stopped
  volumes:
    - ./compose.toml:/opt/mi20/configs/compose.toml:ro
    - ../configs/estimator.toml:/opt/mi20/configs/estimator.toml:ro
    - ./keys:/opt/mi20/configs/keys:ro  # mi20 keys docker/keys

services:
  sim:
    <<: *module
    command: ["sim", "--config", "configs/compose.toml", "--report-every", "5"]
  vision:
    <<: *module
    command: ["vision", "--config", "configs/compose.toml", "--report-every", "5"]
  estimator:
    <<: *module
    command: ["estimator", "--config", "configs/compose.toml", "--report-every", "5"]
  decision:
    <<: *module
    command: ["decision", "--config", "configs/compose.toml", "--report-every", "5"]
  rf:
    <<: *module
    command: ["rf", "--config", "configs/compose.toml", "--report-every", "5"]
  status:
    <<: *module
    tty: true  # a live table, redrawn in place
    command: ["status", "--config", "configs/compose.toml", "--wait", "60"]
  ui:
    <<: *module
    # all of the container's addresses inside it; on the host, its loopback alone
    command: ["ui", "--config", "configs/compose.toml", "--listen", "0.0.0.0:8020"]
    ports: ["127.0.0.1:8020:8020"]

networks:
  mi20: {}
