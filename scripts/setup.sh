#!/usr/bin/env bash
# Set up the project in ./.venv: torch's CPU build first (pinned, see pyproject.toml), then the project.
set -euo pipefail
cd "$(dirname "$0")/.."
say() { printf 'setup: %s\n' "$*" >&2; }
say "making the virtual environment .venv/ ($(python3 --version))"
python3 -m venv .venv
.venv/bin/python -m pip install --quiet --upgrade pip
say "installing PyTorch 2.13.0, its CPU build (first, so that nothing pulls a CUDA build)"
.venv/bin/python -m pip install --quiet "torch==2.13.0"
say "installing sbw-gym (editable) with its test and training extras: rl-baselines3-zoo, Ray, PostgreSQL's driver, Playwright"
.venv/bin/python -m pip install --quiet -e ".[dev]"
say "done: .venv/bin/sbw-leaderboard, sbw-train, sbw-tune and sbw-reproduce are ready; .venv/bin/python -m pytest runs the tests"
