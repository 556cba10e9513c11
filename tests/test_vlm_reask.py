"""Re-asking a model whose reply the parser rejects, against each fake API."""

from __future__ import annotations

import pytest

from chain_of_modality.plan import TaskPlan
from chain_of_modality.vlm import Message, ModelRefusal, ModelReplyUnusable, complete_parsed
from fakes.fixtures import loopback_without_proxy  # noqa: F401 - an autouse fixture
from fakes.providers import FAKES, backend_for
from fakes.server import Answer, Refuse

GOOD = (
    "Grasp(arm='right', object='cap', force=80)\nTwist(arm='right', direction='counterclockwise', angle=180)"
)
QUESTION = [Message.text("system", "Answer with a plan."), Message.text("user", "What did the person do?")]


@pytest.fixture(params=sorted(FAKES))
def provider(request):
    return request.param


@pytest.fixture
def fake(provider):
    with FAKES[provider]() as server:
        yield server


def test_a_malformed_reply_is_repaired_by_re_asking_with_the_parser_message(provider, fake):
    fake.script(Answer("The person grasps the cap firmly.", tokens_in=100, tokens_out=10), Answer(GOOD))
    backend = backend_for(provider, fake)

    plan, transcript = complete_parsed(backend, QUESTION, TaskPlan.from_text, stage="final")

    assert plan == TaskPlan.from_text(GOOD)
    reask = transcript[3].joined_text
    assert reask.startswith("Your answer could not be used: not a call: 'The person grasps the cap firmly.'")
    assert "Answer again with the complete answer in the format asked for above" in reask
    # The second request carries the whole exchange, the failed reply included.
    turns = fake.conversation(fake.requests[1].body)
    assert turns == [
        ("system", ["Answer with a plan."]),
        ("user", ["What did the person do?"]),
        ("assistant", ["The person grasps the cap firmly."]),
        ("user", [reask]),
    ]
    assert [m.role for m in transcript] == ["system", "user", "assistant", "user", "assistant"]
    assert transcript[-1].joined_text == GOOD
    assert backend.log.report().stages["final"].calls == 2


def test_re_asking_stops_after_two_re_asks_and_keeps_everything(provider, fake):
    fake.script(*(Answer(f"attempt {k}", tokens_in=100, tokens_out=10) for k in range(3)))
    backend = backend_for(provider, fake)

    with pytest.raises(
        ModelReplyUnusable, match=r"no usable reply after 3 attempts; last problem: not a call"
    ) as caught:
        complete_parsed(backend, QUESTION, TaskPlan.from_text)

    assert len(fake.requests) == 3
    error = caught.value
    assert [reply.text for reply in error.replies] == ["attempt 0", "attempt 1", "attempt 2"]
    assert [m.joined_text for m in error.transcript if m.role == "assistant"] == [
        "attempt 0",
        "attempt 1",
        "attempt 2",
    ]
    assert (error.usage.calls, error.usage.tokens_in, error.usage.tokens_out) == (3, 300, 30)
    assert "attempt 2" in str(error.last_error)


def test_a_refusal_during_re_asks_keeps_the_transcript_so_far(provider, fake):
    fake.script(Answer("not a plan"), Refuse("I will not continue."))
    with pytest.raises(ModelRefusal) as caught:
        complete_parsed(backend_for(provider, fake), QUESTION, TaskPlan.from_text)
    assert [m.role for m in caught.value.transcript] == ["system", "user", "assistant", "user"]
    assert [reply.text for reply in caught.value.replies] == ["not a plan"]


def test_other_parser_errors_are_not_re_asked(provider, fake):
    fake.script(Answer(GOOD))

    def broken(text: str) -> None:
        raise KeyError("a bug in the parser")

    with pytest.raises(KeyError):
        complete_parsed(backend_for(provider, fake), QUESTION, broken)
    assert len(fake.requests) == 1
