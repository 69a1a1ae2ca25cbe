# The image of docs/sweeps.md's Kubernetes example: the repository's scenarios and a
# release build at /morphsim. `docker build -t morphsim:local .` from the repository root.
FROM rust:1-bookworm AS build
WORKDIR /morphsim
COPY . .
RUN cargo build --release --locked --bin morphsim

FROM debian:bookworm-slim
WORKDIR /morphsim
COPY --from=build /morphsim/missions missions
COPY --from=build /morphsim/target/release/morphsim target/release/morphsim
ENTRYPOINT []
