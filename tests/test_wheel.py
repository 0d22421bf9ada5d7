"""Issue 18: `pip install .` (not editable) gives a working server. The wheel carries the
migrations, pages, seeds and dialogues; installed into a fresh venv and run from a folder with
no repository around it, it migrates an empty database and serves the tablet's page."""

from __future__ import annotations

import shutil
import site
import subprocess
import sys
from pathlib import Path

import httpx

from app.bench import process
from tests.conftest import TEST_SECRET

REPO = Path(__file__).resolve().parent.parent
# What a build reads: the package, the data it ships and the files that say how.
SOURCES = ("app", "migrations", "frontend", "seeds", "dialogues")
FILES = ("alembic.ini", "pyproject.toml", "setup.py", "MANIFEST.in", "README.md")


def build_and_install(tmp: Path) -> Path:
    """The wheel of a copy of this checkout, installed in a fresh venv; its `insitu`."""
    source = tmp / "source"
    skip = shutil.ignore_patterns("__pycache__", "*.pyc")
    for name in SOURCES:
        shutil.copytree(REPO / name, source / name, ignore=skip)
    for name in FILES:
        shutil.copy2(REPO / name, source / name)
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run([*pip, "wheel", "--no-deps", "-w", tmp / "dist", source], check=True)
    (wheel,) = (tmp / "dist").glob("insitu-*.whl")
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", venv], check=True)
    python = venv / "bin" / "python"
    subprocess.run([*pip, "--python", python, "install", "--no-deps", wheel], check=True)
    # The dependencies are this test venv's (no index needed); insitu itself is the wheel's,
    # first on the path: the test venv's editable finder is a .pth this line does not run.
    target = subprocess.run(
        [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    (Path(target) / "test-venv-deps.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    return venv / "bin" / "insitu"


def test_an_installed_wheel_migrates_and_serves(tmp_path: Path) -> None:
    insitu = build_and_install(tmp_path)
    where = subprocess.run(
        [insitu.parent / "python", "-c", "import app; print(app.__file__)"],
        check=True,
        capture_output=True,
        text=True,
        cwd=tmp_path,
    ).stdout
    assert where.startswith(str(tmp_path / "venv")), where  # not this checkout's app/
    run = tmp_path / "run"
    run.mkdir()
    database = run / "insitu.db"
    env = {
        "APP_ENVIRONMENT": "development",
        "APP_AUTH__SECRET_KEY": TEST_SECRET,
        "APP_DATABASE_URL": f"sqlite+aiosqlite:///{database}",
    }
    server, url = process.serve(env, command=[str(insitu)], cwd=run)
    try:
        page = httpx.get(f"{url}/teach")
        assert page.status_code == 200 and "<html" in page.text.lower()
        assert httpx.get(f"{url}/static/teach.js").status_code == 200
        assert httpx.get(f"{url}/readyz").status_code == 200  # at the head migration
        assert len(httpx.get(f"{url}/api/programme").json()) > 0  # seeded from seeds/
    finally:
        process.stop(server)
    assert database.is_file()
