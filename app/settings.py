"""One place for configuration: environment variables with the `APP_` prefix."""

from __future__ import annotations

from functools import lru_cache
from importlib.metadata import entry_points
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, Field, field_validator, model_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

_PACKAGE = Path(__file__).resolve().parent
# Where alembic.ini, migrations/, frontend/, seeds/ and dialogues/ are: the repository's own from
# a checkout or an editable install; copies inside the package from a wheel (setup.py ships them
# to app/_data, since site-packages has no repository around it: issue 18).
_SHIPPED = _PACKAGE / "_data"
ROOT = _SHIPPED if (_SHIPPED / "alembic.ini").is_file() else _PACKAGE.parent
# Writable files (the SQLite database): the checkout's var/, or var/ where an installed server runs.
VAR = Path("var").resolve() if ROOT is _SHIPPED else ROOT / "var"

# Refused outside development: a study's tokens must not be signed with a key from the repository.
DEFAULT_SECRET_KEY = "insitu-development-secret-change-me"


class ProgrammeSettings(BaseModel):
    # The NHS plan ends every run with a 5-minute cool-down walk, but it is optional.
    include_cooldown: bool = True


class AuthSettings(BaseModel):
    secret_key: str = DEFAULT_SECRET_KEY
    # A gym session lasts under an hour; a shift is about eight.
    token_minutes: int = Field(default=8 * 60, ge=1)
    login_attempts: int = Field(default=5, ge=1)  # failed sign-ins per email in the window
    login_window_s: float = Field(default=60.0, gt=0)
    # Pages on other origins may not open the websocket (a browser sends Origin); add any
    # front end served elsewhere here, e.g. ["https://tablet.gym.example"].
    allowed_origins: list[str] = []
    # Kiosks and robot pages that say `kiosk: true` without pairing: handy on a laptop, refused
    # in production unless set (None: open outside production only).
    open_kiosk: bool | None = None
    # Open sockets per staff account or device, in each server process: a page holds one, so a
    # kiosk or a robot needs one or two (a reload's old socket closing), an instructor with a
    # tablet and a laptop under ten. 32 leaves room; the 33rd is refused (close code 4029)
    # instead of each costing the server a task and a queue (issue 31: 3,000 on one kiosk token
    # were accepted). The bench's servers, one sign-in for every tablet, set more.
    sockets_per_principal: int = Field(default=32, ge=1)


class WebSettings(BaseModel):
    # The names this server answers to (the Host header); anything else gets 400, which stops
    # DNS rebinding: a page on rebind.evil that re-resolves to 127.0.0.1 still says
    # `Host: rebind.evil`. `insitu serve --host` adds the address it binds. Behind a proxy, add
    # the public name, e.g. APP_WEB__ALLOWED_HOSTS='["gym.example", "localhost"]'.
    allowed_hosts: list[str] = ["localhost", "127.0.0.1", "[::1]"]


# The shipped learners' names (app/learning/registry.py's CLASSIFIERS: tests/test_plugins.py
# holds the two equal), here so that a setting is checked without importing the learners (numpy),
# and without an arrow up the part map from settings to learning.
SHIPPED_LEARNERS = ("knn", "mlp", "timing", "tree")


def known_learners() -> list[str]:
    """Every learner that can be named: the shipped ones and the installed plug-ins."""
    plugins = {point.name for point in entry_points(group="insitu.learners")}
    return sorted({*SHIPPED_LEARNERS, *plugins})


def check_learner(name: str) -> str:
    """`name` if a learner of that name is shipped or installed, else a ValueError naming them."""
    known = known_learners()
    if name in known:
        return name
    raise ValueError(f"unknown classifier {name!r}; known: {', '.join(known)}")


class SessionSettings(BaseModel):
    # The paper's safety limit was 10 s between suggestions; its phase 3 used 30 s.
    min_interval_s: float = Field(default=10.0, ge=0)
    timeout_s: float = Field(default=6.0, gt=0)  # then the suggestion is passively accepted
    lead_s: float = Field(default=15.0, ge=0)  # runs and walks are announced this early
    learn_when_autonomous: bool = False
    # The moderator's two rules against nagging (issue 23, item 2; app/moderation/moderator.py).
    # No learner check-in within this of one: a check-in just answered is not asked again (the
    # PRE question was asked at 132 s, answered at 141 s, suggested again at 143 s and 157 s).
    # Two minutes is about one run and walk of the early weeks: the next comes with a new one.
    check_in_rest_s: float = Field(default=120.0, ge=0, le=3600)
    # Timed-out suggestions in a row lengthen the gap before the next (11 of six minutes'
    # suggestions ran by timing out).
    timeout_backoff: bool = True
    # A learner suggestion that no instructor's screen showed is logged `unseen` at its timeout
    # and neither runs nor teaches (issue 33: with two runners, 6 of 9 ran unseen). Off: the
    # paper's passive acceptance for every timeout.
    unseen_never_runs: bool = True
    # tree learns *when* (issue 16; timing was its first try); knn is the paper's Algorithm 3,
    # mlp its trial
    # Or a plug-in's: any `insitu.learners` entry point (app/learning/registry.py)
    classifier: str = "tree"
    disabled_features: list[str] = []  # e.g. ["lip_pull", "mouth_open"]
    simulated_sensors: bool = True

    @field_validator("classifier")
    @classmethod
    def _known_learner(cls, name: str) -> str:
        return check_learner(name)


class RosSettings(BaseModel):
    """A ROS robot over rosbridge (app/robot/ros.py); sensor topics are off unless named."""

    url: str = "ws://localhost:9090"  # rosbridge_server's default port
    heart_rate_topic: str | None = None  # std_msgs/Float32, beats a minute
    speed_topic: str | None = None  # std_msgs/Float32, m/s (REP-103: SI units)
    face_topic: str | None = None  # hri_msgs/FacialActionUnits, e.g. /humans/faces/<id>/facs
    # The face node's top intensity: ROS4HRI's are normalised to 1; a node that forwards
    # OpenFace's own 0-5 as they are needs 5.
    face_intensity_max: float = Field(default=1.0, gt=0)


class RobotSettings(BaseModel):
    # Another name: an adapter a package registers under the `insitu.robots` entry point.
    kind: str = Field(default="virtual", pattern=r"^[a-z0-9_-]{1,32}$")
    url: str = "tcp://pepper.local:9559"  # for pepper: the NAOqi address
    timeout_s: float = Field(default=3.0, gt=0)
    # Its animations, eye colours and leans: seeds/robots/<profile>.json or a file's path
    # (None: the file named like the kind, e.g. pepper.json).
    profile: str | None = None
    ros: RosSettings = RosSettings()


class NonogramSettings(BaseModel):
    """The nonogram tutor (paper 001): the protocol's puzzles, the user model's thresholds, Exp3."""

    pre_level: Literal["easy", "medium", "hard"] = "medium"
    interaction: list[Literal["easy", "medium", "hard"]] = ["medium"] * 7
    post_level: Literal["easy", "medium", "hard"] = "medium"
    move_s: float = Field(default=20.0, gt=0)  # T: a move or pause longer than this is difficulty
    set_n: int = Field(default=5, ge=1)  # N: moves in a set
    set_s: float = Field(default=45.0, gt=0)  # a set slower than this is difficulty
    calm_s: float = Field(default=20.0, ge=0)  # quiet time after the robot acts
    # thompson: Thompson sampling with an empirical-Bayes prior (issue 25); exp3: the paper's
    policy: Literal["thompson", "exp3"] = "thompson"
    gamma: float = Field(default=0.1, ge=0, le=1)
    horizon: int = Field(default=200, ge=1)  # T of Algorithm 1: rounds Exp3 learns for


class CompanionSettings(BaseModel):
    """The activity companion (paper 002): session length, who picks, when to ask, Boltzmann."""

    session_s: float = Field(default=1200.0, gt=0)  # at least 20 minutes (Section 4.3)
    user_picks: float = Field(default=0.5, ge=0, le=1)  # the user chooses half the turns
    ask_combined: float = Field(default=0.5, ge=0, le=1)  # C3 asks for a rating half the time
    temperature: float = Field(default=5.0, gt=0)
    bonus: float = Field(default=1.0, ge=0)  # the less-visited bonus; 0 turns it off
    alpha: float = Field(default=0.5, gt=0, le=1)
    menu_s: float = Field(default=60.0, gt=0)
    confirm_s: float = Field(default=30.0, gt=0)
    rating_s: float = Field(default=60.0, gt=0)
    time_scale: float = Field(default=1.0, gt=0, le=1)  # shorter activities, for demonstrations


class Settings(BaseSettings):
    model_config = SettingsConfigDict(
        env_prefix="APP_", env_nested_delimiter="__", env_file=".env", extra="ignore"
    )

    environment: Literal["development", "test", "production"] = "development"
    database_url: str = f"sqlite+aiosqlite:///{VAR / 'insitu.db'}"
    host: str = "127.0.0.1"
    port: int = Field(default=8000, ge=1, le=65535)
    seed_demo_data: bool = True
    # Several server processes: Redis carries the live events between them (None: one process,
    # the in-memory hub). Sessions then have one owner each, by lease (app/sessions/leases.py).
    redis_url: str | None = None
    redis_prefix: str = "insitu"
    # The proxies whose X-Forwarded-For / X-Forwarded-Proto `insitu serve` believes (uvicorn's
    # `forwarded_allow_ips`: comma-separated addresses or networks, e.g. "10.0.0.5"). Empty:
    # nobody's, so a client on this machine cannot pose as many addresses to the login limits.
    forwarded_allow_ips: str = ""
    # Logging (app/kit/logs.py): text for a terminal, json for a log collector.
    log_format: Literal["text", "json"] = "text"
    log_level: Literal["DEBUG", "INFO", "WARNING", "ERROR"] = "INFO"
    # Prometheus /metrics is served only to this bearer token (unset: /metrics is a 404).
    metrics_token: str | None = None
    auth: AuthSettings = AuthSettings()
    web: WebSettings = WebSettings()
    programme: ProgrammeSettings = ProgrammeSettings()
    session: SessionSettings = SessionSettings()
    robot: RobotSettings = RobotSettings()
    nonogram: NonogramSettings = NonogramSettings()
    companion: CompanionSettings = CompanionSettings()

    @model_validator(mode="after")
    def _refuse_default_secrets(self) -> Settings:
        if self.environment != "development" and self.auth.secret_key == DEFAULT_SECRET_KEY:
            raise ValueError(
                "APP_AUTH__SECRET_KEY is the repository default; set a secret of your own "
                f"outside development (APP_ENVIRONMENT={self.environment})"
            )
        if self.environment != "development" and len(self.auth.secret_key) < 32:
            raise ValueError("APP_AUTH__SECRET_KEY must be at least 32 characters")
        if self.auth.open_kiosk is None:
            self.auth.open_kiosk = self.environment != "production"
        return self


@lru_cache
def get_settings() -> Settings:
    """The process-wide settings, read once from the environment."""
    return Settings()
