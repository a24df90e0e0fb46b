"""Every error the toolkit raises for bad input, in one place.

A user-facing error names *where* (file, line, column), *what* (the field, e.g.
``modes.fall.flow.v``) and *what is expected*.  The command line prints ``str(err)``
and exits with status 2; no traceback is shown.
"""
from __future__ import annotations

__all__ = ["HybridError", "ExpressionError", "ModelError", "SourceSpan"]

from dataclasses import dataclass


@dataclass(frozen=True)
class SourceSpan:
    """A place in an input file (1-based line and column; 0 when unknown)."""

    file: str = "<string>"
    line: int = 0
    column: int = 0

    def __str__(self) -> str:
        if self.line:
            return f"{self.file}:{self.line}:{self.column}"
        return self.file


class HybridError(Exception):
    """Base class of every input error of the toolkit (exit status 2)."""


class ExpressionError(HybridError):
    """An expression that is not in the whitelisted grammar.

    Parameters
    ----------
    message : str
        What is wrong and what is expected.
    text : str
        The expression text as written.
    column : int
        0-based column of the offending token inside ``text``.
    token : str
        The offending token (a name, an operator, ...).
    """

    def __init__(self, message: str, text: str = "", column: int = 0, token: str = ""):
        self.message = message
        self.text = text
        self.column = column
        self.token = token
        super().__init__(self.__str__())

    def __str__(self) -> str:
        if not self.text:
            return self.message
        caret = " " * self.column + "^"
        return f"{self.message}\n    {self.text}\n    {caret}"


class ModelError(HybridError):
    """An automaton file that does not follow the format.

    ``str(err)`` reads ``file:line:col: field: message``.
    """

    def __init__(self, message: str, span: SourceSpan | None = None, field: str = ""):
        self.message = message
        self.span = span or SourceSpan()
        self.field = field
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = f"{self.span}: " if str(self.span) else ""
        what = f"{self.field}: " if self.field else ""
        return f"{where}{what}{self.message}"
