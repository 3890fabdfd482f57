# One image for the API and the workers (docker-compose.yml runs it as both).
# The worker compiles the solver's generated C code, so the image carries gcc; the compiled libraries for the
# default node count are built here, once, so a new worker container starts in seconds instead of a minute.
FROM python:3.11-slim-bookworm

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    STS_CACHE_DIR=/var/cache/sts-optimizer

RUN apt-get update \
    && apt-get install -y --no-install-recommends gcc libc6-dev \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --create-home --uid 10001 sts \
    && mkdir -p "$STS_CACHE_DIR" /srv/sts \
    && chown sts:sts "$STS_CACHE_DIR" /srv/sts

WORKDIR /srv/sts

# Dependencies first (their layer is reused while only the code changes), read from pyproject.toml itself: the
# runtime ones only, at the versions requirements.lock pins (as constraints: the lock holds the test tools too).
COPY pyproject.toml README.md requirements.lock ./
RUN python -c "import tomllib; print('\n'.join(tomllib.load(open('pyproject.toml', 'rb'))['project']['dependencies']))" \
        > /tmp/requirements.txt \
    && pip install -c requirements.lock -r /tmp/requirements.txt

COPY solver ./solver
COPY worker ./worker
COPY app ./app
COPY frontend ./frontend
# Editable, like ./scripts/install: the pages are read from ./frontend next to the code.
RUN pip install --no-deps -e . && chown -R sts:sts /srv/sts

USER sts
# Build and compile the NLP for the default node count (and its coarse grid) into STS_CACHE_DIR.
RUN python -c "from solver.api import prepare; prepare(100)"

EXPOSE 8000
CMD ["sts", "worker"]
