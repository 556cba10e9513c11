"""What each strategy sends to a model, checked on the wire of loopback fakes of the real APIs.

The fixed demo (tests/golden/prompts/demo/: a short synthetic bottle opening, EMG and hand tracks)
is analysed through the real SDKs against the fake servers; the tests read each request back as
the API would (``fake.conversation``) and check which modality's data each one carries.
"""

from __future__ import annotations

import builtins
import io
import os
import re
import shutil
from pathlib import Path

import pytest

from chain_of_modality.demo import load_demo
from chain_of_modality.plan import TaskPlan
from chain_of_modality.reasoning import (
    AnalysisConfig,
    AnalysisResult,
    MissingModalityError,
    ReasoningConfigError,
    analyze,
    preview,
)
from chain_of_modality.reasoning.encode import force_table, hand_table
from chain_of_modality.reasoning.example import load_example
from chain_of_modality.reasoning.material import demo_material
from chain_of_modality.reasoning.prompt import stage_instruction
from chain_of_modality.vlm import ImagePart, Message, ModelRefusal, ModelReplyUnusable, TextPart
from chain_of_modality.vlm.reask import REASK_TEMPLATE
from chain_of_modality.vlm.tokens import estimate_tokens
from fakes.fixtures import loopback_without_proxy  # noqa: F401 - an autouse fixture
from fakes.providers import FAKES, backend_for
from fakes.server import Answer, Refuse

DEMO = Path(__file__).parent / "golden" / "prompts" / "demo"
FORCE_HEADER = "t_s | force at t"  # the first line of every force table
HAND_HEADER = "t_s L_thumb L_middle R_thumb R_middle"  # the first line of every fingertip table
FORCE_REPLY = "Three force events: 1.70-2.33 s medium, 2.83-3.43 s medium, 3.97-4.53 s medium."
HAND_REPLY = "The right hand grasps, twists counterclockwise and releases in each force event."
IMAGE_REPLY = "The left hand holds the bottle; the right hand turns its cap."
PLAN_TEXT = (
    "Grasp(arm='left', object='bottle', force=85)\n"
    "Grasp(arm='right', object='cap', force=50)\n"
    "Twist(arm='right', direction='counterclockwise', angle=120)\n"
    "Release(arm='right', object='cap')"
)
PLAN_REPLY = f"Final plan:\n{PLAN_TEXT}"
SECTIONS_REPLY = (
    f"## Force analysis\n{FORCE_REPLY}\n\n## Hand analysis\n{HAND_REPLY}\n\n"
    f"## Image analysis\n{IMAGE_REPLY}\n\n## Final plan\n{PLAN_TEXT}"
)


@pytest.fixture(scope="module")
def demo():
    with load_demo(DEMO) as loaded:
        yield loaded


@pytest.fixture
def openai_fake():
    with FAKES["openai"]() as server:
        yield server


def texts(turn) -> str:
    """The text parts of one (role, parts) turn, joined."""
    return "\n".join(part for part in turn[1] if isinstance(part, str))


def images(turn) -> list[bytes]:
    return [part[1] for part in turn[1] if not isinstance(part, str)]


def conversations(fake) -> list[list]:
    return [fake.conversation(request.body) for request in fake.requests]


def image_size(data: bytes) -> tuple[int, int]:
    from PIL import Image

    with Image.open(io.BytesIO(data)) as image:
        return image.size


def test_com_sends_one_modality_a_turn_then_asks_for_the_plan(demo, openai_fake):
    openai_fake.script(Answer(FORCE_REPLY), Answer(HAND_REPLY), Answer(IMAGE_REPLY), Answer(PLAN_REPLY))
    config = AnalysisConfig()
    result = analyze(demo, backend_for("openai", openai_fake), config)

    material = demo_material(demo, config)
    force, hands = force_table(material.force), hand_table(material.hands)
    first, second, third, last = conversations(openai_fake)
    # Force turn: the force series (the example's and the demo's), no image at all, no fingertips.
    assert [role for role, _ in first] == ["system", "user"]
    assert force in texts(first[1]) and texts(first[1]).count(FORCE_HEADER) == 2
    assert not images(first[1]) and HAND_HEADER not in texts(first[1])
    # Hand turn: carries the force analysis, not the force data again (a note stands for that turn),
    # adds the fingertip series, still no image.
    assert [role for role, _ in second] == ["system", "user", "assistant", "user"]
    assert second[0] == first[0] and texts(second[2]) == FORCE_REPLY
    assert "left out" in texts(second[1]) and FORCE_HEADER not in texts(second[1])
    assert hands in texts(second[3]) and texts(second[3]).count(HAND_HEADER) == 2
    assert FORCE_HEADER not in texts(second[3]) and not any(images(turn) for turn in second)
    # Image turn: the K frames of the example and of the demo, after both earlier analyses (not their data).
    assert third[:3] == second[:3] and texts(third[4]) == HAND_REPLY
    assert not any(HAND_HEADER in texts(turn) or FORCE_HEADER in texts(turn) for turn in third[:5])
    frames = images(third[5])
    assert len(frames) == 2 * config.frames
    assert {image_size(frame) for frame in frames[config.frames :]} == {(256, 192)}  # the demo's own size
    assert HAND_HEADER not in texts(third[5]) and FORCE_HEADER not in texts(third[5])
    parts = third[5][1]
    labels = [parts[i - 1].splitlines()[-1] for i, part in enumerate(parts) if not isinstance(part, str)]
    assert all(re.fullmatch(r"frame at t=\d+\.\d\d s", label) for label in labels)  # each frame says its time
    # Final turn: every analysis above it, the skills, a request for the plan, and no data at all.
    assert last[:5] == third[:5] and texts(last[6]) == IMAGE_REPLY
    assert "Final plan:" in texts(last[7]) and "- Grasp(arm, object, force)" in texts(last[7])
    assert "- Grasp(" not in texts(first[0])  # the skills come with the plan request only
    assert not any(images(turn) or FORCE_HEADER in texts(turn) for turn in last)

    assert result.plan == TaskPlan.from_text(PLAN_TEXT)
    assert dict(result.stages) == {
        "force": FORCE_REPLY,
        "hand": HAND_REPLY,
        "image": IMAGE_REPLY,
        "final": PLAN_REPLY,
    }
    assert result.usage.total.calls == 4 and result.usage.total.tokens_in == 4 * 123
    assert list(result.usage.stages) == ["force", "hand", "image", "final"]
    assert result.prompt_tokens == sent_tokens(openai_fake, "openai") > 0
    document = result.to_json()
    assert document["plan"] == TaskPlan.from_text(PLAN_TEXT).to_json()["steps"]
    assert (document["calls"], document["tokens_in"], document["tokens_out"], document["cache_hits"]) == (
        4,
        492,
        180,
        0,
    )


def test_merged_sends_everything_interleaved_in_one_request(demo, openai_fake):
    openai_fake.script(Answer(PLAN_REPLY))
    config = AnalysisConfig(strategy="merged")
    result = analyze(demo, backend_for("openai", openai_fake), config)

    [conversation] = conversations(openai_fake)
    assert [role for role, _ in conversation] == ["system", "user"]
    parts = conversation[1][1]
    assert len(images(conversation[1])) == 2 * config.frames
    # Interleaved: every frame of the demo is followed by the force and fingertip rows of its stretch.
    demo_parts = parts[parts.index(next(p for p in parts if isinstance(p, str) and "to analyse" in p)) :]
    after_frames = [demo_parts[i + 1] for i, part in enumerate(demo_parts[:-1]) if not isinstance(part, str)]
    assert all(FORCE_HEADER in text and HAND_HEADER in text for text in after_frames[:-1])
    assert result.plan == TaskPlan.from_text(PLAN_TEXT)
    assert dict(result.stages) == {"final": PLAN_REPLY}


def test_sep_sep_analyses_each_modality_alone_then_plans_from_the_analyses(demo, openai_fake):
    openai_fake.script(Answer(FORCE_REPLY), Answer(HAND_REPLY), Answer(IMAGE_REPLY), Answer(PLAN_REPLY))
    result = analyze(demo, backend_for("openai", openai_fake), AnalysisConfig(strategy="sep-sep"))

    force_turn, hand_turn, image_turn, final = conversations(openai_fake)
    assert all(
        [role for role, _ in turn] == ["system", "user"]
        for turn in (force_turn, hand_turn, image_turn, final)
    )
    assert FORCE_HEADER in texts(force_turn[1]) and HAND_HEADER not in texts(force_turn[1])
    assert HAND_HEADER in texts(hand_turn[1]) and FORCE_HEADER not in texts(hand_turn[1])
    assert FORCE_REPLY not in texts(hand_turn[1])  # independent: no earlier analysis
    assert (
        images(image_turn[1])
        and FORCE_HEADER not in texts(image_turn[1])
        and HAND_HEADER not in texts(image_turn[1])
    )
    assert not images(force_turn[1]) and not images(hand_turn[1])
    final_text = texts(final[1])
    assert all(reply in final_text for reply in (FORCE_REPLY, HAND_REPLY, IMAGE_REPLY))
    assert not images(final[1]) and FORCE_HEADER not in final_text and HAND_HEADER not in final_text
    assert result.plan == TaskPlan.from_text(PLAN_TEXT) and result.usage.total.calls == 4


def test_single_chain_puts_the_staged_instructions_in_one_request(demo, openai_fake):
    openai_fake.script(Answer(SECTIONS_REPLY))
    result = analyze(demo, backend_for("openai", openai_fake), AnalysisConfig(chain="single"))

    [conversation] = conversations(openai_fake)
    user = texts(conversation[1])
    headings = ["## Force analysis", "## Hand analysis", "## Image analysis", "## Final plan"]
    positions = [user.rindex(heading) for heading in headings]  # the instruction lists them last, in order
    assert positions == sorted(positions)
    assert FORCE_HEADER in user and HAND_HEADER in user and images(conversation[1])
    assert "builds on the ones before it" in user
    assert all(stage_instruction(stage) in user for stage in ("force", "hand", "image"))
    assert dict(result.stages) == {
        "force": FORCE_REPLY,
        "hand": HAND_REPLY,
        "image": IMAGE_REPLY,
        "final": PLAN_TEXT,
    }
    assert result.plan == TaskPlan.from_text(PLAN_TEXT)


@pytest.mark.parametrize(
    ("modalities", "absent"),
    [
        (("image",), (FORCE_HEADER, HAND_HEADER)),
        (("force", "hand"), ("frame at t=",)),
        (("hand", "image"), (FORCE_HEADER, "armband")),
        (("force", "image"), (HAND_HEADER, "Hand pose")),
    ],
)
def test_modality_ablations_remove_their_parts_from_every_request(demo, openai_fake, modalities, absent):
    replies = {"force": FORCE_REPLY, "hand": HAND_REPLY, "image": IMAGE_REPLY}
    openai_fake.script(*(Answer(replies[m]) for m in modalities), Answer(PLAN_REPLY))
    result = analyze(demo, backend_for("openai", openai_fake), AnalysisConfig(modalities=modalities))

    turns = conversations(openai_fake)
    assert len(turns) == len(modalities) + 1  # a turn per modality, then the plan
    everything = "\n".join(texts(turn) for conversation in turns for turn in conversation)
    assert not any(text in everything for text in absent)
    assert any(images(turn) for conversation in turns for turn in conversation) == ("image" in modalities)
    assert not any(images(turn) for turn in turns[-1])  # the plan request carries analyses, not frames
    assert list(result.stages) == [*modalities, "final"]


def test_hints_add_the_detected_events_beside_the_series(demo):
    plain = preview(demo, AnalysisConfig())
    hinted = preview(demo, AnalysisConfig(hints=True))
    force_turn, hand_turn = hinted.requests[0].messages[-1], hinted.requests[1].messages[-1]
    assert force_turn.joined_text.count("Detected force events") == 2  # the example's and the demo's
    assert hand_turn.joined_text.count("Detected grip changes") == 2
    assert hand_turn.joined_text.count("Hand motion during each force event") == 2
    assert not any("Detected" in r.messages[-1].joined_text for r in plain.requests)
    assert hinted.prompt_tokens > plain.prompt_tokens
    # Without force, the hand hints cannot refer to force events (they would smuggle force in).
    no_force = preview(demo, AnalysisConfig(hints=True, modalities=("hand", "image")))
    text = "\n".join(r.messages[-1].joined_text for r in no_force.requests)
    assert "Detected grip changes" in text and "force event" not in text.replace("no force event", "")


def test_an_unreadable_plan_is_asked_for_again_with_the_parsers_complaint(demo, openai_fake):
    broken = "Final plan:\nTwist(arm='right', angle=120)"  # a twist without its direction
    openai_fake.script(
        Answer(FORCE_REPLY), Answer(HAND_REPLY), Answer(IMAGE_REPLY), Answer(broken), Answer(PLAN_REPLY)
    )
    result = analyze(demo, backend_for("openai", openai_fake), AnalysisConfig())

    reask = conversations(openai_fake)[-1]
    assert texts(reask[-2]) == broken
    complaint = texts(reask[-1])
    assert complaint.startswith(REASK_TEMPLATE.split("{")[0]) and "direction" in complaint
    assert result.plan == TaskPlan.from_text(PLAN_TEXT) and result.stages["final"] == PLAN_REPLY
    assert result.usage.stages["final"].calls == 2
    assert result.prompt_tokens == sent_tokens(openai_fake, "openai")  # the re-ask counted too


def message_of(turn):
    """A turn read back from the wire as a Message again."""
    role, parts = turn
    return Message(role, tuple(TextPart(p) if isinstance(p, str) else ImagePart(p[1], p[0]) for p in parts))


def sent_tokens(fake, provider: str) -> int:
    """Estimated prompt tokens of every request the fake received."""
    return sum(
        estimate_tokens([message_of(turn) for turn in conversation], provider=provider)
        for conversation in conversations(fake)
    )


def test_a_plan_that_stays_unreadable_fails_after_two_reasks(demo, openai_fake):
    openai_fake.script(Answer("Final plan:\nnothing to see"), Answer("still nothing"), Answer("no"))
    with pytest.raises(ModelReplyUnusable, match=r"after 3 attempts; last problem: no plan steps found"):
        analyze(demo, backend_for("openai", openai_fake), AnalysisConfig(strategy="merged"))
    assert len(openai_fake.requests) == 3


def test_a_refusal_stops_the_chain_with_an_error_that_says_so(demo, openai_fake):
    openai_fake.script(Refuse("I will not analyse this recording."))
    with pytest.raises(ModelRefusal, match=r"test-model \(force\) refused to answer: I will not analyse"):
        analyze(demo, backend_for("openai", openai_fake), AnalysisConfig())
    assert len(openai_fake.requests) == 1  # no later turn is sent


def test_a_refusal_written_as_an_answer_is_one_too(demo, openai_fake):
    openai_fake.script(Answer(FORCE_REPLY), Answer("I'm sorry, but I can't help with analysing people."))
    with pytest.raises(ModelRefusal, match=r"\(hand\) refused to analyse the hand data: I'm sorry"):
        analyze(demo, backend_for("openai", openai_fake), AnalysisConfig())


@pytest.mark.parametrize("provider", ["gemini", "anthropic"])
def test_com_over_the_other_providers(demo, provider):
    with FAKES[provider]() as fake:
        fake.script(Answer(FORCE_REPLY), Answer(HAND_REPLY), Answer(IMAGE_REPLY), Answer(PLAN_REPLY))
        result = analyze(demo, backend_for(provider, fake), AnalysisConfig(frames=4))
        turns = conversations(fake)
    assert len(turns) == 4
    assert FORCE_HEADER in texts(turns[0][-1]) and not any(images(turn) for turn in turns[0])
    assert HAND_HEADER in texts(turns[1][-1]) and texts(turns[1][-2]) == FORCE_REPLY
    assert len(images(turns[2][-1])) == 8  # K = 4 of the example, 4 of the demo
    assert [texts(turn) for turn in turns[3] if turn[0] == "assistant"] == [
        FORCE_REPLY,
        HAND_REPLY,
        IMAGE_REPLY,
    ]
    assert result.plan == TaskPlan.from_text(PLAN_TEXT)
    assert result.prompt_tokens == sent_tokens(fake, provider) > 0


def test_analysis_never_opens_plan_json_or_synth_json(tmp_path, openai_fake, monkeypatch):
    folder = tmp_path / "demo"
    shutil.copytree(DEMO, folder)
    # Misleading answers: if anything read them, the requests would change.
    (folder / "plan.json").write_text('{"format": "chain-of-modality-plan", "version": 1, "steps": []}')
    (folder / "synth.json").write_text('{"task": "press_cube", "seed": 99}')
    opened: list[str] = []
    for module, name in ((builtins, "open"), (io, "open"), (os, "open")):
        original = getattr(module, name)

        def spy(file, *args, _original=original, **kwargs):
            opened.append(os.fspath(file) if isinstance(file, str | os.PathLike) else repr(file))
            return _original(file, *args, **kwargs)

        monkeypatch.setattr(module, name, spy)
    replies = (Answer(FORCE_REPLY), Answer(HAND_REPLY), Answer(IMAGE_REPLY), Answer(PLAN_REPLY))
    openai_fake.script(*replies)
    with load_demo(folder) as demo:
        analyze(demo, backend_for("openai", openai_fake), AnalysisConfig(hints=True))
    monkeypatch.undo()
    assert opened, "the spy saw no file at all: it is not in place"
    assert not [path for path in opened if Path(path).name in ("plan.json", "synth.json")]

    with_answers = [request.body for request in openai_fake.requests]
    (folder / "plan.json").unlink()
    (folder / "synth.json").unlink()
    openai_fake.requests.clear()
    openai_fake.script(*replies)
    with load_demo(folder) as demo:
        analyze(demo, backend_for("openai", openai_fake), AnalysisConfig(hints=True))
    assert [request.body for request in openai_fake.requests] == with_answers


def test_a_demo_without_hand_tracks_names_the_command_that_makes_them(tmp_path):
    folder = tmp_path / "demo"
    shutil.copytree(DEMO, folder)
    (folder / "hands.json").unlink()
    with load_demo(folder) as demo:
        with pytest.raises(MissingModalityError, match=rf"no hand tracks .*run `com hands {folder}`"):
            preview(demo, AnalysisConfig())
        assert preview(demo, AnalysisConfig(modalities=("force", "image"))).requests  # fine without hand


def test_a_demo_without_force_says_how_to_go_on(make_demo):
    spec = make_demo(emg=False, hands=True)
    with (
        load_demo(spec.path) as demo,
        pytest.raises(MissingModalityError, match="no force recording .*--modalities no-force"),
    ):
        preview(demo, AnalysisConfig())


def test_a_sound_demo_gets_the_sound_description_and_the_sound_example(make_demo):
    spec = make_demo(emg=False, audio="wav", hands=True, n_frames=90)
    with load_demo(spec.path) as demo:
        requests = preview(demo, AnalysisConfig()).requests
    force_turn = requests[0].messages[-1].joined_text
    assert "**Force (sound).**" in force_turn and "muscle activity" not in force_turn
    assert "The sound shows" in force_turn  # the example's expected analysis of its own sound
    example = load_example()
    assert force_table_of_example("audio") in force_turn and force_table_of_example("emg") not in force_turn
    assert example.findings["audio"].force != example.findings["emg"].force


def force_table_of_example(kind: str) -> str:
    from chain_of_modality.reasoning.encode import force_text

    return force_text(load_example().force[kind], AnalysisConfig().signal_rate_hz)


def test_another_reasoner_plugs_in(demo):
    class Fixed:
        def analyze(self, demo, config):
            return AnalysisResult(TaskPlan.from_text(PLAN_TEXT), {"final": config.strategy})

    result = analyze(demo, Fixed(), AnalysisConfig(strategy="sep-sep"))
    assert result.stages == {"final": "sep-sep"} and len(result.plan) == 4
    with pytest.raises(ReasoningConfigError, match="cannot analyse with 42"):
        analyze(demo, 42, AnalysisConfig())
