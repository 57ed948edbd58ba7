# The same habits .ci/run checks before the tests: `pre-commit install` once, then on every commit.
repos:
  - repo: local
    hooks:
      - id: ruff-format
        name: ruff format
        entry: .venv/bin/ruff format --check
        language: system
        types_or: [python, jupyter]
      - id: ruff
        name: ruff check
        entry: .venv/bin/ruff check
        language: system
        types_or: [python, jupyter]
      - id: pyright
        name: pyright (basic)
        entry: .venv/bin/pyright
        language: system
        pass_filenames: false
        types: [python]
      - id: lint-imports
        name: import layers (import-linter)
        entry: .venv/bin/lint-imports
        language: system
        pass_filenames: false
        types: [python]
