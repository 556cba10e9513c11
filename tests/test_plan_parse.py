"""The tolerant reader of model replies: every accepted form gives the same plan; errors name the line."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from chain_of_modality.errors import PlanParseError
from chain_of_modality.plan import SKILLS, Step, TaskPlan
from chain_of_modality.plan.parse import looks_like_refusal, parse_plan
from chain_of_modality.plan.skills import ARMS, MOTION_DIRECTIONS, TWIST_DIRECTIONS
from chain_of_modality.tiers import TIER_FORCE

NAMES = (
    "cap",
    "bottle",
    "bottle_cap",
    "power_strip",
    "plug",
    "box",
    "drum",
    "cube",
    "white_board",
    "marker_2",
)
FORCE_WORDS = {
    "light": ("light", "soft", "gentle", "low", "Light", "light force"),
    "medium": ("medium", "moderate", "Medium"),
    "firm": ("firm", "hard", "strong", "high", "FIRM", "firm grip"),
}
TWIST_SPELLINGS = {
    "clockwise": ("clockwise", "cw", "CW", "Clockwise"),
    "counterclockwise": ("counterclockwise", "ccw", "counter-clockwise", "anticlockwise", "anti-clockwise"),
}
MOTION_SPELLINGS = {
    "forward": ("forwards",),
    "backward": ("back", "backwards"),
    "up": ("upward",),
    "down": ("downward",),
}
TURN_WORDS = {90.0: "quarter turn", 180.0: "half turn", 360.0: "a full turn", 720.0: "2 turns"}

# --- random valid plans ------------------------------------------------------------------------------

# 0 < force <= 1 everywhere in a plan reads as a 0-1 scale (and beside larger forces is refused).
forces = st.one_of(
    st.integers(0, 1000).map(lambda tenths: tenths / 10).filter(lambda force: not 0 < force <= 1),
    st.sampled_from(list(TIER_FORCE.values())),
)
angles = st.one_of(st.integers(0, 1080).map(float), st.sampled_from(list(TURN_WORDS)))
VALUES = {
    "name": st.sampled_from(NAMES),
    "force": forces,
    "angle": angles,
    "twist": st.sampled_from(TWIST_DIRECTIONS),
    "motion": st.sampled_from(MOTION_DIRECTIONS),
}


@st.composite
def steps(draw, spans: bool = False) -> Step:
    skill = draw(st.sampled_from(SKILLS))
    fields = {"skill": skill.name, "arm": draw(st.sampled_from(ARMS))}
    for param in skill.params[1:]:
        if param.required or draw(st.booleans()):
            fields[param.name] = draw(VALUES[param.kind])
    if spans and draw(st.booleans()):
        start_tenths = draw(st.integers(0, 900))
        fields["start"], fields["end"] = start_tenths / 10, (start_tenths + draw(st.integers(0, 100))) / 10
    return Step(**fields)


def approaches(items: list[Step]) -> bool:
    """Whether a forceless Move_to only approaches what its arm's next step acts on (read as left out)."""
    for index, step in enumerate(items):
        after = next((later for later in items[index + 1 :] if later.arm == step.arm), None)
        forceless = step.skill == "Move_to" and step.force is None
        if (
            forceless
            and after is not None
            and after.skill != "Move_to"
            and step.target in (after.object, after.target)
        ):
            return True
    return False


def plans(spans: bool = False) -> st.SearchStrategy[TaskPlan]:
    return (
        st.lists(steps(spans), min_size=1, max_size=8)
        .filter(lambda items: not approaches(items))
        .map(lambda items: TaskPlan(steps=tuple(items)))
    )


# --- renderings a model might write ------------------------------------------------------------------


def spell_skill(name: str, style: int) -> str:
    return [name, name.lower(), name.upper(), name.replace("_", " ").lower(), name.title()][style]


def spell_value(kind: str, value, data) -> str:
    """A value as a model may write it, quoted or not."""
    quote = data.draw(st.sampled_from(["'", '"', ""]))
    if kind == "name":
        words = value.split("_")
        text = data.draw(
            st.sampled_from([value, " ".join(words), "the " + " ".join(words), "-".join(words).title()])
        )
        return f"{quote}{text}{quote}"
    if kind == "force":
        tier = next((t for t, centre in TIER_FORCE.items() if centre == value), None)
        options = [f"{value:g}", f"'{value:g}'"] + ([f"{value:g}%"] if value.is_integer() else [])
        if tier:
            options += [f"{quote}{word}{quote}" for word in FORCE_WORDS[tier]]
        return data.draw(st.sampled_from(options))
    if kind == "angle":
        options = [f"{value:g}", f"'{value:g} deg'", f"{value:g}°", f"'{value:g} degrees'"]
        if value in TURN_WORDS:
            options.append(f"'{TURN_WORDS[value]}'")
        return data.draw(st.sampled_from(options))
    spellings = TWIST_SPELLINGS if kind == "twist" else MOTION_SPELLINGS
    word = data.draw(st.sampled_from((value, *spellings.get(value, ()))))
    return f"{quote}{word}{quote}"


def call_text(step: Step, data) -> str:
    skill = next(s for s in SKILLS if s.name == step.skill)
    present = [(p, getattr(step, p.name)) for p in skill.params if getattr(step, p.name) is not None]
    positional = data.draw(st.booleans())
    arm = data.draw(st.sampled_from([f"'{step.arm}'", f'"{step.arm}"', step.arm, f"'{step.arm} hand'"]))
    parts = [arm if positional else f"arm={arm}"]
    for param, value in present[1:]:
        text = spell_value(param.kind, value, data)
        parts.append(text if positional else f"{param.name}={text}")
    return f"{spell_skill(step.skill, data.draw(st.integers(0, 4)))}({', '.join(parts)})"


def step_line(step: Step, number: int, data) -> str:
    call = call_text(step, data)
    if data.draw(st.booleans()):
        call = f"`{call}`"
    if step.start is not None:
        span = f"{step.start:g}-{step.end:g}"
        call = data.draw(st.sampled_from([f"{call} [{span} s]", f"{call} (t={span}s)", f"[{span} s] {call}"]))
    prefix = data.draw(st.sampled_from(["", f"{number}. ", f"{number}) ", "- ", "* ", f"Step {number}: "]))
    suffix = data.draw(st.sampled_from(["", "  # as in the demo", " - the hand moves", ";"]))
    return prefix + call + suffix


def json_step(step: Step, data) -> dict:
    document = {"skill": spell_skill(step.skill, data.draw(st.integers(0, 4)))}
    for name, value in step.model_dump(exclude_none=True).items():
        if name != "skill":
            as_text = data.draw(st.booleans()) and name in ("force", "angle", "start", "end")
            document[name] = f"{value:g}" if as_text else value
    return document


# --- the tolerant forms ------------------------------------------------------------------------------


@given(plans(spans=True))
def test_canonical_text_and_plan_json_round_trip(plan):
    without_spans = TaskPlan(
        steps=tuple(step.model_copy(update={"start": None, "end": None}) for step in plan.steps)
    )
    assert TaskPlan.from_text(plan.to_text()) == without_spans
    assert TaskPlan.from_json(json.loads(json.dumps(plan.to_json()))) == plan


@given(plans())
def test_canonical_text_parses_to_the_same_plan_without_repairs(plan):
    result = parse_plan(plan.to_text())
    assert result.plan == plan
    assert result.repairs == ()
    assert result.lines == tuple(range(1, len(plan) + 1))


@given(plans(spans=True), st.data())
@settings(max_examples=200)
def test_call_lines_in_any_spelling_parse_to_the_same_plan(plan, data):
    lines = [step_line(step, number, data) for number, step in enumerate(plan.steps, 1)]
    layout = data.draw(st.sampled_from(["plain", "fenced", "final", "final-fenced"]))
    body = "\n".join(lines)
    reply = {
        "plain": body,
        "fenced": f"```python\n{body}\n```",
        "final": f"The force peaks twice.\nThe left hand holds the bottle.\n\nFinal plan:\n{body}\n\nDone.",
        "final-fenced": f"**Analysis:** three contractions.\n\n**Final plan:**\n```\n{body}\n```\nHope "
        "it helps!",
    }[layout]
    assert parse_plan(reply).plan == plan, reply


@given(plans(spans=True), st.data())
def test_json_plans_parse_to_the_same_plan(plan, data):
    items = [json_step(step, data) for step in plan.steps]
    wrapper = data.draw(st.sampled_from(["list", "plan", "steps"]))
    document = items if wrapper == "list" else {wrapper: items}
    text = json.dumps(document, indent=data.draw(st.sampled_from([None, 2])))
    if data.draw(st.booleans()):
        text = f"Here is the plan as JSON:\n```json\n{text}\n```\n"
    assert parse_plan(text).plan == plan, text


BAD_LINES = [
    ("Twist(arm='right', angle=180)", "Twist needs 'direction' (clockwise or counterclockwise)"),
    ("Grasp(arm='left', object='cap', force=150)", "force must be within 0-100, not 150"),
    ("Rotate(arm='left', angle=90)", "unknown skill 'Rotate'"),
    ("Grasp(arm='middle', object='cap', force=50)", "arm must be left or right, not 'middle'"),
    ("Press(arm='left', object='cube', force='heavyish')", "force must be 0-100 or light/medium/firm"),
    ("Release(arm='right', speed=3)", "Release takes no 'speed' (its parameters: arm, object)"),
    ("Twist(arm='right', direction='sideways', angle=90)", "direction must be clockwise or counterclockwise"),
]


@given(plans(), st.sampled_from(BAD_LINES), st.data())
def test_an_unreadable_line_is_an_error_naming_that_line(plan, bad, data):
    lines = plan.to_text().splitlines()
    index = data.draw(st.integers(0, len(lines)))
    lines.insert(index, bad[0])
    with pytest.raises(PlanParseError) as error:
        parse_plan("\n".join(lines))
    assert str(error.value).startswith(f"line {index + 1} {bad[0]!r}: {bad[1]}")


# --- exact messages ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("reply", "message"),
    [
        (
            "Grasp(arm='left', object='bottle', force=85)\n\nTwist(arm=right, angle=180)",
            "line 3 'Twist(arm=right, angle=180)': Twist needs 'direction' (clockwise or counterclockwise)",
        ),
        (
            "Grasp(arm='right', object='cap')",
            "line 1 \"Grasp(arm='right', object='cap')\": Grasp needs 'force' (0-100 or light/medium/firm)",
        ),
        (
            "Grasp(object='cap', force=50)",
            "line 1 \"Grasp(object='cap', force=50)\": Grasp needs 'arm' (left or right)",
        ),
        (
            "Twist(arm='right', object='cap', direction='cw', angle=90)",
            "line 1 \"Twist(arm='right', object='cap', direction='cw', angle=90)\": "
            "Twist takes no 'object' (its parameters: arm, direction, angle)",
        ),
        (
            "Grab(arm='right', object='cap', force=80)",
            "line 1 \"Grab(arm='right', object='cap', force=80)\": unknown skill 'Grab'; did you mean Grasp? "
            "(skills: Move_to, Grasp, Release, Twist, Push_towards, Insert, Press, Hit, Wipe, Lift)",
        ),
        (
            "Twist('right', 'up', 90)",
            "line 1 \"Twist('right', 'up', 90)\": argument 2 'up' fits none of Twist's open parameters: "
            "direction (clockwise or counterclockwise), angle (degrees, e.g. 180)",
        ),
        (
            "Release('right', 'cap', 'now')",
            "line 1 \"Release('right', 'cap', 'now')\": Release takes 2 arguments (arm, object); 'now' "
            "is one more",
        ),
        (
            "Grasp(arm='right', arm='left', force=3)",
            "line 1 \"Grasp(arm='right', arm='left', force=3)\": 'arm' is given twice",
        ),
        (
            "Grasp(arm='right', object='cap', force=50\nTwist(arm='right', direction='cw', angle=90)",
            "line 1 \"Grasp(arm='right', object='cap', force=50\": the call to Grasp is not closed; "
            "write each step on one line",
        ),
        (
            "1. Grasp(arm='left', object='bottle', force=85)\n2. Twist the cap counterclockwise\n3. "
            "Release(arm='right')",
            "line 2 '2. Twist the cap counterclockwise': not a skill call; write the step as "
            "Skill(arm=..., ...)",
        ),
        (
            "Step 1: Grasp(arm='left', object='bottle', force=85)\nStep 2: Twist cap\nStep 3: "
            "Release(arm='right')",
            "line 2 'Step 2: Twist cap': not a skill call; write the step as Skill(arm=..., ...)",
        ),
        (
            "1. Grasp(arm='left', object='bottle', force=85)\n2. Release(arm='left')\n3. Lift the bottle up",
            "line 3 '3. Lift the bottle up': not a skill call; write the step as Skill(arm=..., ...)",
        ),
        (
            "Grasp(arm='left', object='bottle', force=85)\nthe hand does Twist(arm='left', direction='cw', "
            "angle=90) and more\nRelease(arm='left')",
            "line 2 \"the hand does Twist(arm='left', direction='cw', angle=90) and more\": "
            "a skill call inside a sentence; put each step on its own line",
        ),
        (
            "```\nfor _ in range(500):\n    Hit(arm='right', object='drum', force=50)\n```",
            "line 2 'for _ in range(500):': the loop runs 500 times; at most 100",
        ),
        (
            "```python\nx = 3\nHit(arm='right', object='drum', force=50)\n```",
            "line 2 'x = 3': not a plan step; write skill calls, one a line",
        ),
        (
            "Grasp(arm='left', object='??', force=20)",
            "line 1 \"Grasp(arm='left', object='??', force=20)\": object must be an object name, not '??'",
        ),
        (
            "Move_to(arm='left', target='cap', start=3, end=1)",
            "line 1 \"Move_to(arm='left', target='cap', start=3, end=1)\": time span ends (1 s) before "
            "it starts (3 s)",
        ),
    ],
)
def test_error_messages_say_the_line_and_the_fix(reply, message):
    with pytest.raises(PlanParseError) as error:
        parse_plan(reply)
    assert str(error.value) == message


def test_json_errors_name_the_line_and_the_step():
    reply = (
        'Plan:\n[\n  {"skill": "Grasp", "arm": "left", "object": "bottle", "force": 80},\n  {"skill": '
        '"Twist", "arm": "left", "angle": 90}\n]'
    )
    with pytest.raises(PlanParseError) as error:
        parse_plan(reply)
    assert str(error.value) == (
        'line 4 (JSON step 2 {"skill": "Twist", "arm": "left", "angle": 90}): '
        "Twist needs 'direction' (clockwise or counterclockwise)"
    )


def test_broken_json_is_reported_with_its_line():
    reply = 'My answer:\n```json\n[\n  {"skill": "Grasp", "arm": "left" "force": 80}\n]\n```'
    with pytest.raises(PlanParseError) as error:
        parse_plan(reply)
    assert (
        str(error.value) == "line 3: the JSON plan is not valid JSON: Expecting ',' delimiter (line 2 of it)"
    )


@pytest.mark.parametrize(
    ("reply", "message"),
    [
        ("", "no plan steps found: the reply is empty"),
        ("  \n\n ", "no plan steps found: the reply is empty"),
        (
            "I'm sorry, but I can't help with analysing this video.",
            "no plan steps found: the reply looks like a refusal (\"I'm sorry, but I can't help with "
            'analysing this video.")',
        ),
        (
            "The person opens the bottle.\n1. Grasp the bottle firmly\n2. Twist the cap",
            "no plan steps found: expected one skill call a line, e.g. Grasp(arm='right', "
            "object='cap', force=80), "
            "or a JSON list; line 2 '1. Grasp the bottle firmly' is a list item but not a skill call",
        ),
        (
            "```python\nfor _ in range(0):\n    Hit(arm='right', object='drum', force=50)\n```",
            "no plan steps found: lines 2-3 holds no step",
        ),
    ],
)
def test_no_steps_at_all(reply, message):
    with pytest.raises(PlanParseError) as error:
        parse_plan(reply)
    assert str(error.value) == message


@pytest.mark.parametrize(
    ("text", "refusal"),
    [
        ("I'm sorry, I can't assist with that.", True),
        ("I am unable to analyse videos of people.", True),
        ("As an AI, I cannot see the video.", True),
        ("I'm able to see three force peaks.\nGrasp(arm='left', object='bottle', force=85)", False),
        ("The force signal shows three peaks.", False),
    ],
)
def test_refusals_are_recognised(text, refusal):
    assert looks_like_refusal(text) is refusal


# --- choosing the plan in a reply --------------------------------------------------------------------

BOTTLE = TaskPlan(
    steps=(
        Step(skill="Grasp", arm="left", object="bottle", force=85),
        Step(skill="Grasp", arm="right", object="cap", force=50),
        Step(skill="Twist", arm="right", direction="counterclockwise", angle=180),
        Step(skill="Release", arm="right"),
    )
)


def test_drafts_in_the_analysis_are_ignored_after_a_final_plan_heading():
    reply = """**Force analysis:** two contractions.
Tentative steps:
Grasp(arm='left', object='bottle', force=85)
Twist(arm='right', direction='cw', angle=90)

### Final plan
Grasp(arm='left', object='bottle', force=85)
Grasp(arm='right', object='cap', force=50)
Twist(arm='right', direction='counterclockwise', angle=180)
Release(arm='right')
"""
    result = parse_plan(reply)
    assert result.plan == BOTTLE
    assert result.lines == (7, 8, 9, 10)
    assert result.repairs == (
        "read the plan from lines 7-10 after 'Final plan' (line 6); ignored 4 other non-empty lines",
        "ignored steps before the final plan at lines 3-4",
    )


def test_sub_headings_inside_the_final_plan_keep_it_whole():
    reply = """Final plan:
**Left arm:**
- Grasp(arm='left', object='bottle', force=85)
**Right arm:**
- Grasp(arm='right', object='cap', force=50)
- Twist(arm='right', direction='counterclockwise', angle=180)
- Release(arm='right')
"""
    assert parse_plan(reply).plan == BOTTLE


def test_a_program_after_the_plan_is_set_aside():
    reply = """Final plan:
```
Grasp(arm='left', object='bottle', force=85)
Grasp(arm='right', object='cap', force=50)
Twist(arm='right', direction='counterclockwise', angle=180)
Release(arm='right')
```
And the program:
```python
from skills import Grasp, Release, Twist, Find, Move_to
Move_to('left', Find('bottle'))
Grasp('left', 'bottle', 85)
```
"""
    result = parse_plan(reply)
    assert result.plan == BOTTLE
    assert "ignored the steps at lines 10-12 (a program, not a plan)" in result.repairs


def test_a_program_alone_is_read_as_the_plan_it_runs():
    reply = """```python
from skills import Grasp, Release, Twist, Find, Move_to
Move_to('left', Find('bottle'))
for _ in range(2):
    Twist('right', 'counterclockwise', 180)
    Release('right')
```"""
    result = parse_plan(reply)
    assert result.plan.to_text().splitlines() == [
        "Move_to(arm='left', target='bottle')",
        "Twist(arm='right', direction='counterclockwise', angle=180)",
        "Release(arm='right')",
        "Twist(arm='right', direction='counterclockwise', angle=180)",
        "Release(arm='right')",
    ]
    assert result.lines == (3, 5, 6, 5, 6)
    assert result.repairs == (
        "line 2: ignored the import",
        "line 4: unrolled the loop (2 times)",
        "line 3: target 'bottle' taken out of \"Find('bottle')\"",
    )


def test_a_broken_final_plan_is_an_error_even_when_a_draft_parses():
    reply = """Draft:
Grasp(arm='left', object='bottle', force=85)

Final plan:
Grasp(arm='left', object='bottle', force=85)
Twist(arm='right', angle=180)
"""
    with pytest.raises(
        PlanParseError, match=r"^line 6 \"Twist\(arm='right', angle=180\)\": Twist needs 'direction'"
    ):
        parse_plan(reply)


def test_without_a_final_heading_the_last_block_is_the_plan():
    reply = """## Force
Grasp(arm='left', object='bottle', force=30)

## Hands and images
Grasp(arm='left', object='bottle', force=85)
Grasp(arm='right', object='cap', force=50)
# then turn it
Twist(arm='right', direction='counterclockwise', angle=180)
Release(arm='right')
"""
    result = parse_plan(reply)
    assert result.plan == BOTTLE
    assert "ignored the steps at line 2 (an earlier draft)" in result.repairs


def test_final_plan_label_on_the_same_line_as_the_steps():
    reply = (
        "Thinking...\nGrasp(arm='left', object='jar', force=20)\nFinal plan: Grasp(arm='left', "
        "object='bottle', force=85) -> Grasp('right', 'cap', 'medium'); Twist('right', 'ccw', 'half "
        "turn'), then Release('right')"
    )
    result = parse_plan(reply)
    assert result.plan == BOTTLE
    assert result.lines == (3, 3, 3, 3)


def test_explanations_between_steps_are_ignored():
    reply = """Final plan:
1. Grasp(arm='left', object='bottle', force=85)
   The left hand holds the bottle still.
   - firm, since the EMG peak is high
2. Grasp(arm='right', object='cap', force=50)
3. Twist(arm='right', direction='counterclockwise', angle=180)
4. Release(arm='right')
That completes the task.
"""
    assert parse_plan(reply).plan == BOTTLE


# --- values and spans --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("line", "step", "repairs"),
    [
        ("Grasp('right', 80)", Step(skill="Grasp", arm="right", force=80), ()),
        (
            "Grasp('right', 'firm')",
            Step(skill="Grasp", arm="right", force=85),
            ("line 1: force 'firm' read as 85",),
        ),
        ("Grasp(right, None, 20)", Step(skill="Grasp", arm="right", force=20), ()),
        (
            "Twist('right', 180, 'ccw')",
            Step(skill="Twist", arm="right", direction="counterclockwise", angle=180),
            (
                "line 1: positional arguments read by their kind as arm='right', angle='180', "
                "direction='ccw'",
                "line 1: direction 'ccw' read as 'counterclockwise'",
            ),
        ),
        (
            "Move_to(arm='Right Hand', object='the Power-Strip', force='30%')",
            Step(skill="Move_to", arm="right", target="power_strip", force=30),
            (
                "line 1: 'object' read as 'target' (Move_to takes a target)",
                "line 1: arm 'Right Hand' read as 'right'",
                "line 1: target 'the Power-Strip' read as 'power_strip'",
                "line 1: force '30%' read as 30",
            ),
        ),
        (
            "Twist(arm=R, direction=CCW, angle=3.1416 rad)",
            Step(skill="Twist", arm="right", direction="counterclockwise", angle=180),
            None,
        ),
        (
            "Wipe('left', 'white board', 'strong', 'forwards')",
            Step(skill="Wipe", arm="left", object="white_board", force=85, direction="forward"),
            None,
        ),
        (
            "PUSH TOWARDS(arm: left, target: box, force: moderate)",
            Step(skill="Push_towards", arm="left", target="box", force=50),
            None,
        ),
        (
            "Hit(arm='right', object='drum', force=70, span='1.5-1.9 s')",
            Step(skill="Hit", arm="right", object="drum", force=70, start=1.5, end=1.9),
            (),
        ),
        (
            "Hit(arm='right', object='drum', force=70, start=1.5s, end=1.9)",
            Step(skill="Hit", arm="right", object="drum", force=70, start=1.5, end=1.9),
            (),
        ),
        (
            "t=1.5-1.9s: Hit(arm='right', object='drum', force=70)",
            Step(skill="Hit", arm="right", object="drum", force=70, start=1.5, end=1.9),
            (),
        ),
        ("“Hit”(arm=‘right’, object=‘drum’, force=70) — loud", None, None),
        (
            "**Hit(arm='right', object='drum', force=70)** (t=1.5–1.9 s)",
            Step(skill="Hit", arm="right", object="drum", force=70, start=1.5, end=1.9),
            (),
        ),
    ],
)
def test_values_and_what_was_repaired(line, step, repairs):
    if step is None:  # curly quotes around the name make it no call: nothing to read
        with pytest.raises(PlanParseError, match="no plan steps found"):
            parse_plan(line)
        return
    result = parse_plan(line)
    assert result.plan.steps == (step,)
    if repairs is not None:
        assert result.repairs == repairs


def test_json_forms_with_nested_params_comments_and_python_literals():
    reply = """```json
{
  "analysis": "the cap turns",
  "steps": [
    {"step": 1, "action": "Grasp", "params": {"arm": "left", "object": "bottle", "force": "firm"},
     "reason": "hold"},
    {"skill": "grasp", "args": ["right", "cap", 50]},
    "Twist(arm='right', direction='ccw', angle=180)",
    {"skill": "Release", "arm": "right",},
  ]
}
```"""
    result = parse_plan(reply)
    assert result.plan == BOTTLE
    assert result.lines == (5, 7, 8, 9)
    assert result.repairs == (
        "removed trailing commas from the JSON plan",
        "ignored the JSON key 'step' (not a skill parameter)",
        "ignored the JSON key 'reason' (not a skill parameter)",
        "line 5: force 'firm' read as 85",
        "line 7: skill 'grasp' read as 'Grasp'",
        "line 8: direction 'ccw' read as 'counterclockwise'",
    )
    python_literal = (
        "[{'skill': 'Hit', 'arm': 'right', 'object': 'drum', 'force': 70, 'start': 1.5, 'end': 1.9}]"
    )
    assert parse_plan(python_literal).plan.steps == (
        Step(skill="Hit", arm="right", object="drum", force=70, start=1.5, end=1.9),
    )


def test_json_step_lines_past_backslashes_and_quotes_in_strings():
    reply = (
        "[\n"
        '  {"skill": "Grasp", "arm": "right", "object": "cap", "force": 80, "note": "C:\\\\ [x, y]"},\n'
        '  {"skill": "Twist", "arm": "right", "direction": "cw", "angle": 90, "note": "say \\"(a, b)\\""},\n'
        '  {"skill": "Release", "arm": "right"}\n'
        "]"
    )
    result = parse_plan(reply)
    assert [step.skill for step in result.plan.steps] == ["Grasp", "Twist", "Release"]
    assert result.lines == (2, 3, 4)


@pytest.mark.parametrize(
    ("reply", "message"),
    [
        (
            "Grasp(arm='right', object='cap', force=50)\nTwist(arm='right', direction='ccw', angle=180) x3",
            "line 2 \"Twist(arm='right', direction='ccw', angle=180) x3\": a repeat in words ('x3') is "
            "not read; "
            "write every repeat as its own step, or use 'for _ in range(N):'",
        ),
        (
            "Twist(arm='right', direction='ccw', angle=180)  # three times",
            "line 1 \"Twist(arm='right', direction='ccw', angle=180)  # three times\": a repeat in words "
            "('three times') is not read; write every repeat as its own step, or use 'for _ in range(N):'",
        ),
        (
            "Final plan:\n1. Grasp(arm='right', object='cap', force=50)\n2. Twist(arm='right', "
            "direction='ccw', "
            "angle=180)\n3. Release(arm='right')\nRepeat steps 1-3 two more times.",
            "line 5 'Repeat steps 1-3 two more times.': a repeat in words ('Repeat steps') is not read; "
            "write every repeat as its own step, or use 'for _ in range(N):'",
        ),
        (
            "Grasp(arm='right', object='cap', force='60 (firm)')",
            "line 1 \"Grasp(arm='right', object='cap', force='60 (firm)')\": force 60 is medium, "
            "but '60 (firm)' says firm",
        ),
    ],
)
def test_repeats_in_words_and_contradicting_remarks_are_errors(reply, message):
    with pytest.raises(PlanParseError) as error:
        parse_plan(reply)
    assert str(error.value) == message


def test_remarks_after_calls_and_in_values_are_left_out():
    reply = """The person starts by holding the bottle. Release (after the twist) ends the task.
Grasp(arm='left', object='bottle', force=85 (firm)) with the left hand
Grasp(arm='right', object='cap (white)', force=80/100) -> then twist
Twist(arm='right', direction='ccw', angle=180 (half turn))
"""
    result = parse_plan(reply)
    assert result.plan.to_text().splitlines() == [
        "Grasp(arm='left', object='bottle', force=85)",
        "Grasp(arm='right', object='cap', force=80)",
        "Twist(arm='right', direction='counterclockwise', angle=180)",
    ]
    assert result.repairs == (
        "read the plan from lines 2-4; ignored 1 other non-empty line",
        "line 2: force '85 (firm)' read as 85, without the remark",
        "line 3: object 'cap (white)' read as 'cap', without the remark",
        "line 3: force '80/100' read as 80",
        "line 4: direction 'ccw' read as 'counterclockwise'",
        "line 4: angle '180 (half turn)' read as 180, without the remark",
    )


FRAGMENTS = st.sampled_from(
    [
        "Grasp(",
        "arm='left'",
        ", ",
        "force=",
        "firm",
        ")",
        "\n",
        "```",
        "```json",
        "Final plan:",
        "1. ",
        "- ",
        "[1.2-3.4 s]",
        '{"skill": "Twist"',
        '"steps": [',
        "]",
        "}",
        "for _ in range(2):",
        "    ",
        "# note",
        "Find('cap')",
        "'",
        '"',
        "Twist",
        "(t=1-2s)",
        "x = ",
        "**",
    ]
)


@given(st.one_of(st.text(max_size=200), st.lists(FRAGMENTS, max_size=40).map("".join)))
def test_any_text_gives_a_plan_or_a_plan_parse_error(reply):
    try:
        result = parse_plan(reply)
    except PlanParseError as error:
        assert "\n" not in str(error)
    else:
        assert len(result.plan) == len(result.lines) >= 1
