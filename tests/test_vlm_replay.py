"""Recording replies to JSONL and answering from the recording, offline."""

from __future__ import annotations

import json
import threading

import pytest

from chain_of_modality.vlm import (
    DEFAULT_MAX_TOKENS,
    ImagePart,
    Message,
    Recorder,
    ReplayError,
    Reply,
    TextPart,
    make_backend,
)
from chain_of_modality.vlm.messages import request_document
from fakes.fixtures import loopback_without_proxy  # noqa: F401 - an autouse fixture
from fakes.gemini_server import FakeGemini
from fakes.providers import SECRET, backend_for, photo_jpeg
from fakes.server import Answer

FORCE = [Message.text("system", "You read force."), Message.text("user", "Force: 0.1 0.8 0.9 0.2")]
IMAGE = [
    Message("user", (TextPart("Frame at 2.0 s:"), ImagePart(photo_jpeg(), "image/jpeg", label="frame 60")))
]


@pytest.fixture
def recording(tmp_path):
    """A record file of two answers from the fake Gemini, made through the real SDK."""
    path = tmp_path / "run.jsonl"
    with FakeGemini() as fake:
        fake.script(
            Answer("a firm grasp", tokens_in=40, tokens_out=4), Answer("the cap turns", tokens_in=300)
        )
        backend = backend_for("gemini", fake, record=path)
        backend.complete(FORCE, stage="force", seed=3)
        backend.complete(IMAGE, stage="image", seed=3)
    return path


def test_replay_answers_the_recorded_requests_without_a_server(recording):
    replay = make_backend(f"replay:{recording}")
    force = replay.complete(FORCE, stage="force", seed=3)
    image = replay.complete(IMAGE, stage="image", seed=3)
    assert force == Reply("a firm grasp", "test-model-001", 40, 4, latency_s=force.latency_s)
    assert (image.text, image.tokens_in) == ("the cap turns", 300)
    assert replay.log.total.calls == 2 and replay.log.total.tokens_in == 340


def test_a_record_line_holds_the_request_with_images_as_hashes_and_no_key(recording):
    text = recording.read_text()
    lines = [json.loads(line) for line in text.splitlines()]
    assert [line["stage"] for line in lines] == ["force", "image"]
    assert lines[0]["backend"] == "gemini" and lines[0]["model"] == "test-model"
    assert lines[0]["response"]["text"] == "a firm grasp"
    image = lines[1]["request"]["messages"][0]["parts"][1]["image"]
    assert image["mime"] == "image/jpeg" and len(image["sha256"]) == 64
    assert len(text) < 5000  # the 33 kB photo is not in it
    assert SECRET not in text


def test_cache_hits_are_recorded_too(tmp_path):
    path = tmp_path / "run.jsonl"
    with FakeGemini() as fake:
        fake.script(Answer("once"))
        backend = backend_for("gemini", fake, record=path, cache_path=tmp_path / "vlm.sqlite")
        assert [backend.complete(FORCE).cached for _ in range(2)] == [False, True]
    assert len(path.read_text().splitlines()) == 2


@pytest.mark.parametrize(
    ("messages", "options", "where"),
    [
        (
            [FORCE[0], Message.text("user", "Force: 0.1 0.8 0.7 0.2")],
            {"seed": 3},
            "message 1 (user) part 0 differs from the closest recorded request: text differs at character 17",
        ),
        (
            FORCE,
            {"seed": 3, "temperature": 0.5},
            "temperature differs from the closest recorded request: asked 0.5",
        ),
        (
            [*FORCE, Message.text("assistant", "ok"), Message.text("user", "and?")],
            {"seed": 3},
            "it goes on past the closest recorded request at message 2 role",
        ),
    ],
)
def test_an_unrecorded_request_says_where_it_differs(recording, messages, options, where):
    with pytest.raises(ReplayError, match="run.jsonl has no answer to this request: ") as caught:
        make_backend(f"replay:{recording}").complete(messages, **options)
    assert where in str(caught.value)


def test_a_broken_record_file_names_the_line(recording):
    recording.write_text(recording.read_text() + '{"version": 1, "key": "abc"}\n')
    with pytest.raises(ReplayError, match=r"run.jsonl line 3 is not a record"):
        make_backend(f"replay:{recording}")


def test_a_missing_record_file_is_a_clear_error(tmp_path):
    with pytest.raises(ReplayError, match=r"replay file .*nothing.jsonl cannot be read"):
        make_backend(f"replay:{tmp_path / 'nothing.jsonl'}")


def test_answers_of_several_models_need_a_choice(tmp_path):
    path = tmp_path / "run.jsonl"
    document = request_document(FORCE, temperature=0.0, max_tokens=DEFAULT_MAX_TOKENS, seed=None)
    for provider, model in (("openai", "gpt-4o"), ("gemini", "gemini-2.5-flash")):
        identity = {"backend": provider, "model": model, "endpoint": None}
        Recorder(path).append(identity, document, Reply(f"answer of {model}", model, 1, 1), stage="force")
    with pytest.raises(
        ReplayError, match=r"several models \(gemini-2.5-flash, gpt-4o\): pick one, e.g. replay:"
    ):
        make_backend(f"replay:{path}").complete(FORCE)
    assert make_backend(f"replay:{path}@gpt-4o").complete(FORCE).text == "answer of gpt-4o"


def test_concurrent_appends_never_interleave(tmp_path):
    path = tmp_path / "run.jsonl"
    recorder = Recorder(path)
    long_text = "x" * 50_000
    from chain_of_modality.vlm.messages import request_document

    def write(worker: int) -> None:
        for k in range(20):
            document = request_document(
                [Message.text("user", f"{worker}-{k}")], temperature=0, max_tokens=1, seed=None
            )
            recorder.append(
                {"backend": "t", "model": "m", "endpoint": None},
                document,
                Reply(long_text, "m", 1, 1),
                stage="s",
            )

    threads = [threading.Thread(target=write, args=(w,)) for w in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    lines = path.read_text().splitlines()
    assert len(lines) == 80 and all(json.loads(line)["response"]["text"] == long_text for line in lines)
