"""Recorded model answers: written by :class:`Recorder`, answered from by :class:`ReplayBackend`.

``--record FILE`` attaches a recorder to a backend; ``replay:FILE`` answers from the file.

A record file is JSON Lines, one reply a line::

    {"version": 1, "key": <request key>, "backend": "openai", "model": "gpt-4o", "endpoint": null,
     "stage": "force", "request": <canonical request: messages with images as SHA-256>,
     "response": {"text", "model", "tokens_in", "tokens_out", "finish_reason"}}

Replay matches on the request alone (its key is computed anew from ``request``), so a file
recorded with any backend answers the same conversation again (a file holding answers of several
models to one request needs a ``model``).
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from chain_of_modality.vlm.base import VLMBackend
from chain_of_modality.vlm.errors import ReplayError
from chain_of_modality.vlm.messages import Message, request_document, request_key
from chain_of_modality.vlm.reply import Reply

RECORD_VERSION = 1
_PARAMETERS = ("temperature", "max_tokens", "seed")
_SHOWN_CHARS = 60  # of a differing text, each side of the first difference


class Recorder:
    """Appends every reply a backend returns to a JSONL file.

    Each line goes out in one ``write`` on a file opened for appending, then is flushed to disk
    (``fsync``), so that lines from concurrent workers never interleave and a crash loses at most
    the line being written.

    Args:
        path: the record file; created with its folder when missing, appended to otherwise.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)

    def append(
        self, identity: dict[str, str | None], document: dict[str, Any], reply: Reply, *, stage: str
    ) -> None:
        """Write one line: who answered, the canonical request and the reply."""
        line = {
            "version": RECORD_VERSION,
            "key": request_key(document),
            **identity,
            "stage": stage,
            "request": document,
            "response": {
                "text": reply.text,
                "model": reply.model,
                "tokens_in": reply.tokens_in,
                "tokens_out": reply.tokens_out,
                "finish_reason": reply.finish_reason,
            },
        }
        data = (json.dumps(line, ensure_ascii=False, allow_nan=False) + "\n").encode("utf-8")
        descriptor = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(descriptor, data)
            os.fsync(descriptor)
        finally:
            os.close(descriptor)


class ReplayBackend(VLMBackend):
    """Answers from a record file instead of a model: offline, free and repeatable.

    Its replies count as calls with the recorded token counts, so that the usage report of a
    replayed run reads like the recorded run's.

    Args:
        path: the record file.
        model: keep only the answers of this model (needed when the file has answers of several
            models to one request); None keeps all.

    Raises:
        ReplayError: the file is missing or a line is not a record.
    """

    kind = "replay"
    key_env = "(none: replay needs no key)"

    def __init__(self, path: str | os.PathLike[str], *, model: str | None = None, **options: Any) -> None:
        self.path = Path(path)
        super().__init__(model or self.path.name, **options)
        self._records: dict[str, list[dict[str, Any]]] = {}
        for record in _read_records(self.path):
            if model is None or record["model"] == model:
                # Keyed anew from the request itself, so a hand-edited request is matched as it reads.
                self._records.setdefault(request_key(record["request"]), []).append(record)
        if not self._records:
            which = f" of model {model!r}" if model else ""
            raise ReplayError(
                f"replay file {self.path} holds no answers{which}: record some with --record FILE"
            )

    def __len__(self) -> int:
        return sum(len(records) for records in self._records.values())

    def _complete(
        self, messages: tuple[Message, ...], *, temperature: float, max_tokens: int, seed: int | None
    ) -> Reply:
        document = request_document(messages, temperature=temperature, max_tokens=max_tokens, seed=seed)
        records = self._records.get(request_key(document))
        if records is None:
            raise ReplayError(
                f"replay file {self.path} has no answer to this request: {self._closest_difference(document)}"
            )
        models = sorted({record["model"] for record in records})
        if len(models) > 1:
            raise ReplayError(
                f"replay file {self.path} answers this request with several models ({', '.join(models)}): "
                f"pick one, e.g. replay:{self.path}@{models[0]}"
            )
        response = records[-1]["response"]
        return Reply(
            text=response["text"],
            model=response["model"],
            tokens_in=response["tokens_in"],
            tokens_out=response["tokens_out"],
            finish_reason=response["finish_reason"],
        )

    def _closest_difference(self, document: dict[str, Any]) -> str:
        """Where ``document`` first differs from the recorded request that agrees with it longest."""
        asked = list(_flatten(document))
        best: list[tuple[str, Any]] = []
        best_common = -1
        for records in self._records.values():
            recorded = list(_flatten(records[0]["request"]))
            common = next((i for i, (a, b) in enumerate(zip(asked, recorded, strict=False)) if a != b), None)
            common = min(len(asked), len(recorded)) if common is None else common
            if common > best_common:
                best, best_common = recorded, common
        if best_common < len(asked) and best_common < len(best):
            (where, asked_value), (_, recorded_value) = asked[best_common], best[best_common]
            return (
                f"{where} differs from the closest recorded request: {_describe(asked_value, recorded_value)}"
            )
        if len(asked) > len(best):
            return f"it goes on past the closest recorded request at {asked[best_common][0]}"
        return f"it stops before the closest recorded request, which goes on at {best[best_common][0]}"


def _read_records(path: Path) -> Iterator[dict[str, Any]]:
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as error:
        raise ReplayError(f"replay file {path} cannot be read: {error}") from None
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
            if record["version"] != RECORD_VERSION:
                raise ReplayError(
                    f"replay file {path} line {number} has record version {record['version']}, "
                    f"this release reads {RECORD_VERSION}: record it again"
                )
            response = record["response"]
            for name, kind in (("text", str), ("model", str), ("tokens_in", int), ("tokens_out", int)):
                if not isinstance(response[name], kind):
                    raise TypeError(f"response.{name} is not {kind.__name__}")
            request = record["request"]
            if not all(name in request for name in _PARAMETERS):
                raise TypeError(f"request has no {' / '.join(_PARAMETERS)}")
            for message in request["messages"]:
                if not isinstance(message["role"], str) or not all(
                    isinstance(p, dict) for p in message["parts"]
                ):
                    raise TypeError("a request message is not {role, parts}")
            record.setdefault("model", response["model"])
        except (ValueError, KeyError, TypeError) as error:
            raise ReplayError(
                f"replay file {path} line {number} is not a record ({error}): record it again"
            ) from None
        response.setdefault("finish_reason", "stop")
        yield record


def _flatten(document: dict[str, Any]) -> Iterator[tuple[str, Any]]:
    """(place, value) pairs of a canonical request in reading order: parameters, then every part."""
    for name in _PARAMETERS:
        yield name, document[name]
    for m, message in enumerate(document["messages"]):
        yield f"message {m} role", message["role"]
        for p, part in enumerate(message["parts"]):
            yield f"message {m} ({message['role']}) part {p}", part


def _describe(asked: Any, recorded: Any) -> str:
    if isinstance(asked, dict) and isinstance(recorded, dict) and "text" in asked and "text" in recorded:
        a, r = asked["text"], recorded["text"]
        at = next((i for i, (x, y) in enumerate(zip(a, r, strict=False)) if x != y), min(len(a), len(r)))
        start = max(0, at - _SHOWN_CHARS)
        return (
            f"text differs at character {at}: asked {a[start : at + _SHOWN_CHARS]!r}, "
            f"recorded {r[start : at + _SHOWN_CHARS]!r}"
        )
    return f"asked {_short(asked)}, recorded {_short(recorded)}"


def _short(value: Any) -> str:
    if isinstance(value, dict) and "image" in value:
        return f"an image {value['image']['sha256'][:12]}"
    if isinstance(value, dict) and "text" in value:
        return f"text {value['text'][: 2 * _SHOWN_CHARS]!r}"
    return repr(value)
