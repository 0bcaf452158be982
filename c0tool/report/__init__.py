"""The report: everything a person reads, drawn from the layers below.

- ``build``: the report (Markdown and HTML from the Jinja templates in ``templates/``).
- ``plots``: every figure (matplotlib, loaded only when a figure is drawn).
- ``render``: the terminal's tables and summaries (rich), with markup escaped.

May import: the core, the engine and the study. Nothing of the CLI.
"""
