# docker compose -f docker/compose.yaml up --build
# The service on http://127.0.0.1:8080 (this host only), jobs and results in the volume recoat-data.
services:
  recoat:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    ports:
      - "127.0.0.1:8080:8080"
    volumes:
      - recoat-data:/data
    environment:
      OMP_WAIT_POLICY: PASSIVE
      # RECOAT_TOKEN: change-me
    command: ["--workers", "1", "--max-queue", "64"]
    restart: unless-stopped
    stop_grace_period: 30s
volumes:
  recoat-data:
