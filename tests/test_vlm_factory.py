"""Backends from specs: providers, keys from the given environment only, helpful errors."""

from __future__ import annotations

import logging
import subprocess
import sys

import pytest

from chain_of_modality.vlm import Message, MissingAPIKey, UnknownBackendError, make_backend
from fakes.fixtures import loopback_without_proxy  # noqa: F401 - an autouse fixture
from fakes.gemini_server import FakeGemini
from fakes.openai_server import FakeOpenAI
from fakes.providers import FAKES, SECRET, backend_for
from fakes.server import Answer, Fail


@pytest.mark.parametrize(
    ("spec", "env", "kind", "name"),
    [
        ("openai:gpt-4o", {"OPENAI_API_KEY": "k"}, "openai", "openai:gpt-4o"),
        ("gemini:gemini-2.5-flash", {"GOOGLE_API_KEY": "k"}, "gemini", "gemini:gemini-2.5-flash"),
        (
            "anthropic:claude-sonnet-4-5",
            {"ANTHROPIC_API_KEY": "k"},
            "anthropic",
            "anthropic:claude-sonnet-4-5",
        ),
        ("OpenAI: gpt-4o-mini ", {"OPENAI_API_KEY": "k"}, "openai", "openai:gpt-4o-mini"),
    ],
)
def test_a_spec_makes_its_provider_backend(spec, env, kind, name):
    backend = make_backend(spec, env=env)
    assert (backend.kind, backend.name, backend.endpoint) == (kind, name, None)


@pytest.mark.parametrize(
    ("spec", "variable"),
    [
        ("openai:gpt-4o", "OPENAI_API_KEY"),
        ("gemini:gemini-2.5-flash", "GEMINI_API_KEY or GOOGLE_API_KEY"),
        ("anthropic:claude-sonnet-4-5", "ANTHROPIC_API_KEY"),
    ],
)
def test_a_missing_key_names_the_variable_to_set(spec, variable):
    with pytest.raises(MissingAPIKey, match=f"no API key; set {variable} in the environment"):
        make_backend(spec, env={})


def test_the_process_environment_is_not_read(monkeypatch):
    monkeypatch.setenv("OPENAI_API_KEY", "from-the-process-environment")
    with pytest.raises(MissingAPIKey):
        make_backend("openai:gpt-4o", env={})
    with FakeOpenAI() as fake:  # nor by the SDK: a local server gets the placeholder
        fake.script(Answer("ok"))
        make_backend("openai:m", base_url=fake.base_url, env={}).complete([Message.text("user", "hi")])
    assert fake.requests[0].headers["authorization"] == "Bearer no-key-needed"


def test_gemini_prefers_its_own_key_variable():
    with FakeGemini() as fake:
        fake.script(Answer("ok"))
        env = {"GEMINI_API_KEY": "gemini-key", "GOOGLE_API_KEY": "google-key"}
        make_backend("gemini:m", base_url=fake.base_url, env=env).complete([Message.text("user", "hi")])
    assert fake.requests[0].headers["x-goog-api-key"] == "gemini-key"


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("opnai:gpt-4o", "unknown backend 'opnai:gpt-4o'; did you mean 'openai'?"),
        ("gpt-4o", "unknown backend 'gpt-4o'; did you mean 'openai:gpt-4o'?"),
        ("claude:claude-sonnet-4-5", "did you mean 'anthropic'?"),
        ("google:gemini-2.5-pro", "did you mean 'gemini'?"),
        ("ollama:llava", "did you mean 'openai'?"),
        ("zzz:q", "unknown backend 'zzz:q'; backends are openai:..., gemini:..., anthropic:..., replay:..."),
        ("openai:", "backend 'openai:' names no model: write openai:gpt-4o"),
        ("replay:", "backend 'replay:' names no file: write replay:FILE"),
        ("builtin", "'builtin' is the offline reasoner, not a model"),
    ],
)
def test_a_bad_spec_gets_a_helpful_error(spec, message):
    with pytest.raises(UnknownBackendError) as caught:
        make_backend(spec, env={"OPENAI_API_KEY": "k"})
    assert message in str(caught.value)


def test_a_base_url_does_not_apply_to_replay(tmp_path):
    with pytest.raises(UnknownBackendError, match="--base-url does not apply to replay"):
        make_backend(f"replay:{tmp_path / 'run.jsonl'}", base_url="http://127.0.0.1:1")


def test_the_sdks_load_only_when_their_backend_is_made():
    code = (
        "import sys, chain_of_modality.vlm as v; "
        "print(sorted(m for m in ('openai', 'anthropic', 'google.genai') if m in sys.modules))"
    )
    output = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert output.strip() == "[]"


@pytest.mark.parametrize("provider", sorted(FAKES))
def test_the_key_appears_in_no_log_file_or_error(provider, tmp_path, caplog):
    caplog.set_level(logging.DEBUG)
    files = {"cache_path": tmp_path / "vlm.sqlite", "record": tmp_path / "run.jsonl"}
    with FAKES[provider]() as fake:
        fake.script(Fail(429, message=f"slow down, {SECRET}"), Answer("Wipe(arm='right', force=40)"))
        backend = backend_for(provider, fake, **files)
        backend.complete([Message.text("user", "hi")], stage="final")
        backend.complete([Message.text("user", "hi")], stage="final")  # a cache hit
    assert "retry 1/2" in caplog.text and "[redacted]" in caplog.text
    assert SECRET not in caplog.text and SECRET not in repr(backend)
    for path in tmp_path.iterdir():
        assert SECRET.encode() not in path.read_bytes(), path.name
