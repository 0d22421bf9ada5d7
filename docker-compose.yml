# Production-shaped: PostgreSQL (the truth) and Redis (live events between processes), two or
# more app processes behind nginx, data in a volume. Each app process migrates on start.
# Set APP_AUTH__SECRET_KEY (32+ characters) in the environment or an .env file first:
#   APP_AUTH__SECRET_KEY=$(openssl rand -hex 32) docker compose up -d
# More processes: docker compose up -d --scale app=4
services:
  db:
    image: postgres:15
    environment:
      POSTGRES_USER: insitu
      POSTGRES_PASSWORD: insitu
      POSTGRES_DB: insitu
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U insitu -d insitu"]
      interval: 5s
      timeout: 3s
      retries: 20

  redis:
    image: redis:7
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 20

  app:
    build: .
    depends_on:
      db:
        condition: service_healthy
      redis:
        condition: service_healthy
    environment:
      APP_ENVIRONMENT: production
      APP_DATABASE_URL: postgresql+asyncpg://insitu:insitu@db:5432/insitu
      APP_REDIS_URL: redis://redis:6379/0
      # Believe nginx's X-Forwarded-For: the app port is reachable only on this compose network
      # (no `ports:`), so the only peer is the proxy; without it every client is nginx's address.
      APP_FORWARDED_ALLOW_IPS: "*"
      APP_AUTH__SECRET_KEY: ${APP_AUTH__SECRET_KEY:?set APP_AUTH__SECRET_KEY to a secret of 32+ characters}
      # Reached under another name than localhost (the Host nginx passes on), list it, as JSON:
      # APP_WEB__ALLOWED_HOSTS: '["gym.example", "localhost", "127.0.0.1"]'
    deploy:
      replicas: 2
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/healthz')"]
      interval: 10s
      timeout: 3s
      retries: 5
    restart: unless-stopped

  proxy:
    image: nginx:1.27
    depends_on:
      - app
    volumes:
      - ./deploy/nginx.conf:/etc/nginx/templates/default.conf.template:ro
    environment:  # filled into the template (deploy/nginx.conf)
      NGINX_RESOLVER: 127.0.0.11  # Docker's own DNS: it knows every replica of "app"
      NGINX_PORT: "80"
      INSITU_UPSTREAM: app:8000
    ports:
      - "8000:80"
    restart: unless-stopped

volumes:
  pgdata:
