"""``Find`` with boxes from a model (``--find-vlm``), against the fake OpenAI and Gemini servers."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from chain_of_modality.robot.find_vlm import ModelBoxes, parse_box
from chain_of_modality.robot.perception import Perception
from chain_of_modality.tasks import get_task
from chain_of_modality.trials import build_robot
from fakes.fixtures import loopback_without_proxy  # noqa: F401 - an autouse fixture
from fakes.providers import FAKES, backend_for
from fakes.server import Answer


@pytest.mark.parametrize(
    ("reply", "box"),
    [
        ("[10, 20, 110, 220]", (10, 20, 110, 220)),
        ("The cap is at [10.4, 20, 110, 220.6] in the image.", (10, 20, 110, 221)),
        ('{"x_min": 5, "y_min": 6, "x_max": 700, "y_max": 80}', (5, 6, 639, 80)),  # clipped to the image
        ("none", None),
        ("Not visible.", None),
    ],
)
def test_box_replies_are_read(reply, box):
    assert parse_box(reply, 640, 480) == box


@pytest.mark.parametrize(
    ("reply", "message"),
    [
        ("the cap is on the left", "no box"),
        ("[50, 50, 40, 60]", "is empty"),
        ("[700, 500, 800, 600]", "outside the 640x480 image"),
    ],
)
def test_unusable_box_replies_say_why(reply, message):
    with pytest.raises(ValueError, match=message):
        parse_box(reply, 640, 480)


@pytest.fixture(scope="module")
def bottle_robot():
    task = get_task("open_bottle")
    variation = dataclasses.replace(task.variation(np.random.default_rng(1), bottle=0), distractors=())
    robot = build_robot(task, variation)
    yield robot, variation
    robot.close()


@pytest.mark.parametrize("provider", ["openai", "gemini"])
def test_a_model_box_is_lifted_to_the_object_like_the_segmentations(bottle_robot, provider):
    robot, variation = bottle_robot
    truth = robot.find("cap")
    view = robot.perception.camera.view(robot.sim.data)
    rows, columns = np.nonzero(np.isin(view.geoms, robot.perception._object_geoms["cap"]))
    margin = 6  # a model's box is looser than the segmentation's
    box = [columns.min() - margin, rows.min() - margin, columns.max() + margin, rows.max() + margin]
    with FAKES[provider]() as server:
        server.script(Answer("I cannot tell."), Answer(f"```json\n{box}\n```"))
        boxes = ModelBoxes(backend_for(provider, server))
        perception = Perception(robot.sim.model, robot.objects, frozenset(), boxes)
        found = perception.find(robot.sim.data, "cap")
        perception.close()
        first, second = server.requests
    assert len(server.requests) == 2  # the unusable first reply was re-asked once
    assert "no box" in str(second.body)
    assert "cap" in str(first.body)
    assert np.hypot(found[0] - variation.x, found[1] - variation.y) < 0.01
    assert abs(found.high[2] - truth.high[2]) < 0.01  # the box's table pixels are dropped
