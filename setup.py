"""Ships the repository's top-level data folders inside the installed package (issue 18).

`pip install .` (not editable) copies only `app/` to site-packages, and the server then lacks its
migrations, pages, seeds and dialogues. The folders stay where they are in the repository; a
built package carries copies in `app/_data/`, which `app.settings.ROOT` prefers when present.
Everything else is in pyproject.toml.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

DATA = ("alembic.ini", "migrations", "frontend", "seeds", "dialogues")


class BuildWithData(build_py):
    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):  # an editable install reads the repository
            return
        target = Path(self.build_lib) / "app" / "_data"
        for name in DATA:
            source, copy = Path(name), target / name
            if source.is_dir():
                skip = shutil.ignore_patterns("__pycache__", "*.pyc")
                shutil.copytree(source, copy, dirs_exist_ok=True, ignore=skip)
            else:
                copy.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(source, copy)


setup(cmdclass={"build_py": BuildWithData})
