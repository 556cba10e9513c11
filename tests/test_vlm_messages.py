"""Messages: what may be sent, and the canonical form the cache and replay files key on."""

from __future__ import annotations

import pytest

from chain_of_modality.vlm import ConversationError, ImagePart, Message, TextPart
from chain_of_modality.vlm.messages import check_conversation, request_document, request_key
from fakes.providers import photo_jpeg, photo_png

USER = Message.text("user", "a")


def key(messages, **options) -> str:
    params = {"temperature": 0.0, "max_tokens": 100, "seed": None, **options}
    return request_key(request_document(messages, **params))


def test_an_image_must_be_what_its_mime_says():
    with pytest.raises(ConversationError, match=r"image 'frame 3' is not a image/png file \(its first bytes"):
        ImagePart(photo_jpeg(), "image/png", label="frame 3")
    with pytest.raises(ConversationError, match="image mime 'image/bmp' is not supported"):
        ImagePart(photo_png(), "image/bmp")
    with pytest.raises(ConversationError, match="has no bytes"):
        ImagePart(b"", "image/png")


@pytest.mark.parametrize("role", ["system", "assistant"])
def test_only_user_messages_hold_images(role):
    with pytest.raises(ConversationError, match=f"a {role} message cannot hold an image"):
        Message(role, (ImagePart(photo_png()),))


def test_a_message_needs_a_known_role_and_a_tuple_of_parts():
    with pytest.raises(ConversationError, match="role 'model' is unknown"):
        Message("model", (TextPart("hi"),))
    with pytest.raises(ConversationError, match="non-empty tuple of parts"):
        Message("user", [TextPart("hi")])
    with pytest.raises(ConversationError, match="parts must be TextPart or ImagePart, got str"):
        Message("user", ("hi",))


@pytest.mark.parametrize(
    ("messages", "problem"),
    [
        ([], "the conversation is empty"),
        (
            [Message.text("user", "a"), Message.text("system", "b"), Message.text("user", "c")],
            "message 1 is a system",
        ),
        (
            [Message.text("user", "a"), Message.text("assistant", "b")],
            "the last message is from the assistant",
        ),
        ([Message.text("system", "only instructions")], "the last message is from the system"),
    ],
)
def test_a_conversation_breaking_a_rule_is_refused_before_sending(messages, problem):
    with pytest.raises(ConversationError, match=problem):
        check_conversation(messages)


def test_consecutive_turns_of_one_role_are_kept_as_given():
    messages = [Message.text("user", "force data"), Message.text("user", "hand data")]
    assert check_conversation(messages) == tuple(messages)


def test_the_canonical_form_hashes_images_and_leaves_labels_out():
    image = ImagePart(photo_png(), label="frame 0")
    document = request_document(
        [Message("user", (TextPart("see"), image))], temperature=0, max_tokens=9, seed=2
    )
    assert document == {
        "messages": [
            {
                "role": "user",
                "parts": [
                    {"text": "see"},
                    {"image": {"sha256": image.sha256, "mime": "image/png", "bytes": len(photo_png())}},
                ],
            }
        ],
        "temperature": 0.0,
        "max_tokens": 9,
        "seed": 2,
    }
    relabelled = Message("user", (TextPart("see"), ImagePart(photo_png(), label="another name")))
    assert key([Message("user", (TextPart("see"), image))]) == key([relabelled])


def test_the_key_changes_with_every_part_of_the_request():
    base = [Message.text("system", "s"), Message.text("user", "u")]
    keys = {
        key(base),
        key(base, temperature=0.5),
        key(base, max_tokens=101),
        key(base, seed=0),
        key([Message.text("system", "s"), Message.text("user", "u ")]),
        key([Message.text("user", "s"), Message.text("user", "u")]),
        key([Message.text("system", "s"), Message("user", (TextPart("u"), ImagePart(photo_png())))]),
        key([Message.text("system", "s"), Message("user", (TextPart("u"), ImagePart(photo_png(97))))]),
    }
    assert len(keys) == 8
    assert key(base, temperature=0) == key(base, temperature=0.0)
