"""Synthetic multimodal human demonstrations rendered from the task modules.

- :mod:`~chain_of_modality.sim.performance`: the contract: a scripted :class:`Performance`
  (plan with spans, muscle effort, sounds, keyframes) and the force-event rules.
- :mod:`~chain_of_modality.sim.choreography`: the building blocks the task scripts use.
- :mod:`~chain_of_modality.sim.demonstrator`, :mod:`~chain_of_modality.synth.look`,
  :mod:`~chain_of_modality.synth.camera`: the person, their appearance, the camera.
- :mod:`~chain_of_modality.synth.animate`, :mod:`~chain_of_modality.synth.shadows`,
  :mod:`~chain_of_modality.synth.render`: kinematic animation and rendering of frames and labels.
- :mod:`~chain_of_modality.synth.tracks`: the true fingertips, and tracker-like tracks made from
  them (MediaPipe itself tracks the video unless a demo asks for simulated tracks).
- :mod:`~chain_of_modality.synth.emg`, :mod:`~chain_of_modality.synth.audio`: the sensors.

Nothing heavy is imported here; import the module you need.
"""

GENERATOR_VERSION = "5"
"""Bumped whenever the same seed would give a different demo; ``synth.json`` records it.

v2: the EMG calibration is in the demo's noise floors; pressing cubes is one hand's by default.
v3: ``emg.scale`` is the squeeze's plateau mean of the EMG activation averaged over channels (it
was the maximum over channels), so demos of v2 would read every force too low.
v4: ``hands.json`` is MediaPipe's tracking of the video (``tracks`` in ``synth.json``; the simulated
tracker on request) and ``hands_true.json`` holds the true tips; the camera is framed to keep the
hands in the picture; fingers have three phalanges and the skin is matt.
v5: the EMG activation is despiked before filtering, which changes ``emg.scale``'s noise floors;
the synthetic armband's rest is as busy as the real recordings' (postural movements up to 12 % of
maximum and 3 s long, channels' rest levels 5-16 times apart) and its electrodes less alike
(``benchmarks/emg_realism.py``).
"""
