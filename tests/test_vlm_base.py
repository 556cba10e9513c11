"""Retry back-off, usage accounting and prompt-size estimates."""

from __future__ import annotations

import io
import random

import pytest
from PIL import Image

from chain_of_modality.vlm import CallLog, ImagePart, Message, ModelError, Reply, RetryPolicy, TextPart, Usage
from chain_of_modality.vlm.hosted import parse_retry_after
from chain_of_modality.vlm.tokens import estimate_tokens, image_tokens


def test_back_off_doubles_up_to_its_cap():
    policy = RetryPolicy(backoff_s=1.0, backoff_max_s=5.0, jitter=0.0)
    rng = random.Random(0)
    assert [policy.delay(k, None, rng) for k in range(5)] == [1.0, 2.0, 4.0, 5.0, 5.0]


def test_back_off_waits_at_least_what_the_server_asks_within_the_cap():
    policy = RetryPolicy(backoff_s=1.0, backoff_max_s=30.0, jitter=0.0)
    rng = random.Random(0)
    assert policy.delay(0, 12.0, rng) == 12.0
    assert policy.delay(3, 2.0, rng) == 8.0
    assert policy.delay(0, 3600.0, rng) == 30.0


def test_jitter_only_stretches_the_wait():
    policy = RetryPolicy(backoff_s=1.0, jitter=0.25)
    rng = random.Random(1)
    waits = [policy.delay(1, None, rng) for _ in range(200)]
    assert 2.0 <= min(waits) < 2.05 and 2.45 < max(waits) < 2.5


def test_retry_settings_must_not_be_negative():
    with pytest.raises(ModelError, match="retry settings must be >= 0"):
        RetryPolicy(max_retries=-1)


@pytest.mark.parametrize(
    ("headers", "wait"),
    [
        ({"Retry-After": "7"}, 7.0),
        ({"retry-after-ms": "250", "retry-after": "1"}, 0.25),
        ({"retry-after": "Wed, 21 Oct 2015 07:28:00 GMT"}, None),
        ({}, None),
    ],
)
def test_retry_after_headers(headers, wait):
    assert parse_retry_after(headers) == wait


def test_the_log_sums_paid_calls_and_free_hits_per_stage():
    log = CallLog()
    log.add("force", Usage.of_reply(Reply("a", "m", 100, 10, latency_s=1.5), retries=2))
    log.add("force", Usage.of_reply(Reply("a", "m", 100, 10, latency_s=0.01, cached=True)))
    log.add("final", Usage.of_reply(Reply("b", "m", 300, 30, latency_s=2.0)))
    report = log.report()
    assert list(report.stages) == ["force", "final"]
    assert report.stages["force"] == Usage(
        calls=1, cache_hits=1, tokens_in=100, tokens_out=10, latency_s=1.51, retries=2
    )
    assert report.total.to_json() == {
        "calls": 2,
        "cache_hits": 1,
        "tokens_in": 400,
        "tokens_out": 40,
        "latency_s": 3.51,
        "retries": 2,
    }
    log.add("final", Usage(calls=1))
    assert report.stages["final"].calls == 1  # a report is a frozen copy


def png(width: int, height: int) -> ImagePart:
    buffer = io.BytesIO()
    Image.new("RGB", (width, height), (90, 120, 150)).save(buffer, format="PNG")
    return ImagePart(buffer.getvalue())


@pytest.mark.parametrize(
    ("provider", "size", "tokens"),
    [
        ("openai", (1024, 1024), 765),  # the providers' own worked examples
        ("openai", (2048, 4096), 1105),
        ("openai", (512, 512), 255),
        ("anthropic", (1092, 1092), 1590),
        ("anthropic", (1000, 1000), 1334),
        ("anthropic", (3136, 3136), 3279),  # shrunk to 1568 on the long side first
        ("gemini", (384, 384), 258),
        ("gemini", (1024, 768), 516),
    ],
)
def test_image_token_estimates_follow_each_provider(provider, size, tokens):
    assert image_tokens(png(*size), provider=provider) == tokens


def test_a_prompt_estimate_adds_text_images_and_framing():
    messages = [
        Message.text("system", "x" * 40),
        Message("user", (TextPart("y" * 9), png(512, 512))),
    ]
    assert estimate_tokens(messages, provider="openai") == (4 + 10) + (4 + 3 + 255)
