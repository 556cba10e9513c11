"""A worker process for the cache concurrency test (importable, so it runs under ``spawn``)."""

from __future__ import annotations

from chain_of_modality.vlm import Message, Reply, ResponseCache
from chain_of_modality.vlm.messages import request_document

IDENTITY = {"backend": "test", "model": "m", "endpoint": None}
SHARED_KEYS = 30
OWN_KEYS = 20


def question(k: int) -> dict:
    return request_document(
        [Message.text("user", f"question {k}")], temperature=0.0, max_tokens=100, seed=None
    )


def own_key(worker: int, i: int) -> int:
    return 1000 * (worker + 1) + i


def hammer(path: str, worker: int) -> list[str]:
    """Write every shared key and this worker's own keys, reading each back; returns the problems."""
    cache = ResponseCache(path)
    problems = []
    keys = [k for i in range(OWN_KEYS) for k in (i, own_key(worker, i))] + list(range(OWN_KEYS, SHARED_KEYS))
    for k in keys:
        cache.put(IDENTITY, question(k), Reply(f"answer {k} by worker {worker}", "m", 10, 5))
        got = cache.get(IDENTITY, question(k))
        if got is None or not got.text.startswith(f"answer {k} by worker "):
            problems.append(f"worker {worker} key {k}: {got}")
    return problems
