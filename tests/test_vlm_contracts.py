"""Contract tests of the three model backends against fake APIs speaking each real wire format.

Each test runs the real SDK (openai, google-genai, anthropic) against a loopback fake and checks
what went over the wire and how the reply, or the failure, came back.
"""

from __future__ import annotations

import base64
import socket

import pytest

from chain_of_modality.vlm import (
    ImagePart,
    Message,
    ModelRefusal,
    ModelReplyTruncated,
    ModelRequestError,
    ModelUnavailable,
    RetryPolicy,
    TextPart,
    make_backend,
)
from fakes.fixtures import loopback_without_proxy  # noqa: F401 - an autouse fixture
from fakes.providers import FAKES, KEY_HEADER, SECRET, backend_for, photo_jpeg, photo_png
from fakes.server import Answer, Empty, Fail, Refuse, Stall, Truncate

PROVIDERS = sorted(FAKES)


@pytest.fixture(params=PROVIDERS)
def provider(request):
    return request.param


@pytest.fixture
def fake(provider):
    with FAKES[provider]() as server:
        yield server


def conversation() -> list[Message]:
    png, jpeg = photo_png(), photo_jpeg()
    return [
        Message.text("system", "You analyse demonstrations."),
        Message(
            "user",
            (
                TextPart("Frame at 0.0 s:"),
                ImagePart(png, "image/png", label="frame 0"),
                TextPart("Frame at 1.5 s:"),
                ImagePart(jpeg, "image/jpeg", label="frame 45"),
            ),
        ),
        Message.text("assistant", "Grasp(arm='right', object='cap', force=80)"),
        Message.text("user", "Now the twist."),
    ]


EXPECTED_TURNS = [
    ("system", ["You analyse demonstrations."]),
    (
        "user",
        ["Frame at 0.0 s:", ("image/png", photo_png()), "Frame at 1.5 s:", ("image/jpeg", photo_jpeg())],
    ),
    ("assistant", ["Grasp(arm='right', object='cap', force=80)"]),
    ("user", ["Now the twist."]),
]


def test_sends_the_conversation_as_given_and_reads_the_reply(provider, fake):
    fake.script(
        Answer("Twist(arm='right', direction='counterclockwise', angle=180)", tokens_in=321, tokens_out=54)
    )
    backend = backend_for(provider, fake)

    reply = backend.complete(conversation(), temperature=0.2, max_tokens=300, seed=7, stage="image")

    [request] = fake.requests
    assert fake.conversation(request.body) == EXPECTED_TURNS
    header, value = KEY_HEADER[provider]
    assert request.headers[header] == value
    assert reply.text == "Twist(arm='right', direction='counterclockwise', angle=180)"
    assert (reply.tokens_in, reply.tokens_out) == (321, 54)
    assert reply.finish_reason == "stop" and not reply.cached
    assert backend.log.report().stages["image"].tokens_in == 321


@pytest.mark.parametrize("provider", ["openai"])
def test_openai_wire_format(fake, provider):
    fake.script(Answer("ok"))
    reply = backend_for(provider, fake).complete(conversation(), temperature=0.2, max_tokens=300, seed=7)

    [request] = fake.requests
    assert request.path == "/v1/chat/completions"
    body = request.body
    assert body["model"] == "test-model"
    assert [m["role"] for m in body["messages"]] == ["system", "user", "assistant", "user"]
    assert body["messages"][0]["content"] == "You analyse demonstrations."
    image = body["messages"][1]["content"][1]
    assert image["type"] == "image_url"
    assert image["image_url"]["url"] == "data:image/png;base64," + base64.b64encode(photo_png()).decode()
    # A --base-url server gets the output limit under the name every compatible server knows.
    assert body["max_tokens"] == 300 and "max_completion_tokens" not in body
    assert (body["temperature"], body["seed"]) == (0.2, 7)
    assert reply.model == "test-model-2024-08-06"  # as the API names it


@pytest.mark.parametrize("provider", ["openai"])
def test_the_official_openai_api_gets_the_new_name_of_the_output_limit(fake, provider, monkeypatch):
    from chain_of_modality.vlm import openai_backend

    monkeypatch.setattr(openai_backend.OpenAIBackend, "official_base_url", fake.base_url)  # as api.openai.com
    fake.script(Answer("ok"))
    backend = make_backend("openai:o4-mini", env={"OPENAI_API_KEY": SECRET}, retry=RetryPolicy(max_retries=0))
    assert backend.endpoint is None
    backend.complete([Message.text("user", "hi")], max_tokens=300)
    body = fake.requests[0].body
    assert body["max_completion_tokens"] == 300 and "max_tokens" not in body


@pytest.mark.parametrize("provider", ["gemini"])
def test_gemini_wire_format(fake, provider):
    fake.script(Answer("ok"))
    reply = backend_for(provider, fake).complete(conversation(), temperature=0.2, max_tokens=300, seed=7)

    [request] = fake.requests
    assert fake.model_of(request.path) == "test-model"
    body = request.body
    assert body["systemInstruction"]["parts"] == [{"text": "You analyse demonstrations."}]
    assert [content["role"] for content in body["contents"]] == ["user", "model", "user"]
    inline = body["contents"][0]["parts"][1]["inlineData"]
    # google-genai sends bytes URL-safe base64 encoded (with padding); the API takes both alphabets.
    assert inline["data"] == base64.urlsafe_b64encode(photo_png()).decode()
    assert set(inline["data"]) & set("-_") and not set(inline["data"]) & set("+/")
    assert body["generationConfig"] == {"temperature": 0.2, "maxOutputTokens": 300, "seed": 7}
    assert reply.model == "test-model-001"


@pytest.mark.parametrize("provider", ["anthropic"])
def test_anthropic_wire_format(fake, provider):
    fake.script(Answer("ok"))
    backend_for(provider, fake).complete(conversation(), temperature=0.2, max_tokens=300, seed=7)

    [request] = fake.requests
    assert request.path == "/v1/messages"
    body = request.body
    assert body["system"] == "You analyse demonstrations."
    assert [m["role"] for m in body["messages"]] == ["user", "assistant", "user"]
    source = body["messages"][0]["content"][3]["source"]
    assert source == {
        "type": "base64",
        "media_type": "image/jpeg",
        "data": base64.b64encode(photo_jpeg()).decode(),
    }
    assert body["max_tokens"] == 300
    # This SDK release has no sampling parameters: nothing of them may go out.
    assert "temperature" not in body and "seed" not in body


@pytest.mark.parametrize("provider", ["gemini", "anthropic"])  # chat completions return no reasoning parts
def test_reasoning_parts_are_left_out_of_the_text_and_counted_as_output(provider, fake):
    fake.script(Answer("Release(arm='left')", tokens_in=10, tokens_out=5, thought="First the force, then..."))
    reply = backend_for(provider, fake).complete([Message.text("user", "plan?")])
    assert reply.text == "Release(arm='left')"
    thoughts = 17 if provider == "gemini" else 0  # Gemini reports thoughtsTokenCount apart
    assert reply.tokens_out == 5 + thoughts


def test_server_errors_are_retried(provider, fake):
    fake.script(Fail(500), Fail(503), Answer("third time"))
    backend = backend_for(provider, fake)
    assert backend.complete([Message.text("user", "hi")]).text == "third time"
    assert len(fake.requests) == 3
    assert backend.log.total.retries == 2 and backend.log.total.calls == 1


def test_a_rate_limit_waits_as_long_as_the_server_asks(provider, fake):
    fake.script(Fail(429, retry_after=3), Answer("after the wait"))
    backend = backend_for(provider, fake, retry=RetryPolicy(max_retries=1, backoff_s=0.001, jitter=0.0))
    waits: list[float] = []
    backend._sleep = waits.append
    assert backend.complete([Message.text("user", "hi")]).text == "after the wait"
    assert waits == [3.0]  # Retry-After header (OpenAI, Anthropic) or RetryInfo in the body (Gemini)


def test_retries_are_bounded(provider, fake):
    fake.script(Fail(500), Fail(502), Fail(500))
    backend = backend_for(provider, fake)  # 2 retries
    with pytest.raises(ModelUnavailable, match=r"no answer after 3 attempts; last: HTTP 500") as caught:
        backend.complete([Message.text("user", "hi")], stage="force")
    assert (caught.value.attempts, caught.value.last_status) == (3, 500)
    assert "(force)" in str(caught.value)
    assert len(fake.requests) == 3
    assert (backend.log.total.calls, backend.log.total.retries) == (0, 2)


def test_a_rejected_request_is_not_retried(provider, fake):
    fake.script(Fail(400, message="temperature is out of range"))
    backend = backend_for(provider, fake)
    with pytest.raises(ModelRequestError, match="HTTP 400 from the API: .*temperature is out of range"):
        backend.complete([Message.text("user", "hi")])
    assert len(fake.requests) == 1


def test_a_time_out_is_retried(provider, fake):
    fake.script(Stall(5.0), Answer("on time"))
    backend = backend_for(provider, fake)
    assert backend.complete([Message.text("user", "hi")]).text == "on time"
    assert len(fake.requests) == 2


def test_time_outs_until_the_last_attempt_make_the_model_unavailable(provider, fake):
    fake.script(Stall(5.0), Stall(5.0))
    backend = backend_for(provider, fake, retry=RetryPolicy(max_retries=1, backoff_s=0.001, jitter=0.0))
    with pytest.raises(ModelUnavailable, match=r"after 2 attempts; last: time-out after 0.5 s") as caught:
        backend.complete([Message.text("user", "hi")])
    assert caught.value.last_status is None


def test_no_server_makes_the_model_unavailable(provider):
    with socket.socket() as probe:  # a port nobody listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    base_url = f"http://127.0.0.1:{port}" + ("/v1" if provider == "openai" else "")
    backend = make_backend(
        f"{provider}:test-model",
        base_url=base_url,
        env={},
        retry=RetryPolicy(max_retries=1, backoff_s=0.001, jitter=0.0),
        timeout_s=0.5,
    )
    with pytest.raises(
        ModelUnavailable, match=f"after 2 attempts; last: no connection to http://127.0.0.1:{port}"
    ):
        backend.complete([Message.text("user", "hi")])


@pytest.mark.parametrize(
    ("provider", "variant"),
    [
        ("openai", "refusal"),  # message.refusal
        ("openai", "content_filter"),  # finish_reason content_filter
        ("gemini", "refusal"),  # finishReason SAFETY
        ("gemini", "blocked_prompt"),  # no candidates, promptFeedback.blockReason
        ("anthropic", "refusal"),  # stop_reason refusal
    ],
)
def test_a_refusal_is_an_error_that_says_so(provider, fake, variant):
    fake.script(Refuse("I will not analyse this video.", variant=variant))
    backend = backend_for(provider, fake)
    with pytest.raises(ModelRefusal, match=r"test-model \(final\) refused to answer") as caught:
        backend.complete([Message.text("user", "hi")], stage="final")
    assert caught.value.reason == "refusal"
    if provider in ("openai", "anthropic") and variant == "refusal":
        assert "I will not analyse this video." in str(caught.value)
    if provider == "gemini":
        assert ("SAFETY" if variant == "refusal" else "PROHIBITED_CONTENT") in str(caught.value)
    assert backend.log.total.calls == 1  # a refusal is paid for, and counted


def test_an_empty_reply_is_an_error_that_says_so(provider, fake):
    fake.script(Empty())
    with pytest.raises(ModelRefusal, match="gave an empty reply") as caught:
        backend_for(provider, fake).complete([Message.text("user", "hi")])
    assert caught.value.reason == "empty"


def test_a_truncated_reply_is_an_error_that_keeps_the_text(provider, fake):
    fake.script(Truncate("Grasp(arm='right', obj"))
    with pytest.raises(ModelReplyTruncated, match="output limit of 64 tokens.*raise max tokens") as caught:
        backend_for(provider, fake).complete([Message.text("user", "hi")], max_tokens=64)
    assert caught.value.reply.text == "Grasp(arm='right', obj"


def test_a_wrong_key_error_names_the_variable_and_never_shows_the_key(provider, fake):
    status = 403 if provider == "gemini" else 401  # Gemini answers a bad key with 400/403
    fake.script(Fail(status, message=f"Incorrect API key provided: {SECRET}."))
    with pytest.raises(ModelRequestError) as caught:
        backend_for(provider, fake).complete([Message.text("user", "hi")])
    message = str(caught.value)
    assert SECRET not in message and "[redacted]" in message
    assert {"openai": "OPENAI_API_KEY", "gemini": "GEMINI_API_KEY", "anthropic": "ANTHROPIC_API_KEY"}[
        provider
    ] in message
