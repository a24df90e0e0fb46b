"""``verify check --checkpoint FILE``: the completed chunks of a campaign, on disk.

A checkpoint is one JSON document::

    {"checkpoint": "verify check", "format": 1,
     "header": {"toolkit": "hybrid-verify", "version": "0.1.0", "file": "x.yaml",
                "file_sha256": "...", "options": {"only": ["mlf"], "samples": 20000,
                                                  "seed": null, "set": {"k": 0.5}}},
     "campaigns": {"mlf|seed=0|horizon=40.0": {
         "checks": ["mlf"], "seed": 0, "horizon": 40.0, "runs": 20000, "chunk": 1000,
         "chunks": {"0": {"seeds": [0, 999], "records": "<base64 of zlib of pickle>"}}}}}

The header says what the records were computed for: the toolkit's version, the
sha256 of the automaton file's content and the options that change results
(``--only``, ``--samples``, ``--seed``, ``--set``; not ``--workers``, ``--quiet``,
``--format`` or ``--out``).  :meth:`Checkpoint.open` compares it with the present
command **before anything is unpickled** and refuses a checkpoint of another file,
command line or version (:class:`CheckpointMismatch`, exit status 2, naming the path
and what differs).  The per-run records are the analyzers' frozen dataclasses
(numpy arrays inside), so they are pickled, and read back by an unpickler that only
builds dataclasses and enums of :mod:`verify` and :mod:`hybrid`, numpy arrays and
plain values (:class:`_RecordUnpickler`).

The file is rewritten atomically (a temporary file in the same directory, then
:func:`os.replace`: :func:`verify.output.write_output`) each time a chunk completes,
unless the previous write took long: writes are spaced by at least
:data:`WRITE_COST_FACTOR` times their own duration, so that checkpointing a huge
campaign costs a bounded share of its time; :meth:`Checkpoint.save` with
``force=True`` (at the end of a campaign and when it is interrupted) writes whatever
is left.  A campaign stores its chunk size: a resumed campaign uses the same chunks
whatever ``--workers`` is now (results never depend on the chunk size).
"""
from __future__ import annotations

__all__ = ["Checkpoint", "CampaignLog", "CheckpointMismatch", "checkpoint_header",
           "FORMAT_VERSION", "OPTION_NAMES", "WRITE_COST_FACTOR"]

import base64
import binascii
import dataclasses
import enum
import hashlib
import io
import json
import pickle
import time
import zlib
from typing import Any, Mapping, Sequence

from .output import check_output_path, write_output
from .usage import InvalidArgument

#: Version of the checkpoint layout (a checkpoint of another layout is refused).
FORMAT_VERSION = 1
#: The document's ``checkpoint`` field: what wrote it.
KIND = "verify check"
#: Header options (the ones that change results) and their command-line names.
OPTION_NAMES = {"only": "--only", "samples": "--samples", "seed": "--seed",
                "set": "--set"}
#: Writes are spaced by at least this many times the duration of the last write.
WRITE_COST_FACTOR = 10.0
#: Pickle protocol of the records (4: no out-of-band buffers).
PICKLE_PROTOCOL = 4
#: zlib level of the records (fast; the records compress about 3:1).
ZLIB_LEVEL = 1
#: Globals the record unpickler may load besides verify/hybrid dataclasses and enums.
_NUMPY_GLOBALS = frozenset({
    ("numpy", "ndarray"), ("numpy", "dtype"),
    ("numpy._core.multiarray", "_reconstruct"), ("numpy.core.multiarray", "_reconstruct"),
    ("numpy._core.multiarray", "scalar"), ("numpy.core.multiarray", "scalar")})
_OUR_PACKAGES = ("verify", "hybrid")


class CheckpointMismatch(InvalidArgument):
    """A checkpoint that cannot be resumed by this command (exit status 2): another
    automaton file, command line or toolkit version, or not a checkpoint at all."""

    def __init__(self, path: str, message: str):
        super().__init__("checkpoint", path, message)


# ------------------------------------------------------------------ the header
def _sha256(path: str) -> str:
    with open(path, "rb") as handle:
        return hashlib.sha256(handle.read()).hexdigest()


def checkpoint_header(*, version: str, path: str, only: Sequence[str] | None,
                      samples: int | None, seed: int | None,
                      overrides: Mapping[str, float]) -> dict:
    """The header of a checkpoint for these arguments (JSON values only).

    ``only`` is compared as a set (the report's order does not depend on it);
    ``overrides`` by name.  Raises :class:`OSError` when ``path`` cannot be read.
    """
    header = {"toolkit": "hybrid-verify", "version": version, "file": path,
              "file_sha256": _sha256(path),
              "options": {"only": None if only is None else sorted(only),
                          "samples": samples, "seed": seed,
                          "set": {k: float(overrides[k]) for k in sorted(overrides)}}}
    return json.loads(json.dumps(header))       # tuples -> lists, as read back


def _shown(name: str, value: Any) -> str:
    """An option's value as the command line gives it (``--only mlf,zeno``)."""
    if value is None or value == {}:
        return f"no {OPTION_NAMES[name]}"
    if name == "only":
        return f"--only {','.join(value)}"
    if name == "set":
        return " ".join(f"--set {k}={v:g}" for k, v in value.items())
    return f"{OPTION_NAMES[name]} {value}"


def header_differences(saved: Mapping, present: Mapping) -> list[str]:
    """What differs between a checkpoint's header and the present command, in words
    (empty when it can be resumed)."""
    out = []
    if saved.get("version") != present["version"]:
        out.append(f"it was written by hybrid-verify {saved.get('version')}, this is "
                   f"{present['version']}")
    if saved.get("file_sha256") != present["file_sha256"]:
        out.append(f"it was written for another content of the automaton file (sha256 "
                   f"{str(saved.get('file_sha256'))[:12]}... of "
                   f"{saved.get('file')!s}; now {present['file_sha256'][:12]}... of "
                   f"{present['file']})")
    options = saved.get("options") if isinstance(saved.get("options"), Mapping) else {}
    for name in OPTION_NAMES:
        was, now = options.get(name), present["options"][name]
        if was != now:
            out.append(f"it was written with {_shown(name, was)}, this command has "
                       f"{_shown(name, now)}")
    return out


# ------------------------------------------------------------------ records
class _RecordUnpickler(pickle.Unpickler):
    """Loads only what campaign records are made of: dataclasses and enums defined in
    verify or hybrid, numpy arrays and scalars, and plain values."""

    def find_class(self, module: str, name: str):
        if (module, name) in _NUMPY_GLOBALS:
            return super().find_class(module, name)
        if module.split(".")[0] in _OUR_PACKAGES:
            obj = super().find_class(module, name)
            if isinstance(obj, type) and obj.__module__ == module and (
                    dataclasses.is_dataclass(obj) or issubclass(obj, enum.Enum)):
                return obj
        raise pickle.UnpicklingError(f"{module}.{name} is not part of campaign records")


def encode_records(parts: list) -> str:
    """One chunk's records (a list per consumer) as text."""
    data = zlib.compress(pickle.dumps(parts, protocol=PICKLE_PROTOCOL), ZLIB_LEVEL)
    return base64.b64encode(data).decode("ascii")


def decode_records(text: str) -> list:
    """The inverse of :func:`encode_records` (raises ValueError on anything else)."""
    try:
        data = zlib.decompress(base64.b64decode(text.encode("ascii"), validate=True))
        parts = _RecordUnpickler(io.BytesIO(data)).load()
    except (binascii.Error, zlib.error, pickle.UnpicklingError, EOFError, TypeError,
            AttributeError, ImportError, IndexError, KeyError, UnicodeError) as exc:
        raise ValueError(str(exc) or type(exc).__name__) from None
    if not isinstance(parts, list) or not all(isinstance(p, list) for p in parts):
        raise ValueError("not a list of records per check")
    return parts


# ------------------------------------------------------------------ the file
class CampaignLog:
    """The completed chunks of one campaign in a :class:`Checkpoint`.

    ``chunk`` is the chunk size to use (the stored one when resuming); ``done`` maps
    a chunk's first run offset to its records (one list per consumer).
    """

    def __init__(self, owner: "Checkpoint", entry: dict, done: dict[int, list]):
        self.owner, self.entry, self.done = owner, entry, done

    @property
    def chunk(self) -> int:
        return int(self.entry["chunk"])

    @property
    def path(self) -> str:
        return self.owner.path

    def add(self, start: int, seeds: Sequence[int] | None, parts: list) -> None:
        """Record a completed chunk (written now or at the next save, see the module
        docstring)."""
        first = None if not seeds else [int(seeds[0]), int(seeds[-1])]
        self.entry["chunks"][str(start)] = {"seeds": first,
                                            "records": encode_records(parts)}
        self.owner.save()

    def runs_done(self, total: int) -> int:
        """Runs of the stored chunks."""
        return sum(min(total, s + self.chunk) - s for s in self.done)


class Checkpoint:
    """A checkpoint file: its header, and a :class:`CampaignLog` per campaign."""

    def __init__(self, path: str, document: dict, done: dict[str, dict[int, list]]):
        self.path, self.document, self._done = path, document, done
        self._next_write = 0.0
        self._dirty = False

    # ---------------------------------------------------------- opening
    @classmethod
    def open(cls, path: str, header: dict) -> "Checkpoint":
        """Resume the checkpoint at ``path`` or start one there (written at once, so
        that an unwritable path is refused before anything runs).

        Raises
        ------
        CheckpointMismatch
            The file is not a checkpoint, or was written for another file, command
            line or version (the header is checked before any record is read).
        verify.usage.UsageError
            The path cannot be written.
        """
        check_output_path(path, "--checkpoint")
        try:
            with open(path, "rb") as handle:
                raw = handle.read()
        except FileNotFoundError:
            raw = None
        except OSError as exc:
            raise CheckpointMismatch(path, f"cannot be read: {exc.strerror or exc}") \
                from None
        if raw is None:
            made = cls(path, {"checkpoint": KIND, "format": FORMAT_VERSION,
                              "header": header, "campaigns": {}}, {})
            made.save(force=True)
            return made
        document = cls._parse(path, raw)
        differences = header_differences(document["header"], header)
        if differences:
            raise CheckpointMismatch(path, "cannot be resumed by this command: "
                                     + "; ".join(differences) + ". Delete it or give "
                                     "another --checkpoint FILE to start afresh")
        document["header"] = header             # e.g. the file's path as given now
        return cls(path, document, cls._decode(path, document))

    @staticmethod
    def _parse(path: str, raw: bytes) -> dict:
        """The document of a checkpoint file (layout checked, nothing unpickled)."""
        try:
            document = json.loads(raw.decode("utf-8"))
        except (UnicodeError, ValueError):
            document = None
        if not isinstance(document, dict) or document.get("checkpoint") != KIND:
            raise CheckpointMismatch(path, "is not a checkpoint of verify check "
                                     "(expected the JSON file a --checkpoint run "
                                     "writes); give another --checkpoint FILE")
        if document.get("format") != FORMAT_VERSION:
            raise CheckpointMismatch(path, f"has checkpoint format "
                                     f"{document.get('format')!r}, this toolkit writes "
                                     f"format {FORMAT_VERSION}; delete it to start "
                                     "afresh")
        if not isinstance(document.get("header"), dict) or \
                not isinstance(document.get("campaigns"), dict):
            raise CheckpointMismatch(path, "is damaged (no header or campaigns); "
                                     "delete it to start afresh")
        return document

    @staticmethod
    def _decode(path: str, document: dict) -> dict[str, dict[int, list]]:
        """The records of every stored chunk (after the header was accepted)."""
        out: dict[str, dict[int, list]] = {}
        try:
            for key, entry in document["campaigns"].items():
                size, runs = int(entry["chunk"]), int(entry["runs"])
                starts = [int(start) for start in entry["chunks"]]
                if size < 1 or any(s < 0 or s >= runs or s % size for s in starts):
                    raise ValueError(f"chunks that are not chunks of {size} runs of "
                                     f"{runs} in the campaign {key}")
                out[key] = {int(start): decode_records(chunk["records"])
                            for start, chunk in entry["chunks"].items()}
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise CheckpointMismatch(path, f"is damaged ({exc}); delete it to start "
                                     "afresh") from None
        return out

    # ---------------------------------------------------------- campaigns
    def campaign(self, key: str, *, checks: Sequence[str], seed: int | None,
                 horizon: float, runs: int, chunk: int) -> CampaignLog:
        """The log of one campaign (a new one, or the stored one to resume)."""
        entry = self.document["campaigns"].get(key)
        if entry is not None and int(entry["runs"]) != runs:
            raise CheckpointMismatch(self.path, f"has {entry['runs']} runs for the "
                                     f"campaign {key}, this command needs {runs}; "
                                     "delete it to start afresh")
        if entry is None:
            entry = {"checks": list(checks), "seed": seed, "horizon": float(horizon),
                     "runs": runs, "chunk": chunk, "chunks": {}}
            self.document["campaigns"][key] = entry
        return CampaignLog(self, entry, self._done.pop(key, {}))

    # ---------------------------------------------------------- writing
    def save(self, force: bool = False) -> None:
        """Write the file atomically (unless the last write was too recent to repeat
        it yet, see the module docstring; ``force`` writes anyway)."""
        now = time.perf_counter()
        if not force and now < self._next_write:
            self._dirty = True
            return
        data = (json.dumps(self.document, separators=(",", ":")) + "\n").encode()
        write_output(self.path, data, option="--checkpoint")
        spent = time.perf_counter() - now
        self._next_write = time.perf_counter() + WRITE_COST_FACTOR * spent
        self._dirty = False

    def flush(self) -> None:
        """Write what a throttled :meth:`save` left unwritten."""
        if self._dirty:
            self.save(force=True)
