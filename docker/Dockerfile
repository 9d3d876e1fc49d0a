# recoat job service image: Debian 12, built in one stage, run from a slim second stage.
# Built and run for real by scripts/fresh-check.sh --docker (buildah, chroot isolation; no Docker
# engine needed). Build from the repository root:
#   docker build -f docker/Dockerfile -t recoat .
# The base images are build arguments so that a machine with no registry can build on a local
# Debian 12 image (scripts/fresh-check.sh --docker imports a debootstrapped root as one).
ARG BASE_IMAGE=debian:12
ARG RUNTIME_IMAGE=debian:12-slim
FROM ${BASE_IMAGE} AS build
RUN apt-get update && apt-get install -y --no-install-recommends \
      build-essential cmake pkg-config libeigen3-dev libhdf5-dev libcpp-httplib-dev \
      nlohmann-json3-dev libsqlite3-dev libssl-dev \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
# Portable code (no -march=native): the image may run on another CPU than the one it was built on.
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=Release -DRECOAT_NATIVE=OFF -DRECOAT_BUILD_TESTS=OFF \
      -DRECOAT_BUILD_BENCH=OFF -DRECOAT_BUILD_EXAMPLES=OFF \
    && cmake --build /build -j"$(nproc)" \
    && cmake --install /build --prefix /opt/recoat

FROM ${RUNTIME_IMAGE}
RUN apt-get update && apt-get install -y --no-install-recommends \
      libgomp1 libhdf5-103-1 libcpp-httplib0.11 libsqlite3-0 libssl3 ca-certificates \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --home /data recoat && mkdir -p /data && chown recoat /data
COPY --from=build /opt/recoat/bin/ /usr/local/bin/
COPY examples/ /usr/share/recoat/examples/
USER recoat
VOLUME /data
EXPOSE 8080
# Inside a container the server must listen on all interfaces for the port mapping to reach it;
# compose maps it to the host's loopback only. Set RECOAT_TOKEN to require a bearer token.
ENTRYPOINT ["recoat-server", "--host", "0.0.0.0", "--port", "8080", "--data", "/data"]
