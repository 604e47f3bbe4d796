# rivetd and the integration suite against it. From the repository root:
#   docker compose -f docker/compose.yaml up -d rivetd                 # the server alone
#   docker compose -f docker/compose.yaml run --rm integration         # the suite against it
#   docker compose -f docker/compose.yaml up --abort-on-container-exit --exit-code-from integration
# make image-test runs this stack (Docker or podman-compose) and checks it (docker/image-test.sh).
# Paths are relative to this folder; the build context is the repository (.dockerignore).
name: rivet

services:
  rivetd:
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: runtime
    image: rivet/rivetd:dev
    # A simulated camera showing the nominal rivet: what Capture measures without a real head,
    # and the scene the integration suite expects of the server's camera.
    command: ["--camera", "simulated", "--camera-scene", "nominal"]
    environment:
      RIVETD_LISTEN: 0.0.0.0:50051
      # Plaintext beyond the container's loopback, with full access for whoever reaches it: the
      # integration service calibrates through it. Fit only for this stack, whose port is published
      # on the host's loopback alone; a plant serves mutual TLS with a policy (docs/service.md).
      RIVETD_ALLOW_INSECURE_REMOTE: "1"
      RIVETD_DATABASE: /var/lib/rivet/rivet.db
      RIVETD_LOG_FORMAT: json
    volumes:
      - rivet-data:/var/lib/rivet
    ports:
      # Published on the host's loopback only; choose otherwise deliberately (and add TLS).
      # RIVET_HOST_PORT: another host port (docker/image-test.sh takes a free one).
      - "127.0.0.1:${RIVET_HOST_PORT:-50051}:50051"
    # tini as PID 1: signals reach rivetd, which then stops cleanly.
    init: true
    # The image's HEALTHCHECK (rivetctl health), restated so that it reads here.
    healthcheck:
      test: ["CMD-SHELL", "rivetctl --address 127.0.0.1:50051 --timeout 3 health || exit 1"]
      interval: 10s
      timeout: 5s
      start_period: 20s
      retries: 3
    restart: unless-stopped

  integration:
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: test
    image: rivet/rivet-test:dev
    depends_on:
      rivetd:
        condition: service_healthy
    environment:
      # The suite talks to this server instead of starting its own on loopback.
      RIVET_TEST_ADDRESS: rivetd:50051
    command: ["ctest", "--preset", "release", "-L", "integration"]

volumes:
  rivet-data:
