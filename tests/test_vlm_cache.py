"""The response cache: hits cost nothing, keys cover what changes an answer, workers share the file."""

from __future__ import annotations

import multiprocessing
import sqlite3

import pytest

from chain_of_modality.vlm import CacheError, ImagePart, Message, ModelRefusal, Reply, ResponseCache, TextPart
from fakes import cache_workers
from fakes.fixtures import loopback_without_proxy  # noqa: F401 - an autouse fixture
from fakes.openai_server import FakeOpenAI
from fakes.providers import SECRET, backend_for, photo_png
from fakes.server import Answer, Refuse


@pytest.fixture
def fake():
    with FakeOpenAI() as server:
        yield server


def ask(label: str = "frame 0") -> list[Message]:
    return [Message("user", (TextPart("What happens?"), ImagePart(photo_png(), label=label)))]


def test_a_repeated_request_is_served_from_the_cache_for_free(fake, tmp_path):
    fake.script(Answer("Grasp", tokens_in=500, tokens_out=20))
    backend = backend_for("openai", fake, cache_path=tmp_path / "vlm.sqlite")

    first = backend.complete(ask(), stage="image")
    second = backend.complete(ask(label="another label, same pixels"), stage="image")

    assert len(fake.requests) == 1
    assert (first.cached, second.cached) == (False, True)
    assert second.text == "Grasp" and second.tokens_in == 500  # what the answer cost when it was paid
    usage = backend.log.report().stages["image"]
    assert (usage.calls, usage.cache_hits, usage.tokens_in, usage.tokens_out) == (1, 1, 500, 20)


def test_the_cache_outlives_the_backend(fake, tmp_path):
    fake.script(Answer("Twist"))
    backend_for("openai", fake, cache_path=tmp_path / "vlm.sqlite").complete(ask())
    again = backend_for("openai", fake, cache_path=tmp_path / "vlm.sqlite").complete(ask())
    assert again.cached and again.text == "Twist" and len(fake.requests) == 1


@pytest.mark.parametrize(
    "change",
    [
        {"temperature": 0.7},
        {"max_tokens": 99},
        {"seed": 1},
        {"messages": [Message.text("user", "What happens?")]},
    ],
)
def test_whatever_changes_the_request_misses_the_cache(fake, tmp_path, change):
    fake.script(Answer("one"), Answer("two"))
    backend = backend_for("openai", fake, cache_path=tmp_path / "vlm.sqlite")
    backend.complete(ask())
    request = {"messages": ask(), **change}
    assert backend.complete(request.pop("messages"), **request).text == "two"
    assert len(fake.requests) == 2


def test_another_server_is_another_model(tmp_path):
    with FakeOpenAI() as first, FakeOpenAI() as second:
        first.script(Answer("from the first server"))
        second.script(Answer("from the second server"))
        assert (
            backend_for("openai", first, cache_path=tmp_path / "c").complete(ask()).text
            == "from the first server"
        )
        assert (
            backend_for("openai", second, cache_path=tmp_path / "c").complete(ask()).text
            == "from the second server"
        )


def test_no_cache_always_asks(fake):
    fake.script(Answer("a"), Answer("b"))
    backend = backend_for("openai", fake, cache_path=None)
    assert [backend.complete(ask()).text for _ in range(2)] == ["a", "b"]


def test_a_refusal_is_not_cached(fake, tmp_path):
    fake.script(Refuse("no"), Answer("yes"))
    backend = backend_for("openai", fake, cache_path=tmp_path / "vlm.sqlite")
    with pytest.raises(ModelRefusal):
        backend.complete(ask())
    assert backend.complete(ask()).text == "yes"


def test_the_api_key_is_never_stored(fake, tmp_path):
    fake.script(Answer("Press"))
    backend_for("openai", fake, cache_path=tmp_path / "vlm.sqlite").complete(ask())
    stored = b"".join(path.read_bytes() for path in tmp_path.iterdir())
    assert b"Press" in stored and SECRET.encode() not in stored


def test_the_database_runs_in_wal_mode(tmp_path):
    ResponseCache(tmp_path / "vlm.sqlite")
    with sqlite3.connect(tmp_path / "vlm.sqlite") as connection:
        assert connection.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_a_file_that_is_not_a_database_is_a_clear_error(tmp_path):
    path = tmp_path / "vlm.sqlite"
    path.write_bytes(b"this is a text file, not SQLite" * 100)
    with pytest.raises(
        CacheError, match=r"vlm.sqlite cannot be used: file is not a database; delete it or run"
    ):
        ResponseCache(path)


def test_a_cache_of_another_schema_is_a_clear_error(tmp_path):
    path = tmp_path / "vlm.sqlite"
    with sqlite3.connect(path) as connection:
        connection.execute("PRAGMA user_version = 99")
    with pytest.raises(
        CacheError, match="schema version 99, this release reads 1; delete it or run with --no-cache"
    ):
        ResponseCache(path)


def test_concurrent_processes_share_one_cache(tmp_path):
    path = str(tmp_path / "vlm.sqlite")
    workers = 4
    with multiprocessing.get_context("spawn").Pool(workers) as pool:
        problems = pool.starmap(cache_workers.hammer, [(path, w) for w in range(workers)])
    assert problems == [[]] * workers
    cache = ResponseCache(path)
    assert len(cache) == cache_workers.SHARED_KEYS + workers * cache_workers.OWN_KEYS
    for w in range(workers):
        own = cache.get(cache_workers.IDENTITY, cache_workers.question(cache_workers.own_key(w, 3)))
        assert own == Reply(f"answer {cache_workers.own_key(w, 3)} by worker {w}", "m", 10, 5, cached=True)
