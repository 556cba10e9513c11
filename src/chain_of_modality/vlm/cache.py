"""The response cache: one SQLite file of model replies, shared by every backend and every worker.

A reply is stored under the SHA-256 of the canonical JSON of who answers (backend kind, model,
endpoint) and what was asked (:func:`~chain_of_modality.vlm.messages.request_document`: messages
with images as hashes, temperature, max tokens, seed). API keys are never part of a key or a row.

Concurrency: every process (and thread) opens its own connection; the database runs in WAL mode,
so readers never block and writers wait up to ``busy_timeout_s`` for each other. Two workers that
ask the same question at once both pay for it and the first answer stored is kept (replies to the
same request are interchangeable). WAL needs a local file system (not NFS).
"""

from __future__ import annotations

import os
import sqlite3
import threading
import time
from pathlib import Path
from typing import Any

from chain_of_modality.vlm.errors import CacheError
from chain_of_modality.vlm.messages import digest
from chain_of_modality.vlm.reply import Reply

SCHEMA_VERSION = 1
_KEY_VERSION = 1
_SCHEMA = """
CREATE TABLE IF NOT EXISTS replies (
    key TEXT PRIMARY KEY,
    backend TEXT NOT NULL,
    model TEXT NOT NULL,
    text TEXT NOT NULL,
    answered_by TEXT NOT NULL,
    tokens_in INTEGER NOT NULL,
    tokens_out INTEGER NOT NULL,
    finish_reason TEXT NOT NULL,
    latency_s REAL NOT NULL,
    created REAL NOT NULL
)
"""
_OPEN_RETRY_S = 0.05  # wait between attempts to open a cache another process is setting up [s]
_FIX = "delete it or run with --no-cache"


def cache_key(identity: dict[str, str | None], document: dict[str, Any]) -> str:
    """The key of a request to one backend: hex SHA-256 of identity and canonical request."""
    return digest({"v": _KEY_VERSION, "identity": identity, "request": document})


class ResponseCache:
    """Model replies in a SQLite file, safe under concurrent processes.

    Args:
        path: the database file; created with its folder when missing.
        busy_timeout_s: how long a writer waits for another one to finish [s].

    Raises:
        CacheError: the file is not a database of this schema, or cannot be created.
    """

    def __init__(self, path: str | os.PathLike[str], *, busy_timeout_s: float = 30.0) -> None:
        self.path = Path(path).expanduser()
        self.busy_timeout_s = busy_timeout_s
        self._local = threading.local()
        self._connection()  # fail now, not at the first model call

    def get(self, identity: dict[str, str | None], document: dict[str, Any]) -> Reply | None:
        """The stored reply to this request, or None."""
        row = self._execute(
            "SELECT text, answered_by, tokens_in, tokens_out, finish_reason, latency_s "
            "FROM replies WHERE key = ?",
            (cache_key(identity, document),),
        ).fetchone()
        if row is None:
            return None
        text, answered_by, tokens_in, tokens_out, finish_reason, latency_s = row
        return Reply(
            text=text,
            model=answered_by,
            tokens_in=tokens_in,
            tokens_out=tokens_out,
            finish_reason=finish_reason,
            latency_s=latency_s,
            cached=True,
        )

    def put(self, identity: dict[str, str | None], document: dict[str, Any], reply: Reply) -> None:
        """Store ``reply`` unless this request has an answer already (the first one stored stays)."""
        self._execute(
            "INSERT INTO replies VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?) ON CONFLICT(key) DO NOTHING",
            (
                cache_key(identity, document),
                identity["backend"] or "",
                identity["model"] or "",
                reply.text,
                reply.model,
                reply.tokens_in,
                reply.tokens_out,
                reply.finish_reason,
                reply.latency_s,
                time.time(),
            ),
            commit=True,
        )

    def __len__(self) -> int:
        return self._execute("SELECT COUNT(*) FROM replies").fetchone()[0]

    def close(self) -> None:
        """Close this thread's connection (others close when their thread or process ends)."""
        connection = getattr(self._local, "connection", None)
        if connection is not None:
            connection.close()
            self._local.connection = None

    def _execute(self, sql: str, parameters: tuple[Any, ...] = (), *, commit: bool = False) -> sqlite3.Cursor:
        connection = self._connection()
        try:
            if commit:
                with connection:
                    return connection.execute(sql, parameters)
            return connection.execute(sql, parameters)
        except sqlite3.DatabaseError as error:
            raise CacheError(f"response cache {self.path}: {error}; {_FIX}") from None

    def _open(self) -> sqlite3.Connection:
        """A new connection in WAL mode with the schema in place (closed again if that fails)."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        connection = sqlite3.connect(self.path, timeout=self.busy_timeout_s, isolation_level="DEFERRED")
        try:
            connection.execute(f"PRAGMA busy_timeout = {int(self.busy_timeout_s * 1000)}")
            connection.execute("PRAGMA journal_mode = WAL")
            connection.execute("PRAGMA synchronous = NORMAL")
            version = connection.execute("PRAGMA user_version").fetchone()[0]
            if version not in (0, SCHEMA_VERSION):
                raise CacheError(
                    f"response cache {self.path} has schema version {version}, this release reads "
                    f"{SCHEMA_VERSION}; {_FIX}"
                )
            with connection:
                connection.execute(_SCHEMA)
                connection.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
        except BaseException:
            connection.close()
            raise
        return connection

    def _connection(self) -> sqlite3.Connection:
        """This thread's connection, opened anew after a fork (a connection must not cross processes)."""
        connection = getattr(self._local, "connection", None)
        if connection is not None and self._local.pid == os.getpid():
            return connection
        deadline = time.monotonic() + self.busy_timeout_s
        while True:
            try:
                connection = self._open()
                break
            except sqlite3.OperationalError as error:
                # Switching a new file to WAL takes an exclusive lock without waiting on the busy
                # timeout: processes that open the cache at the same moment wait their turn here.
                if not _is_lock_error(error) or time.monotonic() > deadline:
                    raise CacheError(f"response cache {self.path} cannot be used: {error}; {_FIX}") from None
                time.sleep(_OPEN_RETRY_S)
            except (sqlite3.DatabaseError, OSError) as error:
                raise CacheError(f"response cache {self.path} cannot be used: {error}; {_FIX}") from None
        self._local.connection = connection
        self._local.pid = os.getpid()
        return connection


def _is_lock_error(error: sqlite3.OperationalError) -> bool:
    """Whether SQLite refused because another connection holds a lock (worth trying again)."""
    text = str(error).lower()
    return "locked" in text or "busy" in text
