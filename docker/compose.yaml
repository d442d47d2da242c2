# The networked mi20 system on the simulated field, one container per module on compose's
# network. Build the image first (see docker/Dockerfile), make the links' CURVE keys once and
# give them to the image's user (uid 1000; docs/networked.md, "In containers"), then:
#   mi20 keys docker/keys && sudo chown -R 1000 docker/keys
#   docker compose -f docker/compose.yaml up
# Each container mounts every public key and its own secret key only (status and ui
# watch as the observer). With the real field (the dongle on /dev/ttyUSB0, SSL-Vision's
# cameras on the LAN) instead of the simulator, add the override:
#   docker compose -f docker/compose.yaml -f docker/compose.hardware.yaml up
# The status container shows the live field table; attach to it (its logs are a terminal's):
#   docker compose -f docker/compose.yaml attach status
# Every module logs a line of its activity every 5 s: docker compose logs rf shows the radio.
# The field view is published on this host's loopback only: http://127.0.0.1:8020/; as it
# listens on all of the container's addresses, only a page with its token steers: docker
# compose logs ui shows the address with the token made at start (or set MI20_UI_TOKEN).
x-module: &module
  image: mi20
  restart: unless-stopped

services:
  sim:
    <<: *module
    command: ["sim", "--config", "configs/compose.toml", "--report-every", "5"]
    volumes:
      - ./compose.toml:/opt/mi20/configs/compose.toml:ro
      - ../configs/estimator.toml:/opt/mi20/configs/estimator.toml:ro
      - ./keys/sim.key:/opt/mi20/configs/keys/sim.key:ro
      - ./keys/vision.key:/opt/mi20/configs/keys/vision.key:ro
      - ./keys/estimator.key:/opt/mi20/configs/keys/estimator.key:ro
      - ./keys/decision.key:/opt/mi20/configs/keys/decision.key:ro
      - ./keys/rf.key:/opt/mi20/configs/keys/rf.key:ro
      - ./keys/observer.key:/opt/mi20/configs/keys/observer.key:ro
      - ./keys/sim.key_secret:/opt/mi20/configs/keys/sim.key_secret:ro  # its own secret key
  vision:
    <<: *module
    command: ["vision", "--config", "configs/compose.toml", "--report-every", "5"]
    volumes:
      - ./compose.toml:/opt/mi20/configs/compose.toml:ro
      - ../configs/estimator.toml:/opt/mi20/configs/estimator.toml:ro
      - ./keys/sim.key:/opt/mi20/configs/keys/sim.key:ro
      - ./keys/vision.key:/opt/mi20/configs/keys/vision.key:ro
      - ./keys/estimator.key:/opt/mi20/configs/keys/estimator.key:ro
      - ./keys/decision.key:/opt/mi20/configs/keys/decision.key:ro
      - ./keys/rf.key:/opt/mi20/configs/keys/rf.key:ro
      - ./keys/observer.key:/opt/mi20/configs/keys/observer.key:ro
      - ./keys/vision.key_secret:/opt/mi20/configs/keys/vision.key_secret:ro
  estimator:
    <<: *module
    command: ["estimator", "--config", "configs/compose.toml", "--report-every", "5"]
    volumes:
      - ./compose.toml:/opt/mi20/configs/compose.toml:ro
      - ../configs/estimator.toml:/opt/mi20/configs/estimator.toml:ro
      - ./keys/sim.key:/opt/mi20/configs/keys/sim.key:ro
      - ./keys/vision.key:/opt/mi20/configs/keys/vision.key:ro
      - ./keys/estimator.key:/opt/mi20/configs/keys/estimator.key:ro
      - ./keys/decision.key:/opt/mi20/configs/keys/decision.key:ro
      - ./keys/rf.key:/opt/mi20/configs/keys/rf.key:ro
      - ./keys/observer.key:/opt/mi20/configs/keys/observer.key:ro
      - ./keys/estimator.key_secret:/opt/mi20/configs/keys/estimator.key_secret:ro
  decision:
    <<: *module
    command: ["decision", "--config", "configs/compose.toml", "--report-every", "5"]
    volumes:
      - ./compose.toml:/opt/mi20/configs/compose.toml:ro
      - ../configs/estimator.toml:/opt/mi20/configs/estimator.toml:ro
      - ./keys/sim.key:/opt/mi20/configs/keys/sim.key:ro
      - ./keys/vision.key:/opt/mi20/configs/keys/vision.key:ro
      - ./keys/estimator.key:/opt/mi20/configs/keys/estimator.key:ro
      - ./keys/decision.key:/opt/mi20/configs/keys/decision.key:ro
      - ./keys/rf.key:/opt/mi20/configs/keys/rf.key:ro
      - ./keys/observer.key:/opt/mi20/configs/keys/observer.key:ro
      - ./keys/decision.key_secret:/opt/mi20/configs/keys/decision.key_secret:ro
  rf:
    <<: *module
    command: ["rf", "--config", "configs/compose.toml", "--report-every", "5"]
    volumes:
      - ./compose.toml:/opt/mi20/configs/compose.toml:ro
      - ../configs/estimator.toml:/opt/mi20/configs/estimator.toml:ro
      - ./keys/sim.key:/opt/mi20/configs/keys/sim.key:ro
      - ./keys/vision.key:/opt/mi20/configs/keys/vision.key:ro
      - ./keys/estimator.key:/opt/mi20/configs/keys/estimator.key:ro
      - ./keys/decision.key:/opt/mi20/configs/keys/decision.key:ro
      - ./keys/rf.key:/opt/mi20/configs/keys/rf.key:ro
      - ./keys/observer.key:/opt/mi20/configs/keys/observer.key:ro
      - ./keys/rf.key_secret:/opt/mi20/configs/keys/rf.key_secret:ro
  status:
    <<: *module
    tty: true  # a live table, redrawn in place
    command: ["status", "--config", "configs/compose.toml", "--wait", "60"]
    volumes:
      - ./compose.toml:/opt/mi20/configs/compose.toml:ro
      - ../configs/estimator.toml:/opt/mi20/configs/estimator.toml:ro
      - ./keys/sim.key:/opt/mi20/configs/keys/sim.key:ro
      - ./keys/vision.key:/opt/mi20/configs/keys/vision.key:ro
      - ./keys/estimator.key:/opt/mi20/configs/keys/estimator.key:ro
      - ./keys/decision.key:/opt/mi20/configs/keys/decision.key:ro
      - ./keys/rf.key:/opt/mi20/configs/keys/rf.key:ro
      - ./keys/observer.key:/opt/mi20/configs/keys/observer.key:ro
      - ./keys/observer.key_secret:/opt/mi20/configs/keys/observer.key_secret:ro
  ui:
    <<: *module
    # all of the container's addresses inside it; on the host, its loopback alone
    command: ["ui", "--config", "configs/compose.toml", "--listen", "0.0.0.0:8020"]
    ports: ["127.0.0.1:8020:8020"]
    volumes:
      - ./compose.toml:/opt/mi20/configs/compose.toml:ro
      - ../configs/estimator.toml:/opt/mi20/configs/estimator.toml:ro
      - ./keys/sim.key:/opt/mi20/configs/keys/sim.key:ro
      - ./keys/vision.key:/opt/mi20/configs/keys/vision.key:ro
      - ./keys/estimator.key:/opt/mi20/configs/keys/estimator.key:ro
      - ./keys/decision.key:/opt/mi20/configs/keys/decision.key:ro
      - ./keys/rf.key:/opt/mi20/configs/keys/rf.key:ro
      - ./keys/observer.key:/opt/mi20/configs/keys/observer.key:ro
      - ./keys/observer.key_secret:/opt/mi20/configs/keys/observer.key_secret:ro
