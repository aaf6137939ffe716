# Developer shortcuts (the venv from the README's commands must be active).
.PHONY: pytest doc lint

pytest:
	python -m pytest

# Build the documentation; warnings are errors, so the docs cannot rot.
doc:
	sphinx-build -W --keep-going -b html docs docs/_build/html

lint:
	ruff check sb3_hmfp tests examples benchmarks
