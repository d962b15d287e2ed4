# syntax=docker/dockerfile:1
# The Image2Mesh service image: the package without torch (its main dependencies only), serving the
# bundles shipped in models/ and whatever is pushed to it later.
#
#   docker build -f docker/Dockerfile -t image2mesh .            (from the repository root)
#   docker run -p 8000:8000 -e IMAGE2MESH_ADMIN_TOKEN=... -v image2mesh-data:/var/lib/image2mesh image2mesh
#
# Settings are IMAGE2MESH_* environment variables (service/settings.py); the registry database and
# the bundle store live in the volume /var/lib/image2mesh.

FROM python:3.11-slim-bookworm AS build
ENV PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1
WORKDIR /src
RUN python -m venv /opt/venv
# the service's lock (every package pinned with its hashes; no torch), then the package itself
# without extras or dependencies, built by the locked setuptools
COPY requirements/service.txt ./requirements/
RUN /opt/venv/bin/pip install --no-cache-dir --require-hashes --no-deps -r requirements/service.txt
COPY pyproject.toml README.md ./
COPY service ./service
COPY training ./training
RUN /opt/venv/bin/pip install --no-cache-dir --no-deps --no-build-isolation .

FROM python:3.11-slim-bookworm
RUN useradd --system --uid 10001 --home-dir /var/lib/image2mesh --create-home image2mesh
COPY --from=build /opt/venv /opt/venv
COPY models /opt/image2mesh/models
ENV PATH=/opt/venv/bin:$PATH \
    PYTHONUNBUFFERED=1 \
    IMAGE2MESH_HOST=0.0.0.0 \
    IMAGE2MESH_PORT=8000 \
    IMAGE2MESH_DATA_DIR=/var/lib/image2mesh \
    IMAGE2MESH_MODELS_DIR=/opt/image2mesh/models
USER 10001
WORKDIR /var/lib/image2mesh
VOLUME ["/var/lib/image2mesh"]
EXPOSE 8000
HEALTHCHECK --interval=30s --timeout=5s --start-period=60s --retries=3 \
    CMD ["python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=4)"]
CMD ["image2mesh", "serve"]
