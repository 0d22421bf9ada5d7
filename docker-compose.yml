# Production-shaped: PostgreSQL with a health check, the app migrating on start, data in a volume.
# Set APP_AUTH__SECRET_KEY (32+ characters) in the environment or an .env file first:
#   APP_AUTH__SECRET_KEY=$(openssl rand -hex 32) docker compose up -d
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

  app:
    build: .
    depends_on:
      db:
        condition: service_healthy
    environment:
      APP_ENVIRONMENT: production
      APP_DATABASE_URL: postgresql+asyncpg://insitu:insitu@db:5432/insitu
      APP_AUTH__SECRET_KEY: ${APP_AUTH__SECRET_KEY:?set APP_AUTH__SECRET_KEY to a secret of 32+ characters}
    ports:
      - "8000:8000"
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/healthz')"]
      interval: 10s
      timeout: 3s
      retries: 5
    restart: unless-stopped

volumes:
  pgdata:
