# dct-hil: the bench and the reference TCU in one image.
# Build from the repository root:  docker build -f docker/Dockerfile -t dct-hil .
FROM python:3.11-slim

LABEL org.opencontainers.image.title="dct-hil" \
      org.opencontainers.image.description="HIL bench for dual-clutch transmission control units over CAN"

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    MPLBACKEND=Agg

WORKDIR /opt/dct-hil
COPY pyproject.toml README.md ./
COPY hil ./hil
COPY plant ./plant
COPY dbc ./dbc
COPY scenarios ./scenarios
RUN pip install --no-cache-dir . \
    && useradd --create-home --uid 1000 hil

USER 1000
WORKDIR /home/hil
ENTRYPOINT ["hil"]
CMD ["--help"]
