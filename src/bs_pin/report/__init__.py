"""The report face: CSV and JSON files (``build``), text and JSON renderings for the command
line (``text``), and the figures (``plots``, matplotlib's object API, no global state)."""
