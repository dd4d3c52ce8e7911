# cranetwin on one machine: a Zenoh router, the twin service and a motion
# reference unit emulator publishing an irregular sea for vessel mv-demo.
#
#   CRANETWIN_TOKEN=$(openssl rand -hex 16) docker compose up --build
#
# The service listens on 0.0.0.0 inside its container, so its mutating
# endpoints require the bearer token CRANETWIN_TOKEN (compose refuses to
# start without it). Both published ports bind the host's loopback only;
# change "127.0.0.1:" to expose them.
#
# Nothing scouts: every Zenoh node names the router tcp/zenohd:7447, and
# multicast and gossip scouting are off in each configuration.
# tests/compose.rs checks this file against the code.

name: cranetwin

services:
  zenohd:
    # Same version as the zenoh crate in Cargo.lock.
    image: eclipse/zenoh:1.10.2
    command: ["-c", "/config/zenohd.json5"]
    volumes:
      - ./config/zenohd.json5:/config/zenohd.json5:ro
    ports:
      - "127.0.0.1:7447:7447"
    restart: unless-stopped

  cranetwin:
    build: .
    image: cranetwin:local
    command:
      - cranetwin
      - serve
      - --listen
      - 0.0.0.0:8080
      - --db
      - /data/cranetwin.db
      - --zenoh-config
      - /config/cranetwin-compose.json5
    environment:
      CRANETWIN_TOKEN: ${CRANETWIN_TOKEN:?set CRANETWIN_TOKEN, the bearer token of the mutating endpoints}
    volumes:
      - cranetwin-data:/data
      - ./config/cranetwin-compose.json5:/config/cranetwin-compose.json5:ro
    ports:
      - "127.0.0.1:8080:8080"
    depends_on:
      - zenohd
    # SIGTERM: running runs are flushed and marked stopped.
    stop_grace_period: 30s
    restart: unless-stopped

  motion-feed:
    # The same image (built once, from the same Dockerfile).
    build: .
    image: cranetwin:local
    # A peer that connects to the router and listens nowhere (motion-feed's
    # --connect builds a configuration with scouting off); it retries in
    # the background until the router answers.
    command:
      - motion-feed
      - --vessel
      - mv-demo
      - --connect
      - tcp/zenohd:7447
      - --rate-hz
      - "20"
      - --sea
      - irregular
      - --hs-m
      - "2.0"
      - --tp-s
      - "8.0"
      - --seed
      - "1"
    depends_on:
      - zenohd
    restart: unless-stopped

volumes:
  cranetwin-data:
