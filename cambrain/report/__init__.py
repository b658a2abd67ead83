"""The results report (``docs/results.md``, issue 13): cells in ``reports/results.toml``,
run into a results folder (:mod:`.run`, restartable) and built into markdown and PNG
pictures from those results alone (:mod:`.build`). ``cambrain report`` or
``python -m cambrain.report``."""
