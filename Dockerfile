FROM python:3.11-slim
WORKDIR /srv/insitu
COPY pyproject.toml README.md alembic.ini ./
COPY app ./app
COPY migrations ./migrations
COPY seeds ./seeds
COPY dialogues ./dialogues
COPY frontend ./frontend
RUN pip install --no-cache-dir -e .
ENV APP_HOST=0.0.0.0 APP_PORT=8000
EXPOSE 8000
# `insitu serve` applies the migrations, seeds an empty database, then serves.
CMD ["insitu", "serve"]
