"""The one error type the bake reports: a file and what is wrong with it, on one line."""

from __future__ import annotations

from pathlib import Path


class BakeError(Exception):
    """Bad input or a failed step. `str()` is the one line the CLI prints."""

    def __init__(self, path: Path | str, problem: str) -> None:
        self.path = Path(path)
        self.problem = " ".join(str(problem).split())  # always one line
        super().__init__(f"{self.path}: {self.problem}")

    def __reduce__(self):  # pickled as its parts: a Dask worker's error reaches the client whole
        return (BakeError, (self.path, self.problem))


class BakeErrors(BakeError):
    """Several problems found at once (a .blend checked against the contract); one line each.

    `str()` is the lines joined by newlines; `errors` holds them as BakeErrors.
    """

    def __init__(self, errors: list[BakeError]) -> None:
        super().__init__(errors[0].path, errors[0].problem)
        self.errors = errors
        self.args = ("\n".join(str(e) for e in errors),)

    def __str__(self) -> str:
        return self.args[0]

    def __reduce__(self):
        return (BakeErrors, (self.errors,))
