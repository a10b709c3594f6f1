"""The tests run against the installed wheel (`.ci/run` builds it with maturin into a venv)."""

import pathlib

#: The repository's root (the CLI's binary and the shipped files are found from it).
ROOT = pathlib.Path(__file__).resolve().parents[3]
