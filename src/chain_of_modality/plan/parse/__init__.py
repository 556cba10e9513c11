"""Tolerant reading of model replies into a `TaskPlan`, saying what it repaired; errors name the line.

This is the one lenient spot of the package (all else is strict): a model's reply is read as
kindly as it can be without guessing, every liberty taken is listed in
:attr:`ParseResult.repairs`, and what cannot be understood raises
:class:`~chain_of_modality.errors.PlanParseError` with the line and the reason, e.g. ``line 3
'Twist(arm=right, angle=180)': Twist needs 'direction' (clockwise or counterclockwise)``, precise
enough to be sent back to the model. A step is never dropped silently.

Forms of a step:

- A call line, ``Grasp(arm='right', object='cap', force=80)``: keyword or positional arguments
  (positional in the skill's parameter order, as the paper's listings write them; a positional
  value that does not fit an optional parameter goes to the next one it fits, so
  ``Grasp('right', 80)`` has no object); single, double or no quotes; skill names in any case,
  with spaces, hyphens or underscores (``move to``, ``Move_To``); ``Find('bottle')`` as a name is
  read as ``bottle``; several calls on one line joined by ``;``, ``,``, ``->``, ``then`` or ``and``.
- A JSON list of step objects (``{"skill": "Grasp", "arm": "right", ...}``, parameters possibly
  under ``"params"`` or as an ``"args"`` list, or a list of call strings), or ``{"plan": [...]}`` /
  ``{"steps": [...]}``; trailing commas and Python literals are accepted, and keys that only
  comment (``"reason"``, ``"step"``) are ignored.
- Around the steps: markdown fences, inline code and bold, numbered or bulleted lists (``1.``,
  ``-``, ``Step 3:``), a label (``Final plan: Grasp(...)``), ``#`` and ``//`` comments, remarks
  after the call (``Grasp(...) - hold the bottle``), and a time span before or after the call,
  ``[1.2-3.4 s]`` or ``(t=1.2-3.4s)``, or as ``span='1.2-3.4 s'`` / ``start=1.2, end=3.4``, which
  fills ``start``/``end``. ``for _ in range(N):`` loops are unrolled. A repeat only in words
  (``Twist(...) x3``, ``# three times``, ``Repeat steps 2-5 twice``, ``repeat 1 more time``, a
  heading or item over steps such as ``### Twist cycle (x2)`` or ``- **Twice:**``) is an error,
  since the plan would lose the count.
- Without parentheses: a markdown table with a skill column (``| Skill | Arm | Object | Force |``,
  other columns named by parameter; ``#`` and ``Notes`` columns ignored), and ``Skill: key=value``
  lines (``Grasp: arm=left, object=bottle, force=85``).

Values:

- ``force``: a number 0-100, ``80%``, ``80/100``, a number as a string, or a word standing for
  its tier: light/soft/gentle/low -> 20, medium/moderate/normal -> 50, firm/hard/strong/high -> 85
  (:data:`chain_of_modality.tiers.TIER_FORCE`, one value well inside each tier).
  A remark in parentheses is left out (``85 (firm)``), unless it names another tier (``60 (firm)``
  is an error).
- Twist ``direction``: cw/clockwise, ccw/counterclockwise/counter-clockwise/anticlockwise/
  anti-clockwise; motion directions: left, right, forward(s), back(ward)(s), up(ward), down(ward).
- ``angle``: ``180``, ``180 deg``, ``180°``, ``3.14 rad``, ``half turn``, ``2 turns``. A signed
  angle (``-160``) is an error: its sign would have to be guessed into a direction.
- An approximate force or angle (``~160``, ``≈50``, ``about 180``) is read as the value written.
- ``arm``: left/right, also ``right hand``, ``R``.
- Object names in their normal form (:func:`~chain_of_modality.plan.aliases.normalise_name`):
  ``the Bottle Cap`` -> ``bottle_cap``.

Over the whole plan (:mod:`.whole`): forces all within 0-1 are read on a 0-1 scale (times 100),
and a plan mixing both scales is an error; a ``Move_to`` without force whose target the same
arm's next step grasps, presses or pushes is left out (the approach that step makes); with the
task's aliases, names are read as the task's (``bottle cap`` -> ``cap``; ``bottle body`` -> ``bottle``
as a guess). Repairs that could be wrong end in ``(a guess)``; :attr:`ParseResult.guesses` lists them.

Which part of a reply is the plan: models write an analysis, then the plan, sometimes a program
after it. A line announcing the final answer (a heading, a bold or ``...:`` label with the word
*final*, *plan* or *answer*, such as ``**Final plan:**``) starts the plan: everything after the
last such line that holds steps is the plan's part, where only fences and JSON documents separate
blocks (so sub-headings such as ``**Left arm:**`` keep the plan whole). Without such a line,
headings and labels also separate blocks. Of the candidate blocks, programs (with ``import``,
``def``, assignments or ``Find`` calls) are set aside when a plain plan exists, and the last plan
block is taken. If that block cannot be read, its error is raised: an earlier draft is never taken
in place of a broken final plan, since that would return a plan the model did not mean. Inside
the block, a list item or a sentence between steps that is not a skill call is an error (a
dropped step), while prose before and after the steps is ignored.
"""

from chain_of_modality.plan.parse.refusal import looks_like_refusal
from chain_of_modality.plan.parse.repeats import MAX_LOOP_REPEATS
from chain_of_modality.plan.parse.reply import ParseResult, parse_plan

__all__ = ["MAX_LOOP_REPEATS", "ParseResult", "looks_like_refusal", "parse_plan"]
