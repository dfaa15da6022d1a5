# woundsim on several containers: PostgreSQL holds the queue, the API serves, workers run cases.
#   WOUNDSIM_TOKENS=alice:$(openssl rand -hex 16) docker compose up -d --scale worker=4
# The API listens on a network address, so WOUNDSIM_TOKENS is required. Results live on the shared
# `results` volume, mounted at the same path in the API and every worker.
x-db: &db
  DATABASE_URL: postgresql+psycopg://woundsim:${POSTGRES_PASSWORD:-woundsim}@postgres:5432/woundsim
  WOUNDSIM_DATA_DIR: /data
  WOUNDSIM_LEASE_S: ${WOUNDSIM_LEASE_S:-30}
  WOUNDSIM_MAX_ATTEMPTS: ${WOUNDSIM_MAX_ATTEMPTS:-3}
  WOUNDSIM_LOG_LEVEL: ${WOUNDSIM_LOG_LEVEL:-INFO}

services:
  postgres:
    image: postgres:15
    environment:
      POSTGRES_USER: woundsim
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-woundsim}
      POSTGRES_DB: woundsim
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U woundsim -d woundsim"]
      interval: 5s
      timeout: 5s
      retries: 20
    restart: unless-stopped

  api:
    build: .
    image: woundsim:latest
    command: ["woundsim", "serve", "--host", "0.0.0.0", "--port", "8000", "--workers", "0"]
    environment:
      <<: *db
      WOUNDSIM_TOKENS: ${WOUNDSIM_TOKENS:?set WOUNDSIM_TOKENS=name:token,... to serve on a network}
      WOUNDSIM_MAX_ELEMENTS: ${WOUNDSIM_MAX_ELEMENTS:-3000000}
    ports:
      - "${WOUNDSIM_PORT:-8000}:8000"
    volumes:
      - results:/data
    depends_on:
      postgres:
        condition: service_healthy
    restart: unless-stopped

  worker:
    build: .
    image: woundsim:latest
    command: ["woundsim-worker", "--processes", "1", "--grace-s", "20"]
    environment:
      <<: *db
      WOUNDSIM_THREADS: ${WOUNDSIM_THREADS:-}
      WOUNDSIM_SOLVER_NICE: ${WOUNDSIM_SOLVER_NICE:-10}
      WOUNDSIM_WARM_SOLVER: ${WOUNDSIM_WARM_SOLVER:-1}
    volumes:
      - results:/data
    depends_on:
      postgres:
        condition: service_healthy
      api:
        condition: service_started
    stop_grace_period: 30s      # longer than --grace-s: a case may finish, else its lease is released
    restart: unless-stopped

volumes:
  pgdata:
  results:
