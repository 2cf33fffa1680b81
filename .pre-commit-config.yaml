# pre-commit install  (then every commit runs what `make lint` runs). The hooks are
# `language: system`: they run the ruff and mypy of the activated .venv, the versions pinned in
# pyproject.toml's dev extra (and constraints.txt), so pre-commit and `make lint` agree.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: ruff check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: ruff-format
        name: ruff format --check
        entry: ruff format --check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: mypy
        name: mypy
        entry: mypy
        language: system
        pass_filenames: false
        types_or: [python, pyi]
