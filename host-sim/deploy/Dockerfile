# The image the Kubernetes manifest runs: the host-sim binary and the system OpenBLAS it links.
#   docker build -f host-sim/deploy/Dockerfile -t host-sim:latest .      (from the repository root)
FROM rust:1-bookworm AS build
RUN apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libopenblas-dev
WORKDIR /src
COPY . .
RUN cargo build --release -p host-sim && cp target/release/host-sim /usr/local/bin/host-sim

FROM debian:bookworm-slim
RUN apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libopenblas0 \
    && rm -rf /var/lib/apt/lists/*
COPY --from=build /usr/local/bin/host-sim /usr/local/bin/host-sim
# Shipped scenario and arm names resolve at the paths the binary was built from.
COPY --from=build /src/host-sim/scenarios /src/host-sim/scenarios
COPY --from=build /src/host-sim/arms /src/host-sim/arms
ENTRYPOINT []
