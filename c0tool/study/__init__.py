"""The study: what the engine measured, kept, read back and compared.

- ``calibration``: the committed ``c0tool tune`` results (format c0tool-tune/1), read once
  and matched to the scene a user asks about (``committed_case``).
- ``recommend``: the one c0 ``solve`` answers first for a scene, with its evidence (this
  scene measured, the model between scenes, or a rule, not measured, beside the nearest
  committed case's c0 as another scene's).
- ``answer``: the engine's whole answer to one ``solve`` (verdict, recommendation, the
  paper's c0 in the engine), kept on disk per question; ``index``: the parsed results
  files, kept on disk per folder.
- ``speed``: speed against error over the committed study: the layer's verdict type,
  ``SceneVerdict`` (one committed scene at one tolerance), the practitioners' rules checked
  in the same scans, the study's plan.
- ``table``, ``lessons``, ``model``, ``plan``, ``run``: the engine's c0 table, what it
  teaches per regime, the model between scenes, the study's plan and its runner.
- ``bench``: the tool's own speed and accuracy (time against error of the core).

May import: the core and the engine (never PySPH at module level). Nothing of the report
or the CLI.
"""
