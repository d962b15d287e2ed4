# Image2Mesh behind a reverse proxy: PostgreSQL as the registry, two service replicas sharing one
# bundle store, nginx in front. From the repository root:
#
#   docker/make-secrets                  (once: the admin token and the database password)
#   docker compose -f docker/compose.yaml up -d --build
#   curl -F image=@car.jpg -F category=car http://localhost:8080/reconstruct -o car.glb
#
# A version pushed or activated through either replica is served by both within a second
# (PostgreSQL LISTEN/NOTIFY, with a 1 s poll behind it). Scale with
# `docker compose -f docker/compose.yaml up -d --scale image2mesh=4` and then
# `docker compose -f docker/compose.yaml restart proxy` (nginx resolves the replicas at its start).
name: image2mesh

services:
  db:
    image: postgres:17-bookworm
    environment:
      POSTGRES_USER: image2mesh
      POSTGRES_DB: image2mesh
      POSTGRES_PASSWORD_FILE: /run/secrets/db_password
    secrets:
      - db_password
    volumes:
      - db-data:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "image2mesh", "-d", "image2mesh"]
      interval: 5s
      timeout: 3s
      retries: 10
    restart: unless-stopped

  image2mesh:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: image2mesh:latest
    deploy:
      replicas: 2
    environment:
      IMAGE2MESH_DATABASE_URL_FILE: /run/secrets/database_url
      IMAGE2MESH_ADMIN_TOKEN_FILE: /run/secrets/admin_token
      IMAGE2MESH_REGISTRY_SYNC_SECONDS: "1"
      IMAGE2MESH_LOG_JSON: "true"
    secrets:
      - database_url
      - admin_token
    volumes:
      # the bundle store, shared by every replica (the registry in PostgreSQL says what is in it)
      - store:/var/lib/image2mesh
    depends_on:
      db:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "python", "-c",
             "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/readyz', timeout=4)"]
      interval: 10s
      timeout: 5s
      start_period: 60s
      retries: 3
    restart: unless-stopped

  proxy:
    image: nginx:1.27-alpine
    ports:
      - "8080:80"
    volumes:
      - ./nginx.conf:/etc/nginx/nginx.conf:ro
    depends_on:
      image2mesh:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "wget", "-q", "-O", "/dev/null", "http://127.0.0.1/healthz"]
      interval: 10s
      timeout: 5s
      retries: 3
    restart: unless-stopped

secrets:
  admin_token:
    file: ./secrets/admin_token
  db_password:
    file: ./secrets/db_password
  database_url:
    file: ./secrets/database_url

volumes:
  db-data:
  store:
