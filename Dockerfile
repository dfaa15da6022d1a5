# woundsim: one image for the API and the workers (docker-compose.yml picks the command).
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    WOUNDSIM_NUMBA_CACHE=/var/cache/woundsim/numba \
    MPLBACKEND=Agg \
    WOUNDSIM_DATA_DIR=/data

WORKDIR /srv/woundsim
COPY . .
# editable: the API finds web/ and its migrations next to the code
RUN pip install -e . \
 && useradd --system --uid 1000 --home-dir /srv/woundsim woundsim \
 && mkdir -p /data /var/cache/woundsim/numba \
 && chown -R woundsim /data /var/cache/woundsim

USER woundsim
VOLUME ["/data"]
EXPOSE 8000
# API only; workers run as their own service (see docker-compose.yml)
CMD ["woundsim", "serve", "--host", "0.0.0.0", "--port", "8000", "--workers", "0"]
