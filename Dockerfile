FROM python:3.11-slim
WORKDIR /srv/insitu
COPY pyproject.toml setup.py MANIFEST.in README.md alembic.ini ./
COPY app ./app
COPY migrations ./migrations
COPY seeds ./seeds
COPY dialogues ./dialogues
COPY frontend ./frontend
# Not editable: the wheel carries the migrations, pages, seeds and dialogues (setup.py), so the
# image runs what `pip install .` gives anyone, and the sources can go.
RUN pip install --no-cache-dir . && rm -rf /srv/insitu/* \
    && useradd --system --uid 10001 --home-dir /srv/insitu insitu \
    && mkdir -p /srv/insitu/var && chown insitu /srv/insitu/var
USER insitu
# Production refuses the development secret and demo data; compose passes the real secret.
ENV APP_ENVIRONMENT=production APP_HOST=0.0.0.0 APP_PORT=8000
EXPOSE 8000
# `insitu serve` applies the migrations, seeds an empty database, then serves. On SIGTERM it
# hands its live sessions to another replica (with APP_REDIS_URL), then exits.
STOPSIGNAL SIGTERM
CMD ["insitu", "serve"]
