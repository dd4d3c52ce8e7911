# The image docker-compose.yml runs: the `cranetwin` service and the
# `motion-feed` emulator, built from this workspace.
#
#   docker build -t cranetwin:local .
#
# Two stages: a Rust toolchain builds the release binaries (sqlx's SQLite
# is compiled in, so the runtime needs no libsqlite3); a slim Debian of the
# same release runs them (same glibc), as an unprivileged user.

# The toolchain must be at least the newest rust-version among the locked
# dependencies (1.89 at the time of writing); 1.95 is what CI uses.
ARG RUST_VERSION=1.95
ARG DEBIAN_RELEASE=trixie

FROM rust:${RUST_VERSION}-slim-${DEBIAN_RELEASE} AS build
# x86-64 builds take the x86-64-v3 level, as .cargo/config.toml does (a
# build argument is in the environment of RUN, where cargo reads it). For
# an older CPU:
#   --build-arg CARGO_TARGET_X86_64_UNKNOWN_LINUX_GNU_RUSTFLAGS="-C target-cpu=x86-64"
ARG CARGO_TARGET_X86_64_UNKNOWN_LINUX_GNU_RUSTFLAGS="-C target-cpu=x86-64-v3"
WORKDIR /src
COPY . .
# The registry and target caches persist between builds (BuildKit); the
# binaries are copied out of the target cache, which is not in the layer.
RUN --mount=type=cache,target=/usr/local/cargo/registry \
    --mount=type=cache,target=/src/target \
    cargo build --release --locked -p cranetwin -p motion-feed \
    && mkdir -p /out \
    && cp target/release/cranetwin target/release/motion-feed /out/

FROM debian:${DEBIAN_RELEASE}-slim AS runtime
RUN useradd --system --uid 10001 --user-group --home-dir /data --shell /usr/sbin/nologin cranetwin \
    && mkdir -p /data /config \
    && chown cranetwin:cranetwin /data
COPY --from=build /out/cranetwin /out/motion-feed /usr/local/bin/
USER cranetwin
WORKDIR /data
# The store (cranetwin.db and its WAL) lives here; compose mounts a volume.
VOLUME /data
EXPOSE 8080
# Beyond loopback the service refuses to start without a bearer token:
# give CRANETWIN_TOKEN, and a Zenoh configuration (ZENOH_CONFIG) that
# listens where the network can reach it; docker-compose.yml does both.
CMD ["cranetwin", "serve", "--listen", "0.0.0.0:8080", "--db", "/data/cranetwin.db"]
