# N vehicles on one host exchanging V2V PFS map samples (docs/deployment.md, "Several vehicles").
#
#   docker/image build                                   # from the repository root (or docker build)
#   docker compose -p pfsd-v2v -f docker/compose.yaml up -d
#   (podman: docker-compose against `podman system service`, docs/deployment.md; Debian 12's
#   podman-compose 1.0.3 cannot run it, it does not know network_mode "service:...")
#
# Each vehicle is two containers in one network namespace: its pfsd and a `pfs sim` that plays
# its sensors. The in-vehicle topics use the vehicle's own DDS domain (PFSD_DOMAIN_ID = vehicle
# id) and stay inside that namespace; only the V2V participant (domain 0, UDP only) talks to the
# other vehicles over the shared network `v2v`, so shaping a vehicle's eth0 with tc shapes its
# V2V link alone. All vehicles drive the same inner-city street from their own start pose.
# Add a vehicle: copy a pfsd-N / sim-N pair with a new id, domain and start (or see the docs).
# No top-level `name:` (the project name is -p pfsd-v2v): docker-compose 1.29, the Compose that
# Debian 12 has, refuses the key.

x-pfsd: &pfsd
  image: ${PFSD_IMAGE:-pfsd:latest}
  networks: [v2v]
  restart: unless-stopped
  # The image runs as the unprivileged user pfsd; nothing else is needed, so drop the rest.
  read_only: true
  tmpfs: [/tmp]
  cap_drop: [ALL]
  security_opt: ["no-new-privileges:true"]
  # Real-time scheduling inside the container (realtime.fifo_priority in the config) needs
  #   ulimits: {rtprio: 90, memlock: -1}
  stop_grace_period: 5s

x-sim: &sim
  image: ${PFSD_IMAGE:-pfsd:latest}
  # Wait up to 30 s for this vehicle's pfsd, then play the 30 s scene in real time; the scene is
  # replayed from its start when it ends (restart), with stamps that keep running on.
  command: ["sim", "--transport", "udp", "--wait", "30"]
  restart: unless-stopped
  read_only: true
  tmpfs: [/tmp]
  cap_drop: [ALL]
  security_opt: ["no-new-privileges:true"]

x-v2v-env: &v2v-env
  PFSD_V2V_DOMAIN_ID: "0"
  PFSD_V2V_BANDWIDTH: "10000"
  PFSD_V2V_INTERFACES: eth0  # the container's interface on the shared network v2v: the radio

services:
  pfsd-1:
    <<: *pfsd
    environment: {<<: *v2v-env, PFSD_VEHICLE_ID: "1", PFSD_DOMAIN_ID: "1"}
  sim-1:
    <<: *sim
    network_mode: "service:pfsd-1"
    depends_on: [pfsd-1]
    # Right lane, heading east from the start of the street.
    environment: {PFSD_DOMAIN_ID: "1", PFS_SIM_SCENE: inner_city,
                  PFS_SIM_START_X_M: "0", PFS_SIM_START_Y_M: "-1.75", PFS_SIM_START_YAW_DEG: "0"}

  pfsd-2:
    <<: *pfsd
    environment: {<<: *v2v-env, PFSD_VEHICLE_ID: "2", PFSD_DOMAIN_ID: "2"}
  sim-2:
    <<: *sim
    network_mode: "service:pfsd-2"
    depends_on: [pfsd-2]
    # Oncoming: left lane, heading west from 250 m down the street; it meets vehicle 1.
    environment: {PFSD_DOMAIN_ID: "2", PFS_SIM_SCENE: inner_city,
                  PFS_SIM_START_X_M: "250", PFS_SIM_START_Y_M: "1.75", PFS_SIM_START_YAW_DEG: "180"}

  pfsd-3:
    <<: *pfsd
    environment: {<<: *v2v-env, PFSD_VEHICLE_ID: "3", PFSD_DOMAIN_ID: "3"}
  sim-3:
    <<: *sim
    network_mode: "service:pfsd-3"
    depends_on: [pfsd-3]
    # Following vehicle 1 in the right lane, 20 m behind it.
    environment: {PFSD_DOMAIN_ID: "3", PFS_SIM_SCENE: inner_city,
                  PFS_SIM_START_X_M: "-20", PFS_SIM_START_Y_M: "-1.75", PFS_SIM_START_YAW_DEG: "0"}

networks:
  v2v:
    driver: bridge
