"""A laptop speaker as the robot: speech through Debian's `espeak-ng`, nothing else."""

from __future__ import annotations

import asyncio
import shutil

from app.robot.vocabulary import SAY


class EspeakRobot:
    name = "espeak"
    capabilities = frozenset({SAY})

    def __init__(self, *, executable: str = "espeak-ng", words_per_minute: int = 160) -> None:
        found = shutil.which(executable)
        if found is None:
            raise RuntimeError(f"{executable} is not installed (apt-get install espeak-ng)")
        self.executable = found
        self.words_per_minute = words_per_minute
        self._speaking: asyncio.subprocess.Process | None = None

    async def say(self, text: str) -> None:
        # Speech starts and runs on; a new utterance cuts off one still going.
        if self._speaking is not None and self._speaking.returncode is None:
            self._speaking.terminate()
        self._speaking = await asyncio.create_subprocess_exec(
            self.executable, "-s", str(self.words_per_minute), "--", text
        )

    async def animate(self, name: str) -> None:
        raise NotImplementedError  # not in capabilities: never called

    async def lean(self, direction: str) -> None:
        raise NotImplementedError

    async def eye_colour(self, colour: str) -> None:
        raise NotImplementedError
