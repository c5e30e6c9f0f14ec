# hst in a container image, for the campaign recipes of the README
# (Kubernetes, or Slurm with a container runtime):
#
#   docker build -t registry.example.com/hst:0.1.0 .
#   docker push registry.example.com/hst:0.1.0
#
# The build stage is the README's `cargo install --path . --locked`; the image
# holds the `hst` binary only (scenarios, sweeps and gains are built in).
FROM rust:1.95-slim-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo install --path . --locked --root /opt/hst

FROM debian:bookworm-slim
COPY --from=build /opt/hst/bin/hst /usr/local/bin/hst
WORKDIR /data
CMD ["hst", "--help"]
