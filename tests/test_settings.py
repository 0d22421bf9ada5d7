"""Settings: defaults for `make run`, no default secrets elsewhere, SQLite in WAL."""

from __future__ import annotations

from pathlib import Path

import pytest
from pydantic import ValidationError
from sqlalchemy import text

from app.db import create_engine, group_commit
from app.settings import DEFAULT_SECRET_KEY, ROOT, Settings


class TestSettings:
    def test_defaults_work_for_make_run(self, monkeypatch: pytest.MonkeyPatch):
        for name in ("APP_ENVIRONMENT", "APP_DATABASE_URL", "APP_AUTH__SECRET_KEY"):
            monkeypatch.delenv(name, raising=False)
        settings = Settings(_env_file=None)
        assert settings.environment == "development"
        assert settings.database_url == f"sqlite+aiosqlite:///{ROOT / 'var' / 'insitu.db'}"
        assert (settings.host, settings.port) == ("127.0.0.1", 8000)

    def test_environment_variables_with_the_app_prefix_are_read(self, monkeypatch):
        monkeypatch.setenv("APP_PORT", "9001")
        monkeypatch.setenv("APP_PROGRAMME__INCLUDE_COOLDOWN", "false")
        settings = Settings(_env_file=None)
        assert settings.port == 9001
        assert settings.programme.include_cooldown is False

    @pytest.mark.parametrize("environment", ["test", "production"])
    def test_the_default_secret_is_refused_outside_development(self, monkeypatch, environment):
        monkeypatch.delenv("APP_AUTH__SECRET_KEY", raising=False)
        monkeypatch.setenv("APP_ENVIRONMENT", environment)
        with pytest.raises(ValidationError, match="APP_AUTH__SECRET_KEY"):
            Settings(_env_file=None)

    def test_a_short_secret_is_refused_in_production(self, monkeypatch):
        monkeypatch.setenv("APP_ENVIRONMENT", "production")
        monkeypatch.setenv("APP_AUTH__SECRET_KEY", "short")
        with pytest.raises(ValidationError, match="32 characters"):
            Settings(_env_file=None)

    def test_a_secret_of_your_own_is_accepted_in_production(self, monkeypatch):
        monkeypatch.setenv("APP_ENVIRONMENT", "production")
        monkeypatch.setenv("APP_AUTH__SECRET_KEY", "s" * 48)
        assert Settings(_env_file=None).auth.secret_key != DEFAULT_SECRET_KEY


class TestSqlite:
    async def test_sqlite_runs_in_wal_mode_with_full_sync_and_foreign_keys(self, tmp_path: Path):
        engine = create_engine(f"sqlite+aiosqlite:///{tmp_path / 'sub' / 'x.db'}")
        async with engine.connect() as connection:
            journal = (await connection.execute(text("PRAGMA journal_mode"))).scalar()
            synchronous = (await connection.execute(text("PRAGMA synchronous"))).scalar()
            foreign_keys = (await connection.execute(text("PRAGMA foreign_keys"))).scalar()
        await engine.dispose()
        assert journal == "wal"
        assert synchronous == 2  # FULL
        assert foreign_keys == 1
        assert (tmp_path / "sub").is_dir()

    async def test_a_simulations_file_waits_for_no_fsync_on_either_connection(self, tmp_path: Path):
        # durable=False (`insitu simulate`'s file, rebuilt by every run): NORMAL, 1, on the
        # engine's connections and on the group commit's writer alike, which writes on the
        # loop's own thread; WAL kept.
        engine = create_engine(f"sqlite+aiosqlite:///{tmp_path / 'sim.db'}", durable=False)
        async with engine.connect() as connection:
            journal = (await connection.execute(text("PRAGMA journal_mode"))).scalar()
            synchronous = (await connection.execute(text("PRAGMA synchronous"))).scalar()
        writer = group_commit(engine)._thread
        assert writer is not None and writer.inline
        with writer.engine.connect() as connection:
            own = connection.execute(text("PRAGMA synchronous")).scalar()
        await engine.dispose()
        assert (journal, synchronous, own) == ("wal", 1, 1)
