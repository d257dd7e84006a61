# guffd container image. Build from the repository root (the context must be the whole tree):
#   docker build -f deploy/Dockerfile -t guff/guffd:dev .
# deploy/README.md explains running it, the config and the secrets, and what was verified.

# ---- build: the toolchain and -dev packages from tools/install-deps.sh, then the release preset ----
FROM debian:12 AS build
WORKDIR /src
COPY tools/install-deps.sh tools/install-deps.sh
RUN tools/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
# Only the two binaries the image ships (the tests, benchmarks and fuzzers are CI's job).
RUN cmake --preset release -DGUFF_BUILD_TESTS=OFF -DGUFF_BUILD_BENCH=OFF \
 && cmake --build --preset release --target guffd guff \
 && strip build/release/bin/guffd build/release/bin/guff

# ---- runtime: only the shared libraries guffd and guff load (from `ldd` + `dpkg -S` on Debian 12) ----
FROM debian:12-slim
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libgrpc++1.51 libgrpc29 libprotobuf32 libabsl20220623 libre2-9 libc-ares2 libssl3 zlib1g \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --user-group --home-dir /var/lib/guff --create-home --shell /usr/sbin/nologin guff
COPY --from=build /src/build/release/bin/guffd /src/build/release/bin/guff /usr/local/bin/
COPY deploy/guffd.json /etc/guff/guffd.json
USER 10001:10001
WORKDIR /var/lib/guff
EXPOSE 7777
# guffd ends cleanly on SIGTERM (docker stop): streams end with UNAVAILABLE, --snapshot-out is written.
STOPSIGNAL SIGTERM
# Health: guffd serves grpc.health.v1 (SERVING while up, NOT_SERVING once shutting down), unauthenticated.
# Debian packages no gRPC health client, so the image declares no HEALTHCHECK; with a
# grpc_health_probe binary added to the image it would be
#   HEALTHCHECK --interval=10s --timeout=3s CMD ["grpc_health_probe", "-addr=127.0.0.1:7777", "-tls", "-tls-no-verify"]
# and with the guff client already in the image (an authenticated call, needs a token and the CA):
#   HEALTHCHECK CMD guff snapshot --server 127.0.0.1:7777 --timeout 3 --tls-ca /etc/guff/secret/ca.crt \
#       --tls-server-name guffd --token "$(grep -v '^#' /etc/guff/secret/tokens | head -n1)" > /dev/null
ENTRYPOINT ["/usr/local/bin/guffd"]
# The example config wants /etc/guff/secret/{tokens,tls.crt,tls.key} mounted; for a quick local try:
#   docker run --rm -p 7777:7777 guff/guffd:dev --demo --listen 0.0.0.0:7777
CMD ["--config", "/etc/guff/guffd.json"]
