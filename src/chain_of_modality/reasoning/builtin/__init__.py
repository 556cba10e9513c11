"""The built-in reasoner: Chain-of-Modality without a model, deterministic and offline.

It follows the chain's stage order and writes the same stage analyses as the prompt example teaches
(rendered by :mod:`~chain_of_modality.reasoning.analysis_text`), one module per analysis:

1. **force** (:func:`force_stage`, :mod:`.force`): the force events of the EMG or the sound, with
   their tiers;
2. **hand** (:func:`hand_stage`, :mod:`.hands`): for each event, which hand acts and how (grasp,
   release, twist, press, hit, wipe, move, push), from the fingertips (:mod:`.trace`, :mod:`.grips`,
   :mod:`.twists`, :mod:`.strokes`); without force, by hand motion alone;
3. **image** (:func:`image_stage`, :mod:`.objects`, :mod:`.carries`): which object each acting hand
   is at, from the demo's object masks at the action's key frame (synthetic demos have masks;
   naming objects in raw video needs a model backend, so without masks objects stay unnamed);
4. **final** (:func:`final_stage`, :mod:`.plan`): the plan.

It never reads ``plan.json`` or ``synth.json`` and knows no task: every rule is about signals.
With fewer modalities it says what it cannot know and leaves it out or at a stated default
(:class:`BuiltinReasoner`, :mod:`.reasoner`).
"""

from chain_of_modality.reasoning.builtin.carries import carries_seen
from chain_of_modality.reasoning.builtin.force import force_stage
from chain_of_modality.reasoning.builtin.hands import hand_stage
from chain_of_modality.reasoning.builtin.objects import image_stage
from chain_of_modality.reasoning.builtin.plan import BRACING_FORCE, UNMEASURED_FORCE, final_stage
from chain_of_modality.reasoning.builtin.reasoner import BuiltinAnalysis, BuiltinReasoner

__all__ = [
    "BRACING_FORCE",
    "UNMEASURED_FORCE",
    "BuiltinAnalysis",
    "BuiltinReasoner",
    "carries_seen",
    "final_stage",
    "force_stage",
    "hand_stage",
    "image_stage",
]
