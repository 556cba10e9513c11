"""Chain-of-Modality: manipulation programs from one multimodal human demonstration.

The package is built in layers; a module imports only from its own package and from layers below it
(``tests/test_architecture.py`` checks this, and that no import cycle exists):

1. core: ``errors``, ``_atomic`` (atomic file writes), ``jsonfile`` (JSON files read against pydantic
   models), ``tiers`` (force tiers), ``media`` (video and audio files), ``signals`` (force from EMG or
   sound, force events), ``plan`` (skills, plans, parsing of model replies, metrics), ``vlm`` (model
   clients and their cache);
2. sensors: ``hands`` (fingertip tracks, MediaPipe), then ``demo`` (the demo folder);
3. simulator: ``sim`` (the table scene, assets, offscreen rendering, the demonstrator's body and script);
4. world: ``robot`` (skill API, embodiments, the MuJoCo backend), then ``tasks`` (one module a task), then
   ``synth`` (synthetic demonstrations of the tasks);
5. reasoning: ``reasoning`` (strategies, prompts, the built-in reasoner), then ``codegen`` (plan to
   program, validation, the sandbox);
6. applications: ``trials``, ``pipeline``, ``viz``, ``report``, ``bench``, and the ``cli`` on top.
"""

__version__ = "0.1.0"
