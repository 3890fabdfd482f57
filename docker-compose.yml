# The whole service in containers: Redis, the API and the solver workers, the latter two from one Dockerfile.
#   docker compose up --build -d                  # API at http://localhost:8000/
#   docker compose up -d --scale worker=4         # four solver workers against the one Redis
# Times: the solver stops a whole solve at STS_SOLVER_TIME_LIMIT_S (checked at every IPOPT iteration), RQ kills a job
# at STS_JOB_TIMEOUT_S, and the worker's stop grace period is longer than that, so that stopping or scaling down
# lets a running solve finish (warm shutdown) or give its job back to the queue, instead of killing it.

x-sts-image: &sts-image
  build: .
  image: sts-optimizer:latest

x-sts-environment: &sts-environment
  STS_REDIS_URL: redis://redis:6379/0
  STS_QUEUE_NAME: sts-solves
  STS_JOB_TIMEOUT_S: "900"
  STS_SOLVER_TIME_LIMIT_S: "300"

services:
  redis:
    image: redis:7.2-alpine
    # AOF: the queue and the results survive a restart. maxmemory with volatile-lru: under pressure Redis evicts
    # only keys with a TTL (results, seeds, labels, progress: a cache that can be rebuilt), never the queue or a
    # queued job (they have none); with nothing evictable left it refuses writes (the API answers 503). As
    # `sts serve` (STS_REDIS_MAXMEMORY).
    command:
      - redis-server
      - --appendonly
      - "yes"
      - --appendfsync
      - everysec
      - --maxmemory
      - 1gb
      - --maxmemory-policy
      - volatile-lru
    volumes:
      - redis-data:/data
    # No ports: only the api and worker containers reach Redis, on the compose network.
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 10
      start_period: 5s
    restart: unless-stopped

  api:
    <<: *sts-image
    # The API's own protocol closes slow clients (app/server.py, STS_REQUEST_READ_TIMEOUT_S); X-Forwarded-For is
    # ignored (a client must not pick the address its rate limit is kept under). As `sts serve` runs it.
    command:
      - uvicorn
      - app.main:app
      - --host
      - 0.0.0.0
      - --port
      - "8000"
      - --http
      - app.server:DeadlineProtocol
      - --no-proxy-headers
    environment:
      <<: *sts-environment
    ports:
      - "8000:8000"
    depends_on:
      redis:
        condition: service_healthy
    healthcheck:
      test:
        - CMD
        - python
        - -c
        - "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/api/v1/health', timeout=3)"
      interval: 10s
      timeout: 5s
      retries: 3
      start_period: 10s
    restart: unless-stopped

  worker:
    <<: *sts-image
    # One worker process per container: scale with `--scale worker=N` (or run `sts worker` on other machines
    # against the same Redis).
    command: ["sts", "worker"]
    environment:
      <<: *sts-environment
    depends_on:
      redis:
        condition: service_healthy
    # The first SIGINT/SIGTERM is a warm shutdown: the running solve may finish within STS_SHUTDOWN_GRACE_S
    # (330 s), then it goes back on the queue without spending a retry; no new job is taken.
    stop_signal: SIGINT
    # Longer than the longest solve (STS_JOB_TIMEOUT_S = 900 s, after which RQ kills the job anyway).
    stop_grace_period: 16m
    init: true
    restart: unless-stopped

volumes:
  redis-data:
