# syntax=docker/dockerfile:1
# pfsd container image. Build from the repository root:
#   docker build -f docker/Dockerfile -t pfsd .
# Run (UDP only; the mounted file or PFSD_* variables configure it, see docs/deployment.md):
#   docker run --rm -e PFSD_VEHICLE_ID=7 -e PFSD_DOMAIN_ID=7 pfsd
#
# The build stage runs exactly what CI runs on a Debian 12 host (scripts/install-deps, then
# scripts/build into build/), and then the `cmake --install` that
# tests/integration/deployment_test.cpp runs on the host, so the image cannot drift from what is
# tested. Nothing else happens in it.

FROM debian:12 AS build
WORKDIR /src/pfsd
# The dependency layer first, so a source change does not reinstall the packages.
COPY scripts/install-deps scripts/install-deps
RUN scripts/install-deps
COPY . .
RUN scripts/build build
RUN DESTDIR=/staging cmake --install build

# Runtime: the shared libraries pfsd and pfs link against, nothing to build with.
# tests/integration/deployment_test.cpp checks that every library the installed binaries
# need (their DT_NEEDED entries) comes from one of these packages or from the base image.
FROM debian:12-slim AS runtime
# BEGIN runtime packages
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      libfastrtps2.9 libfastcdr1 \
      libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406 \
      libyaml-cpp0.7 libspdlog1.10 libfmt9 libsystemd0 libzstd1 libbz2-1.0 zlib1g \
      iproute2 \
 && rm -rf /var/lib/apt/lists/*
# END runtime packages
# iproute2 is for `tc`, to shape the V2V link from inside the container (docs/deployment.md).

# The staged install: /usr/local/bin/{pfsd,pfs}, /usr/local/share/pfsd/{qos,scenarios},
# /usr/local/etc/pfsd/pfsd.yaml (the shipped defaults) and the unit, which a container ignores.
COPY --from=build /staging/usr/local/ /usr/local/
# The container profile is the configuration the image runs: UDP only, because shared memory
# does not cross containers. Mount your own file over it, or set PFSD_* variables.
COPY docker/pfsd-container.yaml /etc/pfsd/pfsd.yaml
COPY docker/entrypoint.sh /usr/local/bin/pfsd-entrypoint

# A fixed numeric id, so `runAsNonRoot`-style checks and volume permissions can rely on it.
RUN groupadd --system --gid 10001 pfsd \
 && useradd --system --uid 10001 --gid pfsd --home-dir / --no-create-home \
      --shell /usr/sbin/nologin pfsd \
 && chmod 0755 /usr/local/bin/pfsd-entrypoint \
 && pfsd --check-config /etc/pfsd/pfsd.yaml
USER 10001:10001

ENV PFSD_CONFIG=/etc/pfsd/pfsd.yaml
# pfsd stops within a second of SIGTERM (docker stop's signal).
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/pfsd-entrypoint"]
CMD []
