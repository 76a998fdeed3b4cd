"""Error types that carry enough context for a one-line user message."""

from __future__ import annotations


class InputError(Exception):
    """Bad input: names the file, the field path inside it and what is wrong.

    The CLI turns this into one line on stderr and exit status 2.
    """

    def __init__(self, file: str | None, field_path: str, problem: str) -> None:
        self.file = file
        self.field_path = field_path
        self.problem = problem
        super().__init__(self.one_line())

    def one_line(self) -> str:
        """The message as shown to the user: ``file: field.path: problem``."""
        parts = [p for p in (self.file, self.field_path) if p]
        return ": ".join([*parts, self.problem])



class ResultError(Exception):
    """The run ended without a result to state (a plan that did not converge, ...): its
    reports are written; the CLI prints the message in one line and exits 1."""
