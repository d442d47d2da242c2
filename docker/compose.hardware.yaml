# Override for the real field: SSL-Vision's cameras and the serial radio dongle.
#   docker compose -f docker/compose.yaml -f docker/compose.hardware.yaml up
# - SSL-Vision sends its packets to a multicast group on the LAN, which a container on
#   compose's bridge network never hears: every container runs in the host's network
#   (network_mode: host), the links on the host's loopback (compose.hardware.toml).
# - Set [vision] interface in compose.hardware.toml to this host's address on the cameras'
#   LAN (ip -4 addr), or the vision receiver refuses to start and says so.
# - The broadcaster drives the dongle on /dev/ttyUSB0; the simulator does not start (its
#   profile is never enabled).
# Each service mounts compose.hardware.toml where compose.yaml mounts compose.toml (compose
# merges volumes by their path in the container); the keys stay as compose.yaml mounts them.
x-host: &host
  network_mode: host
  volumes:
    - ./compose.hardware.toml:/opt/mi20/configs/compose.toml:ro

services:
  sim:
    profiles: [simulator]
  vision:
    <<: *host
  estimator:
    <<: *host
  decision:
    <<: *host
  status:
    <<: *host
  ui:
    <<: *host
    # in the host's network: its loopback alone (compose's port mapping does not apply)
    command: ["ui", "--config", "configs/compose.toml", "--listen", "127.0.0.1:8020"]
  rf:
    <<: *host
    devices:
      - "/dev/ttyUSB0:/dev/ttyUSB0"   # the serial radio dongle
    group_add: [dialout]
